//! A DiLiGenT-MV object folder through the binary: fit on three views, evaluate a fourth (held
//! out), render it from its own camera. The folder is the synthetic object of
//! `refshare_capture::fixtures::diligent_mv`, written in the benchmark's layout and conventions.

use refshare_capture::fixtures::diligent_mv as synthetic;
mod common;

use common::{ok, scratch};

#[test]
fn a_diligent_mv_folder_fits_on_some_views_and_predicts_a_held_out_one() {
    let dir = scratch("e2e");
    let obj = dir.join("spherePNG");
    synthetic::write(&obj, 4);
    let model = dir.join("m.rsm");
    let inputs: Vec<String> = (1..=3)
        .flat_map(|v| (1..=synthetic::LIGHTS_PS.len()).map(move |i| format!("view_{v:02}/{i:03}.png")))
        .collect();
    let (o, m) = (obj.to_str().unwrap(), model.to_str().unwrap());
    let fit = ok(&["fit", "--capture", o, "--model", "albedo", "--inputs", &inputs.join(","), "--out", m]);
    assert!(fit.contains("3 view(s)"), "{fit}");
    let all = ok(&["eval", "--model", m, "--capture", o, "--images", "all"]);
    // Measured: 0.010-0.011 on the input views (16-bit photographs of a Lambertian object, a 48 x 24
    // polygon mesh, texels of the shared surface grid).
    for v in 1..=3 {
        let line = all.lines().find(|l| l.starts_with(&format!("view view_{v:02} (input view"))).unwrap();
        let e: f64 = line.split("relative RMS ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        assert!(e < 0.02, "{line}");
    }
    let heldout: Vec<String> =
        (1..=synthetic::LIGHTS_PS.len()).map(|i| format!("view_04/{i:03}.png")).collect();
    let json = ok(&["eval", "--model", m, "--capture", o, "--images", &heldout.join(","), "--json"]);
    let start = json.find('{').unwrap();
    let v: serde_json::Value =
        serde_json::Deserializer::from_str(&json[start..]).into_iter().next().unwrap().unwrap();
    let err = v["report"]["relative_rms"].as_f64().unwrap();
    // Measured 0.082: the held-out view, 34 degrees beyond the last input view, sees a strip of
    // the sphere no input view saw; everywhere else it is predicted as well as the inputs.
    assert!(err < 0.12, "held-out view relative RMS {err}");
    assert_eq!(v["views"][0]["kind"], "held-out view", "{v}");
    // Error maps: a folder per view with scored images, each with its maps and its picture grid.
    let maps = dir.join("maps");
    let two: Vec<String> = [(1, 1), (4, 2)].iter().map(|(v, i)| format!("view_{v:02}/{i:03}.png")).collect();
    ok(&[
        "eval",
        "--model",
        m,
        "--capture",
        o,
        "--images",
        &two.join(","),
        "--error-maps",
        maps.to_str().unwrap(),
    ]);
    for (view, image) in [("view_01", "001"), ("view_04", "002")] {
        assert!(maps.join(view).join(format!("{image}-error.png")).is_file(), "{view}");
        assert!(maps.join(view).join("grid.png").is_file(), "{view}");
    }
    assert!(!maps.join("view_02").exists(), "a view without scored images gets no folder");
    let out = dir.join("v4.exr");
    let r =
        ok(&["render", "--model", m, "--capture", o, "--view-of", "view_04", "--out", out.to_str().unwrap()]);
    assert!(out.is_file() && r.contains("view view_04"), "{r}");
}
