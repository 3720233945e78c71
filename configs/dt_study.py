#!/usr/bin/env python3
"""Gathers the dt convergence study (configs/dt_study.sh) into study.csv and study.svg/.png.

Usage: python3 configs/dt_study.py RUNS_DIR OUT_DIR. One row per run folder n<N>[-skin0.2]:
steps per collision N (at the estimate's t_c), dt, whether it completed (else the watchdog's
first words), η, forward speed, the peak overlaps and speeds the run's impact watch recorded
(summary.json `impacts`) and the elastic force k·δ^1.5 at the peak grain overlap for the
bed's mean radius (5 mm; the watch records δ / smaller radius, so the force is indicative).
"""
import csv
import json
import pathlib
import re
import sys

K, R_MEAN = 2e5, 0.005

runs, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
out.mkdir(parents=True, exist_ok=True)
rows = []
for d in sorted(runs.glob("n*/")):
    m = re.fullmatch(r"n(\d+)(-skin0\.2)?", d.name)
    if not m:
        continue
    s = json.loads((d / "summary.json").read_text())
    i = s.get("impacts") or {}
    ts = s.get("time_step") or {}
    err = s.get("error") or ""
    ov = i.get("peak_overlap_ratio")
    rows.append({
        "run": d.name,
        "n": int(m.group(1)),
        "spread_run": bool(m.group(2)),
        "steps_per_collision": ts.get("steps_per_collision"),
        "dt_s": s["dt_s"],
        "completed": s["completed"],
        "stopped_by": err.split(":")[0][:60] if err else "",
        "eta": s.get("eta"),
        "forward_speed_m_s": s.get("forward_speed_m_s"),
        "peak_overlap_ratio": ov,
        "peak_body_overlap_ratio": i.get("peak_body_overlap_ratio"),
        "peak_force_n": K * (ov * R_MEAN) ** 1.5 if ov is not None else None,
        "peak_grain_speed_m_s": i.get("peak_grain_speed_m_s"),
        "peak_body_grain_speed_m_s": i.get("peak_body_grain_speed_m_s"),
        "measured_steps_per_collision": i.get("steps_per_collision"),
        "wall_s": round(s["wall_time_s"], 1),
    })
rows.sort(key=lambda r: (r["n"], r["spread_run"]))
with open(out / "study.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
print((out / "study.csv").read_text())

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(0)
main = [r for r in rows if not r["spread_run"] and r["eta"] is not None]
ref = [r for r in rows if r["n"] == 40]
fig, ax = plt.subplots(1, 3, figsize=(12, 3.6))
for a, key, label in [
    (ax[0], "eta", "η"),
    (ax[1], "forward_speed_m_s", "forward speed (m/s)"),
    (ax[2], "peak_overlap_ratio", "peak overlap δ / r"),
]:
    a.plot([r["n"] for r in main], [r[key] for r in main], "o-", color="C0")
    lo, hi = min(r[key] for r in ref), max(r[key] for r in ref)
    a.axhspan(lo, hi, color="C1", alpha=0.3, label="N = 40, two summation orders")
    for r in rows:
        if not r["completed"]:
            a.axvline(r["n"], color="C3", ls=":", label=f"N = {r['n']}: stopped")
    a.set_xscale("log")
    a.set_xlabel("steps per collision N = t_c / dt")
    a.set_ylabel(label)
ax[0].legend(fontsize=7)
fig.suptitle("dt convergence, default scene (10 mm plastic, 1 Hz), t_c = 8.12e-4 s")
fig.tight_layout()
for ext in ("svg", "png"):
    fig.savefig(out / f"study.{ext}", dpi=100)
