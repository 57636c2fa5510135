//! A small Levenberg–Marquardt least-squares solver for the parametric baselines.
//!
//! The baselines have few parameters (≤ ~40) and many residuals (up to ~150k), so the solver
//! forms the dense normal equations `(JᵀJ + μ·diag(JᵀJ)) δ = −Jᵀr` and solves them by Cholesky.
//! The Jacobian is by forward differences unless the problem supplies one. Bounds are the
//! problem's business: it works in an unconstrained parametrization (exp for positive
//! parameters, logistic for bounded ones), so every step the solver takes is feasible.
//!
//! Why our own: the parameter counts are tiny, the `levenberg-marquardt` crate pins an older
//! nalgebra, and we want deterministic, allocation-light iterations with restarts.

/// A least-squares problem `min_x Σ rᵢ(x)²` in an unconstrained parametrization.
pub trait Problem: Sync {
    /// Number of parameters.
    fn params(&self) -> usize;
    /// Number of residuals.
    fn residual_count(&self) -> usize;
    /// Writes the residuals at `x` into `out` (`out.len() == residual_count()`).
    /// Must be finite for every finite `x`.
    fn residuals(&self, x: &[f64], out: &mut [f64]);
    /// Writes the Jacobian at `x` (column-major: column `j` is `jac[j·m..(j+1)·m]`) given the
    /// residuals `r` there, and returns true; or returns false to get forward differences.
    fn jacobian(&self, _x: &[f64], _r: &[f64], _jac: &mut [f64]) -> bool {
        false
    }
}

/// Settings of one Levenberg–Marquardt run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmOptions {
    /// Most iterations (Jacobian evaluations).
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub cost_tolerance: f64,
    /// Stop when the step is this small relative to the parameters.
    pub step_tolerance: f64,
    /// Initial damping relative to the diagonal of `JᵀJ`.
    pub initial_damping: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions { max_iterations: 200, cost_tolerance: 1e-9, step_tolerance: 1e-10, initial_damping: 1e-3 }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The cost stopped falling (relative decrease below `cost_tolerance`).
    CostConverged,
    /// The step became negligible.
    StepConverged,
    /// The cost reached (numerically) zero.
    ZeroCost,
    /// `max_iterations` reached.
    MaxIterations,
    /// The damping grew without finding a lower cost: a (local) minimum at working precision.
    DampingExhausted,
}

/// The result of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct LmResult {
    /// Final parameters (unconstrained parametrization).
    pub x: Vec<f64>,
    /// Final cost `Σ rᵢ²`.
    pub cost: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

/// Minimizes `Σ rᵢ(x)²` from the start `x0`.
pub fn minimize(problem: &dyn Problem, x0: &[f64], options: &LmOptions) -> LmResult {
    let p = problem.params();
    let m = problem.residual_count();
    assert_eq!(x0.len(), p, "start has the wrong number of parameters");
    let mut x = x0.to_vec();
    let mut r = vec![0.0; m];
    problem.residuals(&x, &mut r);
    let mut cost = sum_squares(&r);
    if m == 0 || p == 0 || !cost.is_finite() {
        return LmResult { x, cost, iterations: 0, stop: Stop::ZeroCost };
    }
    let mut jac = vec![0.0; p * m]; // column-major: column j is jac[j*m..(j+1)*m]
    let mut r_trial = vec![0.0; m];
    let mut x_trial = vec![0.0; p];
    let mut normal = vec![0.0; p * p];
    let mut gradient = vec![0.0; p];
    let mut mu = options.initial_damping;
    let mut stop = Stop::MaxIterations;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        if cost <= f64::MIN_POSITIVE {
            stop = Stop::ZeroCost;
            break;
        }
        if !problem.jacobian(&x, &r, &mut jac) {
            forward_jacobian(problem, &x, &r, &mut jac);
        }
        normal_equations(&jac, &r, m, p, &mut normal, &mut gradient);
        // Inner loop: raise the damping until a step lowers the cost.
        let mut accepted = false;
        let mut step_small = false;
        for _ in 0..40 {
            let Some(delta) = damped_step(&normal, &gradient, p, mu) else {
                mu *= 4.0;
                continue;
            };
            let x_norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            let d_norm = delta.iter().map(|v| v * v).sum::<f64>().sqrt();
            if d_norm <= options.step_tolerance * (x_norm + options.step_tolerance) {
                step_small = true;
                break;
            }
            for j in 0..p {
                x_trial[j] = x[j] + delta[j];
            }
            problem.residuals(&x_trial, &mut r_trial);
            let trial_cost = sum_squares(&r_trial);
            if trial_cost.is_finite() && trial_cost < cost {
                let relative_drop = (cost - trial_cost) / cost;
                std::mem::swap(&mut x, &mut x_trial);
                std::mem::swap(&mut r, &mut r_trial);
                cost = trial_cost;
                mu = (mu / 3.0).max(1e-12);
                accepted = true;
                if relative_drop < options.cost_tolerance {
                    stop = Stop::CostConverged;
                }
                break;
            }
            mu *= 4.0;
        }
        if step_small {
            stop = Stop::StepConverged;
            break;
        }
        if !accepted {
            stop = Stop::DampingExhausted;
            break;
        }
        if stop == Stop::CostConverged {
            break;
        }
    }
    LmResult { x, cost, iterations, stop }
}

/// `Σ rᵢ²`.
pub fn sum_squares(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// Forward-difference Jacobian, column-major; `r` holds the residuals at `x`. Each column costs
/// one residual evaluation.
pub fn forward_jacobian(problem: &dyn Problem, x: &[f64], r: &[f64], jac: &mut [f64]) {
    let m = r.len();
    let mut xh = x.to_vec();
    for (j, column) in jac.chunks_exact_mut(m).enumerate() {
        // Step ~ sqrt(machine epsilon) scaled to the parameter; exact zero-residual minima are
        // still fixed points of Gauss–Newton with this approximate Jacobian.
        let h = 1.5e-8 * x[j].abs().max(1.0);
        xh[j] = x[j] + h;
        problem.residuals(&xh, column);
        let inv_h = 1.0 / (xh[j] - x[j]);
        for (c, &r0) in column.iter_mut().zip(r) {
            *c = (*c - r0) * inv_h;
        }
        xh[j] = x[j];
    }
}

/// `JᵀJ` (p×p, row-major, full) and `Jᵀr` from a column-major Jacobian.
fn normal_equations(jac: &[f64], r: &[f64], m: usize, p: usize, normal: &mut [f64], gradient: &mut [f64]) {
    for a in 0..p {
        let ca = &jac[a * m..(a + 1) * m];
        gradient[a] = dot(ca, r);
        for b in a..p {
            let v = dot(ca, &jac[b * m..(b + 1) * m]);
            normal[a * p + b] = v;
            normal[b * p + a] = v;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves `(A + μ·D) δ = −g` with `D = diag(A)` floored so that unused parameters stay put.
fn damped_step(normal: &[f64], gradient: &[f64], p: usize, mu: f64) -> Option<Vec<f64>> {
    let max_diag = (0..p).map(|i| normal[i * p + i]).fold(0.0f64, f64::max);
    let floor = (max_diag * 1e-12).max(1e-300);
    let mut a = normal.to_vec();
    for i in 0..p {
        let d = normal[i * p + i].max(floor);
        a[i * p + i] += mu * d;
    }
    let rhs: Vec<f64> = gradient.iter().map(|g| -g).collect();
    cholesky_solve(&mut a, p, &rhs)
}

/// Solves `A x = b` for symmetric positive definite `A` (p×p, row-major; overwritten by its
/// Cholesky factor). `None` when `A` is not numerically positive definite.
pub fn cholesky_solve(a: &mut [f64], p: usize, b: &[f64]) -> Option<Vec<f64>> {
    for j in 0..p {
        let mut d = a[j * p + j];
        for k in 0..j {
            d -= a[j * p + k] * a[j * p + k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        a[j * p + j] = d;
        for i in j + 1..p {
            let mut s = a[i * p + j];
            for k in 0..j {
                s -= a[i * p + k] * a[j * p + k];
            }
            a[i * p + j] = s / d;
        }
    }
    let mut y = b.to_vec();
    for i in 0..p {
        let mut s = y[i];
        for k in 0..i {
            s -= a[i * p + k] * y[k];
        }
        y[i] = s / a[i * p + i];
    }
    for i in (0..p).rev() {
        let mut s = y[i];
        for k in i + 1..p {
            s -= a[k * p + i] * y[k];
        }
        y[i] = s / a[i * p + i];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// Runs [`minimize`] from each start and returns the run with the lowest cost (the first one on
/// ties, so the result does not depend on scheduling). `None` when `starts` is empty.
pub fn minimize_restarts(
    problem: &dyn Problem,
    starts: &[Vec<f64>],
    options: &LmOptions,
) -> Option<LmResult> {
    let mut best: Option<LmResult> = None;
    for start in starts {
        let run = minimize(problem, start, options);
        if best.as_ref().is_none_or(|b| run.cost < b.cost || !b.cost.is_finite()) {
            best = Some(run);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as residuals: r = (10 (y − x²), 1 − x); minimum 0 at (1, 1).
    struct Rosenbrock;
    impl Problem for Rosenbrock {
        fn params(&self) -> usize {
            2
        }
        fn residual_count(&self) -> usize {
            2
        }
        fn residuals(&self, x: &[f64], out: &mut [f64]) {
            out[0] = 10.0 * (x[1] - x[0] * x[0]);
            out[1] = 1.0 - x[0];
        }
    }

    /// Exponential decay a·exp(−b t) sampled at 30 points, fit in (ln a, ln b).
    struct Decay {
        t: Vec<f64>,
        y: Vec<f64>,
    }
    impl Problem for Decay {
        fn params(&self) -> usize {
            2
        }
        fn residual_count(&self) -> usize {
            self.t.len()
        }
        fn residuals(&self, x: &[f64], out: &mut [f64]) {
            let (a, b) = (x[0].exp(), x[1].exp());
            for ((o, &t), &y) in out.iter_mut().zip(&self.t).zip(&self.y) {
                *o = a * (-b * t).exp() - y;
            }
        }
    }

    #[test]
    fn solves_rosenbrock_from_the_classic_start() {
        let run = minimize(&Rosenbrock, &[-1.2, 1.0], &LmOptions::default());
        assert!((run.x[0] - 1.0).abs() < 1e-6 && (run.x[1] - 1.0).abs() < 1e-6, "{run:?}");
        assert!(run.cost < 1e-12);
    }

    #[test]
    fn recovers_a_reparametrized_decay() {
        let t: Vec<f64> = (0..30).map(|i| i as f64 * 0.1).collect();
        let y = t.iter().map(|t| 2.5 * (-1.7 * t).exp()).collect();
        let problem = Decay { t, y };
        let run =
            minimize_restarts(&problem, &[vec![0.0, 0.0], vec![2.0, -2.0]], &LmOptions::default()).unwrap();
        assert!((run.x[0].exp() - 2.5).abs() < 1e-7 && (run.x[1].exp() - 1.7).abs() < 1e-7, "{run:?}");
    }

    #[test]
    fn cholesky_matches_a_hand_solved_system() {
        // A = [[4, 2], [2, 3]], b = [2, 1] → x = [0.5, 0].
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        let x = cholesky_solve(&mut a, 2, &[2.0, 1.0]).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-14 && x[1].abs() < 1e-14);
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(cholesky_solve(&mut not_pd, 2, &[1.0, 1.0]).is_none());
    }
}
