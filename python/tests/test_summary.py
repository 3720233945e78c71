"""Simulation.run() returns the summary of `sandswim run`: the same keys as summary.json, the
same numbers bit for bit on the same scene (the same library code computes both: run::Tally
records after each step what the CLI's recorders record), but for the wall-clock fields."""

import json
import math
import subprocess

import pytest

import sandswim
from conftest import REPO

# The RFT paper scene (seconds a run), shortened to 2 s: one whole measured cycle after the
# 0.5 s ramp at 1 Hz, so η is defined and nonzero.
SCENE = "configs/paper-rft-rod-ends.toml"
SET = ["time.duration_s=2.0"]
# Wall-clock measurements: they differ between any two runs.
WALL = {"wall_time_s", "wall_s_per_sim_s", "particle_steps_per_s", "profile_s"}


def cli_binary():
    """The CLI of this checkout, built if needed (a no-op after `cargo test --release`)."""
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--bin", "sandswim"], cwd=REPO, check=True
    )
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    )
    return f"{json.loads(meta.stdout)['target_directory']}/release/sandswim"


def test_run_summary_has_eta_and_matches_the_cli(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)  # the scene named as the CLI names it, so "scene" agrees too
    summary = sandswim.Simulation(SCENE, set=SET).run()
    assert summary["completed"] is True and summary["error"] is None
    assert summary["cycles_measured"] == 1
    eta = summary["eta"]
    # the RFT paper scene swims forward (η = 0.268 over 4 s, docs/rft.md)
    assert 0.1 < eta < 0.5, eta
    assert eta == summary["forward_speed_m_s"] / summary["wave_speed_m_s"]

    out = tmp_path / "cli"
    cmd = [cli_binary(), "run", SCENE, "--out", str(out)]
    for s in SET:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)
    cli = json.loads((out / "summary.json").read_text())
    assert set(summary) == set(cli)
    different = {k for k in cli if k not in WALL and summary[k] != cli[k]}
    assert not different, {k: (summary[k], cli[k]) for k in different}
    assert summary["steps"] == cli["steps"] == 2000  # 2 s at the scene's dt 1e-3 s

    # run_scene is `sandswim run` itself: its summary.json and returned dict agree with both
    lib = sandswim.run_scene(SCENE, set=SET, out=tmp_path / "lib")
    lib_file = json.loads((tmp_path / "lib" / "summary.json").read_text())
    for k in cli:
        if k not in WALL:
            assert lib[k] == cli[k] == lib_file[k], k
    assert (tmp_path / "lib" / "timeseries.csv").exists()


def test_summary_before_the_end_is_not_completed():
    sim = sandswim.Simulation(SCENE, set=SET)
    sim.step(100)
    s = sim.summary()
    assert s["completed"] is False and s["steps"] == 100
    assert s["eta"] is None, "no whole cycle yet"
    assert math.isclose(s["sim_time_s"], 100 * sim.dt, rel_tol=1e-12)
