//! The LAMMPS medium (feature `lammps`) against the native DEM on the same bed, and sandswim
//! under `mpirun`; last, the input script's text. Run by `.ci/run` after installing
//! liblammps-dev, libopenmpi-dev and openmpi-bin: `cargo test --release --features lammps
//! --test lammps`.
//!
//! Why the tolerances are what they are: both engines start from the same grains with the same
//! ids (the bed minus the grains inside the robot, written to LAMMPS with 17 digits), the
//! coupling is one code over both engines' grains, and LAMMPS's `pair granular` with
//! `limit_damping` is the native law except for the native slip-speed scale v_reg of the
//! friction ramp. So until a light contact first slips slower than v_reg the link wrenches
//! are the same doubles (measured: the first 17 steps identical to the bit, then 1.6e-7
//! relative); the test asks for 1e-12 over the first 10 steps. Between 1 and 2 ranks only
//! the order of the sums over the ranks' grains differs (measured 3e-20 relative over 20
//! steps); the test asks for 1e-12.
#![cfg(feature = "lammps")]

use sandswim::medium::grains::{ContactParams, RollingResistance, TangentialHistory};
use sandswim::medium::lammps::engine::LammpsBed;
use sandswim::medium::lammps::script::input;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_sandswim");

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// `sandswim ARGS` alone (`np` = 0) or under `mpirun -np NP`.
fn sandswim(np: usize, args: &[&str]) {
    let mut c = if np == 0 {
        Command::new(BIN)
    } else {
        let mut c = Command::new("mpirun");
        c.args(["-np", &np.to_string(), "--oversubscribe", BIN]);
        // CI runs as root, which Open MPI refuses unless told
        c.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        c
    };
    let out = c.args(args).output().expect("sandswim (or mpirun) runs");
    assert!(
        out.status.success(),
        "sandswim {args:?} on {np} ranks failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The paper's 6 mm bed (the peers' LAMMPS bed, 10 108 grains) 4 × 2 copies, a sandfish 4 cm
/// deep starting its wave, every step sampled with the link wrenches.
fn swim_scene(dir: &Path, kind: &str, steps: usize) -> PathBuf {
    let text = format!(
        r#"
name = "lammps-vs-dem"
[robot]
urdf = "{urdf}"
[controller]
kind = "wave"
frequency_hz = 2.0
periods_on_body = 1.0
amplitude_over_wavelength = 0.2
ramp_s = 0.1
[medium]
kind = "{kind}"
bed = "{bed}"
bed_replicate = [4, 2]
burial_depth_m = 0.04
[time]
duration_s = {dur}
dt_s = 4e-5
[output]
sample_hz = 25000
link_wrenches = true
"#,
        urdf = repo("robots/sandfish7.urdf").display(),
        bed = repo("tests/fixtures/bed_plastic6mm.data.gz").display(),
        dur = steps as f64 * 4e-5,
    );
    let p = dir.join(format!("{kind}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// (header, rows) of a timeseries.csv.
fn series(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// Relative difference of the link-wrench columns of two runs, row by row.
fn wrench_differences(a: &Path, b: &Path) -> Vec<(f64, f64)> {
    let (head, ra) = series(a);
    let (hb, rb) = series(b);
    assert_eq!(head, hb);
    let cols: Vec<usize> = head
        .iter()
        .enumerate()
        .filter(|(_, h)| h.ends_with("_n") || h.ends_with("_n_m"))
        .map(|(i, _)| i)
        .collect();
    assert!(cols.len() >= 6 * 7, "a wrench per link: {head:?}");
    ra.iter()
        .zip(&rb)
        .map(|(x, y)| {
            let d: f64 = cols.iter().map(|&i| (x[i] - y[i]).powi(2)).sum();
            let n: f64 = cols.iter().map(|&i| x[i].powi(2)).sum();
            (d.sqrt(), n.sqrt())
        })
        .collect()
}

#[test]
fn first_steps_link_wrenches_match_the_native_dem_on_one_and_two_ranks() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let steps = 20;
    let native = swim_scene(d, "dem", steps);
    let lammps = swim_scene(d, "lammps", steps);
    let out = |n: &str| d.join(n);
    sandswim(
        0,
        &[
            "run",
            native.to_str().unwrap(),
            "--out",
            out("dem").to_str().unwrap(),
        ],
    );
    for np in [1, 2] {
        let o = out(&format!("lammps{np}"));
        sandswim(
            np,
            &[
                "run",
                lammps.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
            ],
        );
    }
    let one = wrench_differences(&out("dem"), &out("lammps1"));
    // the robot is pushing grains: the wrenches are not trivially zero
    assert!(one[10].1 > 0.1, "wrench norm at step 10: {} N", one[10].1);
    for (k, &(diff, norm)) in one.iter().enumerate().take(10) {
        assert!(
            diff <= 1e-12 * norm.max(1e-300) || diff == 0.0,
            "step {k}: native vs LAMMPS {diff:e} of {norm:e}"
        );
    }
    let two = wrench_differences(&out("lammps1"), &out("lammps2"));
    for (k, &(diff, norm)) in two.iter().enumerate() {
        assert!(
            diff <= 1e-12 * norm || diff == 0.0,
            "step {k}: 1 vs 2 ranks {diff:e} of {norm:e}"
        );
    }
    // rank 0 alone wrote outputs
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out("lammps2").join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(s["completed"], true);
}

#[test]
fn a_vacuum_run_under_two_ranks_is_the_single_process_run() {
    // every rank advances the same robot; rank 0 writes: its time series is the lone run's,
    // to the byte (the robot in vacuum keeps its momentum to rounding: tests/impulse_momentum.rs)
    let tmp = tempfile::tempdir().unwrap();
    let scene = repo("configs/vacuum.toml");
    let (a, b) = (tmp.path().join("alone"), tmp.path().join("mpi"));
    let args = |o: &Path| {
        vec![
            "run".to_string(),
            scene.to_str().unwrap().to_string(),
            "--set".into(),
            "time.duration_s=0.2".into(),
            "--out".into(),
            o.to_str().unwrap().to_string(),
        ]
    };
    let run = |np: usize, o: &Path| {
        let v = args(o);
        let v: Vec<&str> = v.iter().map(String::as_str).collect();
        sandswim(np, &v);
    };
    run(0, &a);
    run(2, &b);
    let read = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(read(&a) == read(&b), "the time series differ");
}

#[test]
fn the_lammps_medium_refuses_an_active_region() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = swim_scene(tmp.path(), "lammps", 2);
    let out = Command::new(BIN)
        .args([
            "run",
            scene.to_str().unwrap(),
            "--set",
            "medium.active_region.enabled=true",
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("active_region"), "{err}");
}

#[test]
fn the_tangential_spring_reaches_lammps_and_is_the_same_on_one_and_two_ranks() {
    // The spring's state lives on each contact (LAMMPS keeps it across list rebuilds and
    // ranks): splitting the bed over two ranks must give the one-rank wrenches to round-off,
    // and the spring must change them (the first steps load contacts that were at rest, where
    // the sliding law's friction is its slip ramp and the spring's is kt·a·ξ).
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let scene = swim_scene(d, "lammps", 20);
    let run = |np: usize, name: &str, spring: bool| {
        let o = d.join(name);
        let mut args = vec!["run", scene.to_str().unwrap(), "--out", o.to_str().unwrap()];
        if spring {
            args.extend(["--set", "medium.tangential_history={}"]);
        }
        sandswim(np, &args);
        o
    };
    let sliding = run(1, "sliding", false);
    let one = run(1, "spring1", true);
    let two = run(2, "spring2", true);
    for (k, &(diff, norm)) in wrench_differences(&one, &two).iter().enumerate() {
        assert!(
            diff <= 1e-12 * norm || diff == 0.0,
            "step {k}: spring, 1 vs 2 ranks {diff:e} of {norm:e}"
        );
    }
    let change = wrench_differences(&sliding, &one);
    let (diff, norm) = change[change.len() - 1];
    assert!(
        diff > 1e-6 * norm,
        "the spring left the wrenches unchanged: {diff:e} of {norm:e}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["medium_parameters"]["tangential_history"], 1.0);
    assert_eq!(s["medium_parameters"]["poisson_ratio"], 0.35);
}

// The input script as text: the law's coefficients where LAMMPS reads them. (Here rather than in
// the library's own tests, which would need a second build of the library, with cfg(test).)

fn coeff(script: &str, prefix: &str) -> Vec<String> {
    let line = script
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` in\n{script}"));
    line.split_whitespace().map(String::from).collect()
}

/// The number after `word` in a LAMMPS command.
fn after(words: &[String], word: &str, k: usize) -> f64 {
    let i = words.iter().position(|w| w == word).unwrap();
    words[i + k].parse().unwrap()
}

#[test]
fn the_spring_is_mindlin_with_the_hertz_stiffness_of_the_papers_k() {
    let bed = LammpsBed {
        states: Vec::new(),
        size: [0.12, 0.12, 0.2],
        periodic: [true, false],
        copies: [3, 1],
    };
    let c = ContactParams::default();
    let (d, rho) = (0.006, 1030.0);
    let sliding = input("b.data", &bed, &c, None, None, d, rho, 9.81, 4e-5, 0.1);
    let h = TangentialHistory::default();
    let spring = input("b.data", &bed, &c, Some(&h), None, d, rho, 9.81, 4e-5, 0.1);
    // LAMMPS makes the copies, right after reading the bed
    let lines: Vec<&str> = sliding.lines().collect();
    let read = lines
        .iter()
        .position(|l| l.starts_with("read_data"))
        .unwrap();
    assert_eq!(lines[read + 1], "replicate 3 1 1");
    // without it, the peers' friction ramp, unchanged
    let pair = coeff(&sliding, "pair_coeff");
    assert_eq!(after(&pair, "linear_nohistory", 1), c.x_gt);
    assert_eq!(after(&pair, "linear_nohistory", 2), c.mu_pp);
    // with it, on grains and on each wall: kt = 3(1 − ν)/(2 − ν)·kn, kn the Hertz prefactor
    for (prefix, mu) in [
        ("pair_coeff", c.mu_pp),
        ("fix floor", c.mu_wall),
        ("fix wally", c.mu_wall),
    ] {
        let w = coeff(&spring, prefix);
        let kn = after(&w, "hertz", 1);
        let kt = after(&w, "mindlin", 1);
        let nu = h.poisson_ratio;
        let want = 3.0 * (1.0 - nu) / (2.0 - nu);
        assert!((kt / kn - want).abs() < 1e-12, "{prefix}: {kt} / {kn}");
        assert_eq!(after(&w, "mindlin", 2), h.damping);
        assert_eq!(after(&w, "mindlin", 3), mu);
        assert!(!w.iter().any(|x| x == "linear_nohistory"), "{prefix}");
    }
    // rolling resistance: the sds spring and dashpot of a bed contact at δ = 10 µm
    // (1.5·k·√δ, Gn·√δ) and the scene's µ_roll, on grains and walls
    let r = RollingResistance { mu: 0.1 };
    let rolling = input("b.data", &bed, &c, None, Some(&r), d, rho, 9.81, 4e-5, 0.1);
    for prefix in ["pair_coeff", "fix floor", "fix wally"] {
        let w = coeff(&rolling, prefix);
        let kr = after(&w, "sds", 1);
        assert!(
            (kr - 1.5 * 2e5 * 1e-5f64.sqrt()).abs() < 1e-9,
            "{prefix}: {kr}"
        );
        assert!((after(&w, "sds", 2) - 5.0 * 1e-5f64.sqrt()).abs() < 1e-15);
        assert_eq!(after(&w, "sds", 3), 0.1);
        assert_eq!(
            after(&w, "linear_nohistory", 2),
            if prefix == "pair_coeff" {
                c.mu_pp
            } else {
                c.mu_wall
            }
        );
    }
}
