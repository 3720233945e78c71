//! Checkpoint and resume (src/checkpoint.rs): a run checkpointed after k steps and resumed in
//! a fresh simulation equals the uninterrupted run bit for bit — the complete dynamic state
//! (`Simulation::dynamic_state`: every particle's position, velocity, spin, force, torque and
//! last-rebuild position in slot order, the active region's flags and clocks, rapier's state
//! of the multibody, servo set points, held targets, counters) — for a DEM swim interrupted
//! mid-cycle at 1 and 2 DEM threads, and for an RFT run; and through the CLI, a run killed
//! with SIGKILL at a random (seeded) moment, or stopped with Ctrl-C (SIGINT), leaves a readable
//! checkpoint from which `sandswim resume` ends with the same `timeseries.csv` (byte for byte)
//! and `summary.json` (all but the wall-time fields and the medium's work counts) as the
//! uninterrupted run.

mod common;
use common::lattice_bed;
use sandswim::checkpoint::Checkpoint;
use sandswim::scene::LoadedScene;
use sandswim::sim::Simulation;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A DEM swim in the lattice: a 20 Hz wave (one cycle = 0.05 s = 5000 steps) so the robot
/// moves grains within a short run; the active region freezes grains at rest after 2 ms.
fn dem_scene_text(bed: &Path, surface: f64, threads: usize, duration_s: f64) -> String {
    dem_scene_text_frames(bed, surface, threads, duration_s, 0.0)
}

fn dem_scene_text_frames(
    bed: &Path,
    surface: f64,
    threads: usize,
    duration_s: f64,
    frames_hz: f64,
) -> String {
    format!(
        r#"name = "ckpt-dem"
[robot]
urdf = "builtin:sandfish7"
position_m = [0.05, 0.036, 0.0]
[controller]
kind = "wave"
frequency_hz = 20.0
joint_amplitude_rad = 0.6
ramp_s = 0.002
[medium]
kind = "dem"
bed = "{}"
burial_depth_m = {}
threads = {threads}
# a 5 d wake (not the 10 d default), so that part of this small bed is frozen at the checkpoint
active_region = {{ wake_distance_m = 0.03, sleep_time_s = 0.002, update_every_steps = 50 }}
[time]
duration_s = {duration_s}
dt_s = 1e-5
[output]
sample_hz = 2000
frames_hz = {frames_hz}
"#,
        bed.display(),
        surface - 0.014
    )
}

fn build(scene: &LoadedScene) -> Simulation {
    sandswim::setup::build(scene).unwrap().sim
}

fn steps(sim: &mut Simulation, n: u64) {
    for _ in 0..n {
        sim.step().unwrap();
    }
}

/// The DEM world's neighbour-rebuild count: the state ends with the world's counters step,
/// rebuilds, frozen_contacts (u64 each) and since_activity (u32), see `DemWorld::save_state`.
fn rebuilds(state: &[u8]) -> u64 {
    let at = state.len() - 20;
    u64::from_le_bytes(state[at..at + 8].try_into().unwrap())
}

/// N steps straight vs. k steps, checkpoint to bytes, restore into a freshly built simulation,
/// N − k steps: the final dynamic states' bytes (timers zeroed) must be equal. Returns the
/// final state and the checkpoint at k.
fn straight_vs_resumed(scene: &LoadedScene, n: u64, k: u64) -> (Vec<u8>, Vec<u8>) {
    let mut a = build(scene);
    steps(&mut a, n);
    let want = a.dynamic_state().unwrap();

    let mut b = build(scene);
    steps(&mut b, k);
    let bytes = b.save_state().unwrap();
    let at_k = b.dynamic_state().unwrap();
    drop(b);
    let mut c = build(scene);
    c.restore_state(&bytes).unwrap();
    assert_eq!(
        c.dynamic_state().unwrap(),
        at_k,
        "restored state differs from the saved one"
    );
    assert_eq!(c.steps(), k);
    if let Some(f) = c.medium().active_fraction() {
        assert!(
            f < 1.0,
            "active fraction {f} at the checkpoint: nothing frozen"
        );
    }
    steps(&mut c, n - k);
    let got = c.dynamic_state().unwrap();
    assert_eq!(got.len(), want.len());
    let first = got.iter().zip(&want).position(|(x, y)| x != y);
    assert!(
        first.is_none(),
        "resumed state differs from the uninterrupted one at byte {first:?} of {}",
        want.len()
    );
    assert_eq!(
        a.links()[0].com.to_array().map(f64::to_bits),
        c.links()[0].com.to_array().map(f64::to_bits)
    );
    (want, bytes)
}

#[test]
fn a_dem_swim_resumed_mid_cycle_equals_the_uninterrupted_run_at_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let (bed, surface) = lattice_bed(dir.path());
    let mut finals = Vec::new();
    for threads in [1, 2] {
        let text = dem_scene_text(&bed, surface, threads, 1.0);
        let scene = LoadedScene::from_str(&text, "ckpt-dem", None, &[]).unwrap();
        let probe = build(&scene);
        let n_particles = probe.medium().particle_count();
        assert!(
            n_particles > 2048,
            "{n_particles} particles: no thread pool"
        );
        drop(probe);
        // 4000 steps (40 ms); checkpoint at step 2371 (t = 23.71 ms: mid-way through the
        // first 50 ms wave cycle, between two active-region updates and two sample rows)
        let start = Instant::now();
        let (state, at_k) = straight_vs_resumed(&scene, 4000, 2371);
        let r = (rebuilds(&at_k), rebuilds(&state));
        eprintln!(
            "{threads} thread(s), {n_particles} particles: resumed == uninterrupted ({} bytes \
             of state; neighbour rebuilds {} at the checkpoint, {} at the end) in {:.1} s",
            state.len(),
            r.0,
            r.1,
            start.elapsed().as_secs_f64()
        );
        assert!(
            r.1 > r.0 + 1,
            "no neighbour rebuild after the checkpoint: {r:?}"
        );
        finals.push((scene, state, at_k));
    }
    assert!(
        finals[0].1 == finals[1].1,
        "1 and 2 threads end in different states"
    );
    // a checkpoint of the 1-thread run resumed at 2 threads ends in the same state
    let mut c = build(&finals[1].0);
    c.restore_state(&finals[0].2).unwrap();
    steps(&mut c, 4000 - 2371);
    assert!(
        c.dynamic_state().unwrap() == finals[0].1,
        "1 → 2 threads resume differs"
    );
}

#[test]
fn an_rft_run_resumed_equals_the_uninterrupted_run() {
    let scene = LoadedScene::from_file(
        &root().join("configs/paper-rft.toml"),
        &["controller.ramp_s=0.01".into()],
    )
    .unwrap();
    // dt = 5e-5: 600 steps = 30 ms, checkpoint at step 263
    let (end, _) = straight_vs_resumed(&scene, 600, 263);
    assert!(!end.is_empty());
}

#[test]
fn an_external_controller_process_is_refused_with_a_message() {
    let scene = LoadedScene::from_file(
        &root().join("configs/process-wave.toml"),
        &["time.duration_s=0.001".into()],
    )
    .unwrap();
    let Ok(setup) = sandswim::setup::build(&scene) else {
        eprintln!("skipped: the process controller cannot start here (python3?)");
        return;
    };
    let e = setup.sim.save_state().unwrap_err().to_string();
    assert!(e.contains("cannot be checkpointed"), "{e}");
}

// ---- the CLI: SIGKILL and Ctrl-C ----

fn sandswim(args: &[&str], dir: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_sandswim"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(child: std::process::Child) -> (bool, String) {
    let o = child.wait_with_output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

/// summary.json without the fields that measure this process's work: wall time, and the
/// medium's work counts (a resumed run counts from its resume, and rebuilds its close list).
fn summary_without_process_work(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = v.as_object_mut().unwrap();
    for k in [
        "wall_time_s",
        "wall_s_per_sim_s",
        "particle_steps_per_s",
        "profile_s",
        "medium_work",
    ] {
        assert!(m.remove(k).is_some(), "no {k}");
    }
    v
}

/// summary.json's `medium_work`.
fn medium_work(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["medium_work"].clone()
}

/// Every file in `dir/frames/` (name and bytes), sorted; empty without frames.
fn frames_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let Ok(rd) = std::fs::read_dir(dir.join("frames")) else {
        return Vec::new();
    };
    let mut v: Vec<_> = rd
        .map(|e| e.unwrap().path())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

fn cli_scene(dir: &Path, duration_s: f64) -> PathBuf {
    let (bed, surface) = lattice_bed(dir);
    let p = dir.join("scene.toml");
    // ParaView frames every 2.5 ms: their files and collections must come out the same too
    let text = dem_scene_text_frames(&bed, surface, 2, duration_s, 400.0);
    std::fs::write(&p, text).unwrap();
    p
}

/// The uninterrupted run, then runs stopped by `stop` (SIGKILL or SIGINT) at seeded random
/// moments after their first checkpoint, each resumed: same outputs.
fn stopped_and_resumed_equal_uninterrupted(signal: &str, seed: u64, tries: usize) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = cli_scene(d, 0.03);
    let frames = stopped_and_resumed(d, &[scene.to_str().unwrap()], "0.0017", signal, seed, tries);
    assert!(frames > 20, "{frames} frame files");
}

/// `run_args` (scene and overrides) run uninterrupted, then with `--checkpoint-every every`
/// stopped by `signal` at `tries` seeded random moments and resumed: the same outputs.
fn stopped_and_resumed(
    d: &Path,
    run_args: &[&str],
    every: &str,
    signal: &str,
    seed: u64,
    tries: usize,
) -> usize {
    let full = d.join("full");
    let t0 = Instant::now();
    let mut args = vec!["run"];
    args.extend_from_slice(run_args);
    let (ok, err) = finish(sandswim(
        &[&args[..], &["--out", full.to_str().unwrap()]].concat(),
        d,
    ));
    assert!(ok, "{err}");
    let full_s = t0.elapsed();
    let want_csv = std::fs::read(full.join("timeseries.csv")).unwrap();
    let want_frames = frames_of(&full);
    let want_summary = summary_without_process_work(&full);
    assert_eq!(want_summary["completed"], true);
    let steps = want_summary["steps"].as_u64().unwrap();
    // (DEM only: the other media report no work counts)
    let dem = !medium_work(&full).as_object().unwrap().is_empty();
    if dem {
        let work = medium_work(&full);
        assert_eq!(work["steps"].as_u64(), Some(steps), "{work}");
        assert!(work["neighbour_rebuilds"].as_u64() >= Some(1), "{work}");
    }

    let mut rng = sandswim::medium::dem::particles::SplitMix64::new(seed);
    for k in 0..tries {
        let out = d.join(format!("{signal}-{k}"));
        let out_s = out.to_str().unwrap();
        let child = sandswim(
            &[&args[..], &["--out", out_s, "--checkpoint-every", every]].concat(),
            d,
        );
        let ck = out.join("checkpoint.bin");
        let start = Instant::now();
        while !ck.exists() && start.elapsed() < Duration::from_secs(120) {
            std::thread::sleep(Duration::from_millis(2));
        }
        assert!(ck.exists(), "no checkpoint within 120 s");
        // a random moment in the rest of the run
        let delay = rng.uniform(0.0, 0.6) * full_s.as_secs_f64();
        std::thread::sleep(Duration::from_secs_f64(delay));
        let pid = child.id().to_string();
        let _ = Command::new("kill")
            .args([&format!("-{signal}"), &pid])
            .status();
        let (_, err) = finish(child);
        let c =
            Checkpoint::read(&ck).unwrap_or_else(|e| panic!("{signal} after {delay:.2} s: {e}"));
        let ran = std::fs::read_to_string(out.join("summary.json"))
            .map(|s| s.contains("\"completed\": true"))
            .unwrap_or(false);
        eprintln!(
            "{signal} after {delay:.2} s: checkpoint at step {}{}",
            c.steps,
            if ran { " (the run had finished)" } else { "" }
        );
        if signal == "INT" && !ran {
            assert!(err.contains("interrupted"), "{err}");
            let s = summary_without_process_work(&out);
            assert_eq!(s["completed"], false);
            assert_eq!(
                s["steps"].as_u64(),
                Some(c.steps),
                "Ctrl-C's checkpoint is at the last step"
            );
        }
        let (ok, err) = finish(sandswim(&["resume", out_s], d));
        assert!(ok, "resume after {signal}: {err}");
        assert!(
            std::fs::read(out.join("timeseries.csv")).unwrap() == want_csv,
            "timeseries.csv differs after {signal} at step {} and resume",
            c.steps
        );
        assert_eq!(summary_without_process_work(&out), want_summary);
        if dem {
            // the medium's work counts are the resumed process's: the steps after the checkpoint
            let work = medium_work(&out);
            assert_eq!(work["steps"].as_u64(), Some(steps - c.steps), "{work}");
        }
        assert!(
            frames_of(&out) == want_frames,
            "frames differ after {signal} and resume"
        );
    }
    want_frames.len()
}

#[test]
fn a_run_killed_with_sigkill_at_a_random_moment_resumes_to_the_same_outputs() {
    stopped_and_resumed_equal_uninterrupted("KILL", 2026, 3);
}

#[test]
fn ctrl_c_writes_a_checkpoint_and_valid_partial_outputs_and_resume_completes_the_run() {
    stopped_and_resumed_equal_uninterrupted("INT", 7, 1);
}

#[test]
fn an_rft_run_killed_with_sigkill_at_a_random_moment_resumes_to_the_same_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("configs/paper-rft.toml");
    let args = [scene.to_str().unwrap(), "--set", "time.duration_s=1.5"];
    stopped_and_resumed(dir.path(), &args, "0.05", "KILL", 99, 2);
}
