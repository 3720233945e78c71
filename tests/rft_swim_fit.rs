//! `sandswim calibrate-rft --from-swim`: the rod law fitted to the link forces a swim recorded
//! (`output.link_states`, `output.link_wrenches`; src/study/rft_calibrate/swim_fit.rs).
//!
//! The check that cannot be had from the DEM (whose "true" law is unknown): a swim in the RFT
//! medium itself, with a known rod law, fitted back. The robot is the paper's, with gravity on
//! so that it sinks (≈ 2 cm in 1.5 s: the depth exponents need a range of depths to be told
//! apart; at one depth every exponent fits alike). The known law's γ₀ and exponents lie on the
//! fit's grid, so they must come back exactly and the four C's to round-off. The only
//! inconsistency in the data is that a row's wrench was computed from the link states one step
//! (5e-5 s) before the row's states; each C is therefore allowed 0.5 % of the largest C
//! (they share units; the small C_S∥ = 0.5 N/m carries little of the force and comes back
//! 0.7 % off itself, 0.15 ‰ of C_F⊥), and the R² of each fitted component must exceed 0.999.

use std::path::PathBuf;
use std::process::Command;

const TRUTH: &str = r#"
[law]
form = "rod"
c_f_par_n_m = 8.0
c_f_perp_n_m = 22.0
c_s_par_n_m = 0.5
c_s_perp_n_m = 4.0
depth_exponent_par = 1.6
depth_exponent_perp = 0.4
end_face_width_m = 0.025
gamma0 = 10.0
reference_depth_m = 0.05
regularisation_speed_m_s = 0.001
"#;

fn sandswim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sandswim"))
}

/// A swim driven by the law `TRUTH` in a fresh directory: (the directory, the run's output).
fn swim(states: bool) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let truth = tmp.path().join("truth.toml");
    std::fs::write(&truth, TRUTH).unwrap();
    let dir = tmp.path().join("run");
    let out = sandswim()
        .args(["run", "configs/paper-rft-rod-ends.toml", "--out"])
        .arg(&dir)
        .arg("--set")
        .arg(format!("medium.coefficients=\"{}\"", truth.display()))
        .args([
            "--set",
            "time.duration_s=1.5",
            // the dt the fit-back tolerances were set at (the scene's own is 1e-3 s)
            "--set",
            "time.dt_s=5e-5",
            "--set",
            "gravity_m_s2=[0.0, 0.0, -9.81]",
            "--set",
            "output.sample_hz=200",
            "--set",
            "output.link_wrenches=true",
        ])
        .args(["--set", &format!("output.link_states={states}")])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (tmp, dir)
}

fn num(t: &toml::Table, k: &str) -> f64 {
    t[k].as_float().unwrap_or_else(|| panic!("{k}"))
}

#[test]
fn a_known_rod_law_is_fitted_back_from_a_swim_it_drove() {
    let (tmp, run) = swim(true);
    let fit = tmp.path().join("fit.toml");
    let out = sandswim()
        .args(["calibrate-rft", "--form", "rod-ends", "--from-swim"])
        .arg(&run)
        .arg("--out")
        .arg(&fit)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: toml::Table = toml::from_str(&std::fs::read_to_string(&fit).unwrap()).unwrap();
    let want: toml::Table = toml::from_str(TRUTH).unwrap();
    let (g, w) = (
        got["law"].as_table().unwrap(),
        want["law"].as_table().unwrap(),
    );
    for k in [
        "gamma0",
        "depth_exponent_perp",
        "depth_exponent_par",
        "end_face_width_m",
    ] {
        assert!(
            (num(g, k) - num(w, k)).abs() < 1e-9,
            "{k}: {} vs {}",
            num(g, k),
            num(w, k)
        );
    }
    let cs = ["c_s_perp_n_m", "c_f_perp_n_m", "c_f_par_n_m", "c_s_par_n_m"];
    let largest = cs.iter().map(|k| num(w, k).abs()).fold(0.0, f64::max);
    for k in cs {
        let err = (num(g, k) - num(w, k)).abs() / largest;
        assert!(
            err < 5e-3,
            "{k}: {} vs {} ({err:.2e})",
            num(g, k),
            num(w, k)
        );
    }
    let cal = got["calibration"].as_table().unwrap();
    let r2 = cal["r2_fx_fy_tz"].as_array().unwrap();
    assert!(r2.iter().all(|v| v.as_float().unwrap() > 0.999), "{r2:?}");
}

#[test]
fn a_swim_without_link_states_is_refused_naming_the_setting() {
    let (tmp, run) = swim(false);
    let out = sandswim()
        .args(["calibrate-rft", "--from-swim"])
        .arg(&run)
        .args(["--form", "rod", "--out"])
        .arg(tmp.path().join("fit.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("output.link_states=true"), "{err}");
}
