//! The command line as a user meets it: exit codes (0 ok, 2 bad input, 1 failed run), messages
//! that name the offending element, and the default scene's outputs.

use std::path::Path;
use std::process::{Command, Output};

fn sandswim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sandswim"))
        .args(args)
        .output()
        .expect("binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn check_prints_the_paper_robot() {
    let o = sandswim(&["check", "robots/sandfish7.urdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("7 links, 6 revolute joints"), "{out}");
    assert!(out.contains("total mass 0.7000 kg"), "{out}");
    assert!(out.contains("body length 0.3500 m"), "{out}");
    for variant in ["robots/sandfish13_thin.urdf", "robots/sandfish7_wedge.urdf"] {
        let o = sandswim(&["check", variant]);
        assert_eq!(o.status.code(), Some(0), "{variant}: {}", stderr(&o));
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const GOOD_LINK: &str = r#"<link name="a"><inertial><mass value="1"/>
  <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#;

#[test]
fn bad_urdfs_exit_2_naming_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "missing link",
            format!(r#"<robot name="r">{GOOD_LINK}<joint name="j" type="revolute"><parent link="a"/><child link="ghost"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#),
            "ghost",
        ),
        (
            "negative mass",
            r#"<robot name="r"><link name="neg"><inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#.to_string(),
            "neg",
        ),
        (
            "unknown joint type",
            format!(r#"<robot name="r">{GOOD_LINK}{}<joint name="jx" type="hinge"><parent link="a"/><child link="b"/></joint></robot>"#, GOOD_LINK.replace("\"a\"", "\"b\"")),
            "jx",
        ),
        (
            "zero axis",
            format!(r#"<robot name="r">{GOOD_LINK}{}<joint name="jz" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#, GOOD_LINK.replace("\"a\"", "\"b\"")),
            "jz",
        ),
    ];
    for (what, xml, name) in cases {
        let f = write(dir.path(), "bad.urdf", &xml);
        let o = sandswim(&["check", &f]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains(name),
            "{what}: message does not name '{name}': {err}"
        );
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
}

#[test]
fn bad_scenes_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("configs/vacuum.toml")
        .unwrap()
        .replace("../robots/sandfish7.urdf", "builtin:sandfish7");
    let unknown = write(
        dir.path(),
        "unknown.toml",
        &base.replace("[medium]", "[medium]\nviscosity = 3"),
    );
    let o = sandswim(&["run", &unknown, "--out", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("viscosity"), "{}", stderr(&o));
    let good = write(dir.path(), "good.toml", &base);
    let o = sandswim(&["run", &good, "--set", "time.dt_s=-1e-5"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("time.dt_s"), "{}", stderr(&o));
}

#[test]
fn default_scene_writes_every_summary_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // Shortened to 0.1 s (the default swims 2 s; its bed, ≈1e4 coarse grains, is poured first).
    let o = sandswim(&[
        "run",
        "--set",
        "time.duration_s=0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "scene",
        "medium",
        "completed",
        "error",
        "sim_time_s",
        "wall_time_s",
        "steps",
        "dt_s",
        "time_step",
        "impacts",
        "particles",
        "body_length_m",
        "frequency_hz",
        "wave_speed_m_s",
        "forward_speed_m_s",
        "body_lengths_per_cycle",
        "eta",
        "com_displacement_m",
        "joint_tracking_rms_rad",
    ] {
        assert!(v.get(key).is_some(), "summary.json lacks '{key}': {text}");
    }
    assert_eq!(v["completed"], true);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with("time_s,com_x_m"));
    assert!(csv.lines().count() > 5);
    assert_eq!(v["medium"], "dem");
    assert!(v["particles"].as_u64().unwrap() > 5000);
}

/// `bench dem --repeats K` times K segments and reports their median: K rates, the headline
/// between the slowest and the fastest, the list counters of the settled bed (no rebuild in
/// 3 × 20 steps; the close list shorter than the Verlet list); `--repeats 0` is refused.
#[test]
fn bench_dem_reports_the_median_of_its_segments() {
    let o = sandswim(&[
        "bench",
        "dem",
        "--particles",
        "10000",
        "--steps",
        "20",
        "--repeats",
        "3",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rates: Vec<f64> = r["segment_rates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(rates.len(), 3);
    let median = r["particle_steps_per_s"].as_f64().unwrap();
    let lo = rates.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = rates.iter().cloned().fold(0.0, f64::max);
    assert!(lo <= median && median <= hi, "{median} outside {rates:?}");
    assert!(
        rates.contains(&median),
        "an odd count's median is one of the rates"
    );
    assert_eq!(r["neighbour_rebuilds"].as_u64(), Some(0));
    let (all, close) = (
        r["mean_neighbours"].as_f64().unwrap(),
        r["mean_close_neighbours"].as_f64().unwrap(),
    );
    assert!(close > 0.5 * all && close < 0.9 * all, "{close} of {all}");
    let o = sandswim(&["bench", "dem", "--repeats", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--repeats"), "{}", stderr(&o));
}
