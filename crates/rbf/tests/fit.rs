//! Properties of the direct fit: interpolation, polynomial reproduction, invariances, errors.

use refshare_rbf::{Interpolant, RbfError, SplitMix64};

fn random_points(rng: &mut SplitMix64, n: usize, dim: usize) -> Vec<f64> {
    (0..n * dim).map(|_| rng.unit_f64() * 2.0 - 1.0).collect()
}

fn smooth(q: &[f64], c: usize) -> f64 {
    let s: f64 = q.iter().enumerate().map(|(j, x)| (j as f64 + 1.0 + c as f64) * x).sum();
    s.sin() + 0.5 * q[0] * q[0]
}

fn eval(f: &Interpolant, q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; f.channels()];
    f.eval_f64(q, &mut out);
    out
}

#[test]
fn interpolates_at_the_centres_in_several_dimensions() {
    let mut rng = SplitMix64::new(1);
    for dim in 2..=6 {
        let (n, ch) = (150, 2);
        let pts = random_points(&mut rng, n, dim);
        let vals: Vec<f64> =
            (0..n * ch).map(|k| smooth(&pts[(k / ch) * dim..(k / ch + 1) * dim], k % ch)).collect();
        let metric: Vec<f64> = (0..dim).map(|j| 0.5 + 0.3 * j as f64).collect();
        let f = Interpolant::fit(&pts, dim, &vals, ch, &metric, 0.0).unwrap();
        let scale = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let got = eval(&f, &pts[i * dim..(i + 1) * dim]);
            for c in 0..ch {
                assert!((got[c] - vals[i * ch + c]).abs() <= 1e-6 * scale, "dim {dim} point {i}");
            }
        }
    }
}

#[test]
fn reproduces_affine_functions_exactly() {
    let mut rng = SplitMix64::new(2);
    let dim = 4;
    let pts = random_points(&mut rng, 80, dim);
    let affine = |q: &[f64]| 0.7 - 1.5 * q[0] + 0.25 * q[1] + 3.0 * q[2] - q[3];
    let vals: Vec<f64> = pts.chunks(dim).map(affine).collect();
    let f = Interpolant::fit(&pts, dim, &vals, 1, &[1.0, 2.0, 0.3, 1.0], 0.0).unwrap();
    assert!(f.lambda().iter().all(|l| l.abs() < 1e-9), "kernel weights should vanish");
    let expected = [0.7, -1.5, 0.25, 3.0, -1.0];
    for (p, e) in f.poly().iter().zip(expected) {
        assert!((p - e).abs() < 1e-9, "poly {p} vs {e}");
    }
    let q = [3.0, -2.0, 0.5, 7.0];
    assert!((eval(&f, &q)[0] - affine(&q)).abs() < 1e-8);
}

#[test]
fn point_order_does_not_change_the_interpolant() {
    let mut rng = SplitMix64::new(3);
    let (n, dim) = (120, 3);
    let pts = random_points(&mut rng, n, dim);
    let vals: Vec<f64> = pts.chunks(dim).map(|q| smooth(q, 0)).collect();
    let f = Interpolant::fit(&pts, dim, &vals, 1, &[1.0, 1.0, 0.4], 0.0).unwrap();
    // Reverse and rotate the order.
    let perm: Vec<usize> = (0..n).map(|i| (n - 1 - i + 17) % n).collect();
    let p2: Vec<f64> = perm.iter().flat_map(|&i| pts[i * dim..(i + 1) * dim].to_vec()).collect();
    let v2: Vec<f64> = perm.iter().map(|&i| vals[i]).collect();
    let g = Interpolant::fit(&p2, dim, &v2, 1, &[1.0, 1.0, 0.4], 0.0).unwrap();
    for (k, &i) in perm.iter().enumerate() {
        assert!((f.lambda()[i] - g.lambda()[k]).abs() < 1e-8 * (1.0 + f.lambda()[i].abs()));
    }
    for _ in 0..20 {
        let q = random_points(&mut rng, 1, dim);
        assert!((eval(&f, &q)[0] - eval(&g, &q)[0]).abs() < 1e-9);
    }
}

#[test]
fn metric_equals_prescaled_coordinates() {
    let mut rng = SplitMix64::new(4);
    let (n, dim) = (100, 5);
    let pts = random_points(&mut rng, n, dim);
    let vals: Vec<f64> = pts.chunks(dim).map(|q| smooth(q, 1)).collect();
    let metric = [0.3, 0.3, 1.0, 1.0, 0.2];
    let f = Interpolant::fit(&pts, dim, &vals, 1, &metric, 0.0).unwrap();
    let scaled: Vec<f64> = pts.iter().enumerate().map(|(k, x)| x * metric[k % dim]).collect();
    let g = Interpolant::fit(&scaled, dim, &vals, 1, &[1.0; 5], 0.0).unwrap();
    for _ in 0..20 {
        let q = random_points(&mut rng, 1, dim);
        let qs: Vec<f64> = q.iter().zip(metric).map(|(x, m)| x * m).collect();
        assert!((eval(&f, &q)[0] - eval(&g, &qs)[0]).abs() < 1e-9);
    }
}

#[test]
fn degenerate_inputs_are_rejected_with_the_right_error() {
    let pts = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let vals = [1.0, 2.0, 3.0, 4.0];
    let m = [1.0, 1.0];
    assert!(Interpolant::fit(&pts, 2, &vals, 1, &m, 0.0).is_ok());
    assert_eq!(
        Interpolant::fit(&pts[..4], 2, &vals[..2], 1, &m, 0.0),
        Err(RbfError::TooFewPoints { points: 2, dim: 2 })
    );
    let dup = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0];
    assert_eq!(
        Interpolant::fit(&dup, 2, &vals, 1, &m, 0.0),
        Err(RbfError::Duplicate { first: 1, second: 3 })
    );
    let line: Vec<f64> = (0..37).flat_map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
    let lv = vec![0.0; 37];
    let e = Interpolant::fit(&line, 2, &lv, 1, &m, 0.0).unwrap_err();
    assert_eq!(e, RbfError::Hyperplane { points: 37, dim: 2 });
    assert!(e.to_string().contains("all 37 points lie in a hyperplane"));
    let mut nan = pts;
    nan[5] = f64::NAN;
    assert_eq!(
        Interpolant::fit(&nan, 2, &vals, 1, &m, 0.0),
        Err(RbfError::NonFinite { what: "points", row: 2, column: 1 })
    );
    assert!(matches!(
        Interpolant::fit(&pts, 2, &vals, 1, &[1.0, 0.0], 0.0),
        Err(RbfError::Metric { index: 1, .. })
    ));
    assert!(matches!(Interpolant::fit(&pts, 2, &vals, 1, &m, -1.0), Err(RbfError::Option { .. })));
    assert!(matches!(Interpolant::fit(&pts, 2, &vals[..3], 1, &m, 0.0), Err(RbfError::Shape(_))));
}

/// `ψ(r) = r` is conditionally negative definite, so smoothing must enter as `Ψ − ρI`. The engine
/// uses that sign; here we check that it denoises, and that the opposite sign (emulated by solving
/// the full saddle system with `Ψ + ρI` by hand) makes the error against the truth worse.
#[test]
fn smoothing_sign_minus_rho_denoises_plus_rho_does_not() {
    let mut rng = SplitMix64::new(5);
    let n = 200;
    let xs: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let truth = |x: f64| (6.0 * x).sin();
    let noisy: Vec<f64> = xs.iter().map(|&x| truth(x) + 0.2 * (rng.unit_f64() - 0.5)).collect();
    let rho = 0.05;
    let grid: Vec<f64> = (0..500).map(|i| (i as f64 + 0.5) / 500.0).collect();
    let rms = |f: &dyn Fn(f64) -> f64| {
        (grid.iter().map(|&x| (f(x) - truth(x)).powi(2)).sum::<f64>() / grid.len() as f64).sqrt()
    };
    let exact = Interpolant::fit(&xs, 1, &noisy, 1, &[1.0], 0.0).unwrap();
    let smooth = Interpolant::fit(&xs, 1, &noisy, 1, &[1.0], rho).unwrap();
    let e_exact = rms(&|x| eval(&exact, &[x])[0]);
    let e_minus = rms(&|x| eval(&smooth, &[x])[0]);
    // Plus sign: dense Gaussian elimination of [Ψ + ρI, P; Pᵀ, 0].
    let m = n + 2;
    let mut a = vec![0.0; m * m];
    let mut b = vec![0.0; m];
    for i in 0..n {
        for j in 0..n {
            a[i * m + j] = (xs[i] - xs[j]).abs() + if i == j { rho } else { 0.0 };
        }
        a[i * m + n] = 1.0;
        a[i * m + n + 1] = xs[i];
        a[n * m + i] = 1.0;
        a[(n + 1) * m + i] = xs[i];
        b[i] = noisy[i];
    }
    let sol = gauss(a, b, m);
    let plus = |x: f64| sol[n] + sol[n + 1] * x + (0..n).map(|i| sol[i] * (x - xs[i]).abs()).sum::<f64>();
    let e_plus = rms(&plus);
    assert!(e_minus < 0.7 * e_exact, "−ρ should denoise: {e_minus} vs exact {e_exact}");
    assert!(e_plus > e_exact, "+ρ should be worse than exact: {e_plus} vs {e_exact}");
    assert!(e_plus > e_minus);
}

fn gauss(mut a: Vec<f64>, mut b: Vec<f64>, m: usize) -> Vec<f64> {
    for c in 0..m {
        let p = (c..m).max_by(|&i, &j| a[i * m + c].abs().total_cmp(&a[j * m + c].abs())).unwrap();
        for k in 0..m {
            a.swap(c * m + k, p * m + k);
        }
        b.swap(c, p);
        for r in c + 1..m {
            let f = a[r * m + c] / a[c * m + c];
            for k in c..m {
                a[r * m + k] -= f * a[c * m + k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; m];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|k| a[r * m + k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r * m + r];
    }
    x
}
