#!/usr/bin/env python3
"""The infinite-rod drag, sandswim against LAMMPS (docs/validation.md "Validation"), and the
depth law.

    python3 configs/lammps/compare_rod_drag.py SANDSWIM_DRAG_DIR LAMMPS_DIR [--suffix S] [--check]

SANDSWIM_DRAG_DIR holds `sandswim drag configs/drag-rod.toml`'s summary.json; LAMMPS_DIR the
lammps_rod_depth<D><S>.csv files of run_rod_drag.sh (S: its SUFFIX, e.g. -clamp for the
runs with CLAMP=1, the law with Fn >= 0 that sandswim runs; default none) (the same bed, rod, motion and averaging: the
sandswim summary's transient and block count are applied to the LAMMPS series).
Prints a markdown table (drag and lift per depth with their block errors, and the difference in
units of the combined error) and each code's power law F = c·z^α fitted to the drag by weighted
least squares in log–log, with α's 1σ error, and the dimensionless drag F / (ρ φ g z D L).
With --check it exits 1 when a depth's drag or lift differs by more than 3 combined standard
errors (two independent chaotic runs of one law: a larger gap is a difference of physics).
Standard library only.
"""
import csv, json, math, os, sys

RHO, G, D = 1030.0, 9.81, 0.006


def block_stat(x, blocks=8):
    n = len(x) // blocks
    b = [sum(x[i * n:(i + 1) * n]) / n for i in range(blocks)]
    m = sum(b) / blocks
    return m, math.sqrt(sum((y - m) ** 2 for y in b) / (blocks - 1) / blocks)


def lammps(dirname, depth, skip_s, blocks, suffix=""):
    path = os.path.join(dirname, f"lammps_rod_depth{depth:g}{suffix}.csv")
    if not os.path.exists(path):
        return None
    rows = [r for r in csv.DictReader(open(path)) if float(r["time_s"]) >= skip_s]
    return (block_stat([-float(r["fx_N"]) for r in rows], blocks),
            block_stat([float(r["fz_N"]) for r in rows], blocks))


def power_law(points):
    """Weighted fit of log F = log c + α log z; points (z, F, σF). Returns (α, σα, c)."""
    w = [(f / s) ** 2 for _, f, s in points]  # 1/σ² of log F
    x = [math.log(z) for z, _, _ in points]
    y = [math.log(f) for _, f, _ in points]
    sw = sum(w)
    xm = sum(wi * xi for wi, xi in zip(w, x)) / sw
    ym = sum(wi * yi for wi, yi in zip(w, y)) / sw
    sxx = sum(wi * (xi - xm) ** 2 for wi, xi in zip(w, x))
    a = sum(wi * (xi - xm) * (yi - ym) for wi, xi, yi in zip(w, x, y)) / sxx
    chi2 = sum(wi * (yi - ym - a * (xi - xm)) ** 2 for wi, xi, yi in zip(w, x, y))
    dof = max(len(points) - 2, 1)
    # the error scaled by the fit's own scatter when that exceeds the block errors
    sa = math.sqrt(max(chi2 / dof, 1.0) / sxx)
    return a, sa, math.exp(ym - a * xm)


def main():
    sdir, ldir = sys.argv[1], sys.argv[2]
    check = "--check" in sys.argv[3:]
    suffix = sys.argv[sys.argv.index("--suffix") + 1] if "--suffix" in sys.argv else ""
    s = json.load(open(os.path.join(sdir, "summary.json")))
    worst = 0.0
    phi, length = s["packing_fraction"], s["bed_size_m"][1]
    print("| depth | sandswim drag (N) | LAMMPS drag (N) | Δ/σ | sandswim lift (N) | LAMMPS lift (N) | Δ/σ | F/(ρφgzDL) |")
    print("|---|---|---|---|---|---|---|---|")
    ours, peer = [], []
    for c in s["cases"]:
        z = c["depth_m"]
        (d, sd), (l, sl) = (c["drag_n"]["mean"], c["drag_n"]["std_error"]), (c["lift_n"]["mean"], c["lift_n"]["std_error"])
        ours.append((z, d, sd))
        lm = lammps(ldir, z, s["transient_m"] / c["speed_m_s"], c["blocks"], suffix)
        coef = d / (RHO * phi * G * z * D * length)
        if lm is None:
            print(f"| {z} m | {d:.3f} ± {sd:.3f} | (not run) | | {l:.3f} ± {sl:.3f} | | | {coef:.2f} |")
            continue
        (ld, lsd), (ll, lsl) = lm
        peer.append((z, ld, lsd))
        dd = (d - ld) / math.hypot(sd, lsd)
        dl = (l - ll) / math.hypot(sl, lsl)
        worst = max(worst, abs(dd), abs(dl))
        print(f"| {z} m | {d:.3f} ± {sd:.3f} | {ld:.3f} ± {lsd:.3f} | {dd:+.1f} | {l:.3f} ± {sl:.3f} | {ll:.3f} ± {lsl:.3f} | {dl:+.1f} | {coef:.2f} |")
    for name, pts in (("sandswim", ours), ("LAMMPS", peer)):
        if len(pts) >= 2:
            a, sa, c = power_law(pts)
            print(f"{name}: drag ∝ depth^α with α = {a:.3f} ± {sa:.3f} ({len(pts)} depths, c = {c:.3g} N/m^α)")
    if check:
        if not peer:
            sys.exit("no LAMMPS result to compare with")
        verdict = "agree" if worst <= 3.0 else "DIFFER"
        print(f"sandswim and LAMMPS {verdict}: largest difference {worst:.1f} combined standard errors (limit 3)")
        sys.exit(0 if worst <= 3.0 else 1)


if __name__ == "__main__":
    main()
