//! External controllers: the Python open-loop wave (examples/wave_controller.py) against the
//! built-in wave, the failures of a controller process, and trajectory playback of a recorded
//! run. All in vacuum at dt 5e-5 s, ≤ 1 s simulated, controllers at 1 kHz.

use sandswim::scene::LoadedScene;
use std::path::{Path, PathBuf};

const THETA0: f64 = 1.0;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A vacuum scene (configs/vacuum.toml's robot and servos) with `controller` as the
/// `[controller]` table body.
fn scene_text(controller: &str, duration_s: f64, sample_hz: f64) -> String {
    format!(
        r#"gravity_m_s2 = [0.0, 0.0, 0.0]
[robot]
urdf = "{urdf}"
[servo]
max_speed_rad_s = 7.5
max_torque_n_m = 2.9
[controller]
{controller}
[medium]
kind = "vacuum"
[time]
duration_s = {duration_s}
dt_s = 5e-5
[output]
sample_hz = {sample_hz}
"#,
        urdf = root().join("robots/sandfish7.urdf").display()
    )
}

fn builtin_wave() -> String {
    format!(
        "kind = \"wave\"\nfrequency_hz = 1.0\nperiods_on_body = 1.0\n\
         joint_amplitude_rad = {THETA0}\nramp_s = 0.5\nrate_hz = 1000"
    )
}

fn python_wave(extra: &[&str]) -> String {
    let script = root().join("examples/wave_controller.py");
    let mut args = vec![
        "python3".to_string(),
        script.display().to_string(),
        "--amplitude".into(),
        THETA0.to_string(),
        "--frequency".into(),
        "1.0".into(),
        "--periods".into(),
        "1.0".into(),
        "--ramp".into(),
        "0.5".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let quoted: Vec<String> = args.iter().map(|a| format!("{a:?}")).collect();
    format!(
        "kind = \"process\"\ncommand = [{}]\nrate_hz = 1000\ntimeout_s = 5",
        quoted.join(", ")
    )
}

/// Writes the scene into `dir/scene.toml`, runs it into `dir/out`.
fn run(
    dir: &Path,
    text: &str,
) -> (
    sandswim::Result<sandswim::output::summary::Summary>,
    PathBuf,
) {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = LoadedScene::from_file(&path, &[]).unwrap();
    let out = dir.join("out");
    let r = sandswim::run::run_scene(&scene, &out, &Default::default());
    (r, out)
}

/// timeseries.csv as header and rows of numbers.
fn series(out: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Largest difference between two runs over the columns whose name ends with `suffix`.
fn max_diff(a: &Path, b: &Path, pred: impl Fn(&str) -> bool) -> f64 {
    let (ha, ra) = series(a);
    let (hb, rb) = series(b);
    assert_eq!(ha, hb);
    assert_eq!(ra.len(), rb.len());
    let cols: Vec<usize> = (0..ha.len()).filter(|&c| pred(&ha[c])).collect();
    assert!(!cols.is_empty());
    ra.iter()
        .zip(&rb)
        .flat_map(|(x, y)| cols.iter().map(move |&c| (x[c] - y[c]).abs()))
        .fold(0.0, f64::max)
}

fn is_angle(c: &str) -> bool {
    c.ends_with("_angle_rad")
}
fn is_com(c: &str) -> bool {
    c.starts_with("com_")
}

#[test]
fn python_wave_reproduces_the_builtin_wave() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("builtin"), dir.path().join("python"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let (ra, out_a) = run(&a, &scene_text(&builtin_wave(), 1.0, 100.0));
    let (rb, out_b) = run(&b, &scene_text(&python_wave(&[]), 1.0, 100.0));
    ra.unwrap();
    let s = rb.unwrap();
    assert!(s.completed);
    let angle = max_diff(&out_a, &out_b, is_angle);
    let com = max_diff(&out_a, &out_b, is_com);
    eprintln!("python vs built-in wave: max |Δangle| {angle:e} rad, max |ΔCOM| {com:e} m");
    // The script repeats the Rust arithmetic term by term and JSON round-trips f64 exactly,
    // so the targets agree to libm rounding (measured: identical, 0 difference at the CSV's
    // 1e-9 resolution); 1e-8 rad / 1e-8 m leave room for a 1-ulp libm difference to grow
    // through the dynamics, and are 1e-8 of the 1 rad amplitude.
    assert!(angle < 1e-8, "joint angles differ by {angle} rad");
    assert!(com < 1e-8, "COM paths differ by {com} m");
    let log = std::fs::read_to_string(out_b.join("controller.log")).unwrap();
    assert!(log.contains("hello: robot"), "{log}");
}

#[test]
fn latency_delays_the_targets_by_whole_ticks() {
    // 10 ticks at 1 kHz = 10 ms = one 100 Hz row: the process run's target column at row i + 1
    // is the built-in run's at row i. Before the first delayed targets arrive the joints hold
    // their start angles (0).
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("builtin"), dir.path().join("late"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let (ra, out_a) = run(&a, &scene_text(&builtin_wave(), 0.3, 100.0));
    let late = python_wave(&[]) + "\nlatency_ticks = 10";
    let (rb, out_b) = run(&b, &scene_text(&late, 0.3, 100.0));
    ra.unwrap();
    rb.unwrap();
    let (h, ra) = series(&out_a);
    let (_, rb) = series(&out_b);
    let targets: Vec<usize> = (0..h.len())
        .filter(|&c| h[c].ends_with("_target_rad"))
        .collect();
    for &c in &targets {
        assert_eq!(rb[0][c], 0.0);
        for i in 0..ra.len() - 1 {
            assert!((rb[i + 1][c] - ra[i][c]).abs() < 1e-12, "{} row {i}", h[c]);
        }
    }
}

/// A run that must fail: the error text contains `expect`, and the outputs are valid.
fn assert_fails(extra: &[&str], expect: &[&str], timeout_s: Option<f64>) {
    let dir = tempfile::tempdir().unwrap();
    let mut ctl = python_wave(extra);
    if let Some(t) = timeout_s {
        ctl = ctl.replace("timeout_s = 5", &format!("timeout_s = {t}"));
    }
    let (r, out) = run(dir.path(), &scene_text(&ctl, 0.5, 100.0));
    let e = r.unwrap_err();
    assert!(matches!(e, sandswim::Error::Run(_)), "{e:?}");
    let msg = e.to_string();
    for x in expect {
        assert!(msg.contains(x), "{x:?} not in: {msg}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["error"].as_str().unwrap(), msg);
    let (header, rows) = series(&out);
    assert_eq!(header[0], "time_s");
    // Tick 50 at 1 kHz is t = 0.05 s: 5 rows at 100 Hz before it.
    assert!(rows.len() >= 4 && rows.len() <= 6, "{} rows", rows.len());
    assert!(rows.iter().all(|r| r.len() == header.len()));
}

#[test]
fn controller_that_exits_stops_the_run() {
    assert_fails(
        &["--exit-after", "50"],
        &["tick 50", "exited with exit status: 3", "controller.log"],
        None,
    );
}

#[test]
fn malformed_line_stops_the_run() {
    assert_fails(
        &["--bad-line-at", "50"],
        &["tick 50", "malformed line", "`this is not json`"],
        None,
    );
}

#[test]
fn nan_target_stops_the_run() {
    assert_fails(&["--nan-at", "50"], &["tick 50", "NaN"], None);
}

#[test]
fn wrong_tick_stops_the_run() {
    assert_fails(
        &["--wrong-tick-at", "50"],
        &[
            "tick 50",
            "targets for tick 51, expected tick 50",
            "`{\"type\": \"targets\", \"tick\": 51,",
        ],
        None,
    );
}

#[test]
fn wrong_array_length_stops_the_run() {
    assert_fails(
        &["--short-at", "50"],
        &["tick 50", "position_rad has 5 values for 6 joints"],
        None,
    );
}

#[test]
fn hanging_controller_times_out() {
    assert_fails(
        &["--hang-at", "50"],
        &["tick 50", "no targets for tick 50 within timeout_s = 2 s"],
        Some(2.0),
    );
}

#[test]
fn target_outside_the_joint_limits_stops_the_run() {
    // θ₀ = 2 rad exceeds the ±1.57 rad limits during the ramp-in.
    let dir = tempfile::tempdir().unwrap();
    let ctl = python_wave(&[]).replace(
        &format!("\"--amplitude\", \"{THETA0}\""),
        "\"--amplitude\", \"2\"",
    );
    let (r, _) = run(dir.path(), &scene_text(&ctl, 0.5, 100.0));
    let msg = r.unwrap_err().to_string();
    assert!(
        msg.contains("outside the joint's limits [-1.57, 1.57]"),
        "{msg}"
    );
}

#[test]
fn trajectory_playback_reproduces_a_recorded_run() {
    let dir = tempfile::tempdir().unwrap();
    let (rec, play) = (dir.path().join("rec"), dir.path().join("play"));
    std::fs::create_dir_all(&rec).unwrap();
    std::fs::create_dir_all(&play).unwrap();
    // The target column at row t is the target held during the step that ends at t, computed
    // at the last tick before it: playback lags the recording by one control period. So the
    // recording ticks and samples every step (5e-5 s), and playback ticks every step.
    let wave = builtin_wave().replace("rate_hz = 1000", "");
    let (r, out_rec) = run(&rec, &scene_text(&wave, 1.0, 20000.0));
    r.unwrap();
    let file = out_rec.join("timeseries.csv");
    let ctl = format!(
        "kind = \"trajectory\"\nfile = {:?}\ninterpolation = \"linear\"",
        file.display().to_string()
    );
    let (r, out_play) = run(&play, &scene_text(&ctl, 1.0, 20000.0));
    r.unwrap();
    let angle = max_diff(&out_rec, &out_play, is_angle);
    eprintln!("trajectory playback: max |Δangle| {angle:e} rad");
    // The one-step lag (5e-5 s) is ≈ 3e-4 rad at the peak joint speed 6.3 rad/s;
    // interpolation error between 5e-5 s samples is negligible (θ₀ω²h²/8 ≈ 1e-8 rad).
    // 1e-3 rad (0.1 % of θ₀) bounds it.
    assert!(angle < 1e-3, "joint angles differ by {angle} rad");
}

#[test]
fn trajectory_missing_joints_are_named() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.csv"), "time_s,j1,j2\n0,0,0\n1,0,0\n").unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(
        &path,
        scene_text("kind = \"trajectory\"\nfile = \"t.csv\"", 0.1, 100.0),
    )
    .unwrap();
    let scene = LoadedScene::from_file(&path, &[]).unwrap();
    let e = sandswim::setup::build(&scene).err().unwrap().to_string();
    assert!(e.contains("j3, j4, j5, j6"), "{e}");
}

#[test]
fn torque_targets_drive_the_joints_and_the_state_carries_com_velocity_and_link_wrenches() {
    // A process that checks the optional state fields and replies with a constant torque:
    // 1e-4 N·m per joint on links of ≈ 1e-5 kg·m² spins them to ≈ 0.4 rad/s in 0.05 s, far
    // below the 7.5 rad/s no-load speed, so the torque–speed limit leaves it whole: the
    // reported (= applied) torque is exactly 1e-4 N·m and the joints move. (0.01 N·m would
    // reach the no-load speed within 10 ms and be cut by the curve.)
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("torque.py");
    std::fs::write(
        &script,
        r#"import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m["type"] == "hello":
        n = len(m["joints"])
        print(json.dumps({"type": "ready"}), flush=True)
    elif m["type"] == "state":
        w = m.get("link_wrenches")
        ok = len(m["com_velocity_m_s"]) == 3 and w is not None and len(w["force_n"]) == n + 1
        if not ok:
            print(json.dumps({"type": "error", "message": "state lacks fields"}), flush=True)
            continue
        print(json.dumps({"type": "targets", "tick": m["tick"], "torque_n_m": [1e-4] * n}),
              flush=True)
    elif m["type"] == "bye":
        break
"#,
    )
    .unwrap();
    let controller = format!(
        "kind = \"process\"\ncommand = [\"python3\", {:?}]\nrate_hz = 1000\nlink_wrenches = true",
        script.display().to_string()
    );
    let (r, out) = run(dir.path(), &scene_text(&controller, 0.05, 1000.0));
    r.unwrap();
    let (header, rows) = series(&out);
    let last = rows.last().unwrap();
    let mut torques = 0;
    for (c, name) in header.iter().enumerate() {
        if name.ends_with("_torque_n_m") {
            torques += 1;
            for row in &rows[1..] {
                assert!((row[c] - 1e-4).abs() < 1e-12, "{name} = {}", row[c]);
            }
        }
        if name.ends_with("_velocity_rad_s") {
            assert!(
                last[c].abs() > 1e-3,
                "{name} = {}: the joint did not move",
                last[c]
            );
        }
    }
    assert_eq!(torques, 6);
}
