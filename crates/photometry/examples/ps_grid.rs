//! Mean angular error of photometric stereo over DiLiGenT objects, for a grid of robust settings
//! (how the defaults were chosen: docs/RESULTS.md, "photometric stereo").
//!
//! `cargo run --release -p refshare-photometry --example ps_grid -- K DIR...` — K inputs chosen
//! as ER chooses them (spread_lights, seed 1); K = 0: every photo.

use refshare_capture::{load_capture, spread_lights};
use refshare_photometry::stereo::{angular_error, photometric_stereo, StereoMethod, StereoSettings};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let k: usize = args[0].parse().expect("K");
    let mut grid = vec![StereoSettings { method: StereoMethod::LeastSquares, ..Default::default() }];
    for dark in [0.2, 0.3, 0.4] {
        for bright in [0.3, 0.4, 0.5] {
            for sig in [1.0, 1.25, 1.5] {
                grid.push(StereoSettings {
                    dark_share: dark,
                    bright_share: bright,
                    reject_sigmas: sig,
                    ..Default::default()
                });
            }
        }
    }
    print!("{:<28}", "settings");
    for dir in &args[1..] {
        print!(
            " {:>8}",
            dir.rsplit('/').next().unwrap().trim_start_matches("diligent8-").trim_start_matches("diligent-")
        );
    }
    println!();
    let captures: Vec<_> = args[1..].iter().map(|d| load_capture(std::path::Path::new(d)).unwrap()).collect();
    for s in &grid {
        let label = match s.method {
            StereoMethod::LeastSquares => "least-squares".to_string(),
            StereoMethod::Robust => format!("d{} b{} s{}", s.dark_share, s.bright_share, s.reject_sigmas),
        };
        print!("{label:<28}");
        for c in &captures {
            let all: Vec<usize> = (0..c.images.len()).collect();
            let used = if k == 0 { all.clone() } else { spread_lights(c, &all, k, 1) };
            let r = photometric_stereo(c, &used, s).unwrap();
            let (mean, _) = angular_error(&r.normal, &c.geometry.normal, &c.geometry.mask).unwrap();
            print!(" {mean:>8.2}");
        }
        println!();
    }
}
