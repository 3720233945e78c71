//! `sandswim drag`: the intruder experiment (docs/drag.md "The intruder experiment").
//!
//! Physics, on the LAMMPS peer bed (10 108 grains of 6 mm plastic, periodic 0.12 m, 0.13 m
//! deep) with an infinite 6 mm rod (a cylinder spanning the periodic width) dragged broadside
//! at 0.1 m/s, a slow, frictional drag (inertial number ≈ 0.1 m/s · 6 mm / (6 mm · √(g·z)) ≈
//! 0.1 at the shallower depth, quasi-static):
//! * Lithostatic scaling (Albert et al., PRL 82, 205 (1999): slow drag independent of speed, its
//!   force per length linear in depth; the same in sandswim's rod set 2–8 cm, docs/validation.md
//!   "Validation"): the drag at 6 cm is twice that at 3 cm, asserted within 1.6–2.5. The band: each
//!   mean is over 2 cm of travel, so ±5–8 % block error each, and at 3 cm (5 grain diameters) the
//!   free surface heaves ahead of the rod, which is what a linear law neglects.
//! * Mirror symmetry of the set-up across the xz plane: the mean side force vanishes, within
//!   3 standard errors plus 2 % of the drag.
//! * Lift on a circular rod is upward (Ding, Gravish & Goldman, PRL 106, 028001 (2011): "upwards
//!   on the square and circular rods"): the mean of the two depths' lifts is positive by more
//!   than 3 of its standard errors (measured 0.128 ± 0.026 N).
//! * Bookkeeping: drag.csv's rows after the transient average to summary.json's mean (the rows
//!   are interval means that tile the blocks exactly), to 1e-9.
//!
//! Every spec error exits 2 naming the spec, the field and what would be valid.

use std::path::Path;
use std::process::{Command, Output};

fn sandswim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sandswim"))
        .args(args)
        .output()
        .expect("binary runs")
}

fn fixture() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/bed_plastic6mm.data.gz")
        .display()
        .to_string()
}

fn spec(intruder: &str, motion: &str) -> String {
    format!(
        r#"
bed = "{}"
threads = 2
dt_s = 4e-5
[intruder]
{intruder}
[motion]
{motion}
"#,
        fixture()
    )
}

const ROD: &str = "shape = \"cylinder\"\nradius_m = 0.003\nspan = \"y\"";
const ROD_MOTION: &str = "depth_m = [0.03, 0.06]\nspeed_m_s = 0.1\nyaw_deg = 90\nsettle_s = \
                          0.02\ntravel_m = 0.03\ntransient_m = 0.01\nblocks = 8";

#[test]
fn an_infinite_rod_drags_lithostatically_symmetrically_and_lifts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rod.toml");
    std::fs::write(&path, spec(ROD, ROD_MOTION)).unwrap();
    let out = dir.path().join("out");
    let o = sandswim(&[
        "drag",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["completed"], true);
    let case = |k: usize, f: &str| {
        let c = &s["cases"][k][f];
        (
            c["mean"].as_f64().unwrap(),
            c["std_error"].as_f64().unwrap(),
        )
    };
    let (shallow, deep) = (case(0, "drag_n"), case(1, "drag_n"));
    eprintln!(
        "drag {shallow:?} at 3 cm, {deep:?} at 6 cm; lift {:?} {:?}",
        case(0, "lift_n"),
        case(1, "lift_n")
    );
    let ratio = deep.0 / shallow.0;
    assert!(
        (1.6..=2.5).contains(&ratio),
        "drag 6 cm / 3 cm = {ratio:.3}"
    );
    for k in 0..2 {
        let (drag, _) = case(k, "drag_n");
        let (side, side_se) = case(k, "side_n");
        assert!(
            side.abs() < 3.0 * side_se + 0.02 * drag,
            "side {side} ± {side_se}"
        );
    }
    // the two depths' lifts together (independent runs): positive by 3 standard errors
    let ((l0, e0), (l1, e1)) = (case(0, "lift_n"), case(1, "lift_n"));
    let (lift, lift_se) = (0.5 * (l0 + l1), 0.5 * (e0 * e0 + e1 * e1).sqrt());
    assert!(lift > 3.0 * lift_se, "mean lift {lift} ± {lift_se}");
    // drag.csv: the rows after the transient (t > 0.1 s of motion) average to the summary's
    let csv = std::fs::read_to_string(out.join("drag.csv")).unwrap();
    let mut rows = csv.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (c_case, c_t, c_drag) = (col("case"), col("t_s"), col("drag_n"));
    let transient_s = 0.01 / 0.1;
    let after: Vec<f64> = rows
        .map(|r| {
            r.split(',')
                .map(|v| v.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[c_case] == 1.0 && r[c_t] > transient_s + 1e-9)
        .map(|r| r[c_drag])
        .collect();
    let mean = after.iter().sum::<f64>() / after.len() as f64;
    assert!(
        (mean / deep.0 - 1.0).abs() < 1e-9,
        "csv {mean} vs summary {}",
        deep.0
    );
    for f in ["drag.svg", "drag.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn bad_drag_specs_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            spec("shape = \"cone\"", ROD_MOTION),
            "unknown variant `cone`",
        ),
        (
            spec("shape = \"cylinder\"\nradius_m = 0.003", ROD_MOTION),
            "needs length_m",
        ),
        (
            spec(ROD, &ROD_MOTION.replace("yaw_deg = 90", "yaw_deg = 0")),
            "intruder.span = y",
        ),
        (
            spec(
                ROD,
                &ROD_MOTION.replace("transient_m = 0.01", "transient_m = 0.03"),
            ),
            "motion.transient_m = 0.03",
        ),
        (
            spec(ROD, &ROD_MOTION.replace("[0.03, 0.06]", "0.11")),
            "above the floor",
        ),
        (
            spec(
                ROD,
                &ROD_MOTION.replace("travel_m = 0.03", "travel_m = 0.1"),
            ),
            "its own periodic image",
        ),
        (
            spec(
                ROD,
                &ROD_MOTION.replace("speed_m_s = 0.1", "speed_m_s = -1"),
            ),
            "motion.speed_m_s = -1",
        ),
        (
            spec(
                &format!(
                    "shape = \"link\"\nurdf = \"{}/robots/sandfish7.urdf\"\nlink = \"tail9\"",
                    env!("CARGO_MANIFEST_DIR")
                ),
                ROD_MOTION,
            ),
            "intruder.link",
        ),
        (
            spec(ROD, ROD_MOTION) + "\n[contact]\nmu_pp = -0.1\n",
            "contact.mu_pp",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let o = sandswim(&[
            "drag",
            path.to_str().unwrap(),
            "--out",
            "/nonexistent/never",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert!(
            err.contains(needle) && err.contains(path.to_str().unwrap()),
            "case {k}: {err}"
        );
    }
}
