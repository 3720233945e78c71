#!/usr/bin/env python3
"""The η budget: how far each assumption the paper leaves open moves the paper scene's η.

    python3 configs/eta_budget.py BUDGET_DIR FRICTION_DIR [--out DIR]

BUDGET_DIR holds `sandswim sweep configs/eta-budget.toml`'s sweep.csv (or its shard tables), FRICTION_DIR
`sandswim sweep configs/friction-paper.toml`'s (its µbp 0.10 / 0.50 points are the skin row, its
µpp 0.08 / µbp 0.27 point the baseline of the rows that keep the LAMMPS-poured bed). Prints the
markdown table (one row per assumption: its range, η at both ends, the change from the row's
baseline), the range the rows span when their changes are added, and the fewest row ends
whose changes, added, put η inside the experiment's band 0.34 ± 0.02 (else the nearest; an
estimate when it takes more than one row, since the effects need not add), and writes
DIR/eta-budget.svg (default BUDGET_DIR): the tornado chart, bars from the baseline to each end,
the experiment's band 0.34 ± 0.02 and the ±1.5 % run-to-run spread of the scene shaded.
Standard library only.
"""
import csv, itertools, os, sys

EXPERIMENT, EXPERIMENT_ERR = 0.34, 0.02  # Maladen et al., RSS 2010 / IJRR 2011
# the paper scene's run-to-run spread of η (docs/dem.md "The paper scene, end to end")
SPREAD = 0.015
PEER = "mu_pp 0.08, mu_bp 0.27, skin 0.2"  # friction sweep: the paper's law on the peer bed
POURED = "packing: sandswim pour at mu_pp 0.08 (baseline of packing and density)"
# (assumption, range, low-end label, high-end label, baseline label, end names)
ROWS = [
    ("body–particle friction µbp", "0.10 … 0.50 (suit on plastic, unmeasured)",
     "mu_pp 0.08, mu_bp 0.1, skin 0.2", "mu_pp 0.08, mu_bp 0.5, skin 0.2", PEER, ("0.10", "0.50")),
    ("segment cross-section", "22 × 39 … 30 × 46 mm (servo case + walls … + bracket)",
     "cross-section 22 x 39 mm", "cross-section 30 x 46 mm", PEER, ("22×39", "30×46")),
    ("segment length", "45 … 55 mm (total 0.35 m ± 10 %)",
     "segment length 45 mm", "segment length 55 mm", PEER, ("45 mm", "55 mm")),
    ("head shape", "box … 44° wedge",
     None, "head wedge", PEER, ("box", "wedge")),
    ("burial depth", "3.5 … 7 cm (body top 2.5 d under the surface … 2 cm below the assumed 5 cm)",
     "burial depth 3.5 cm", "burial depth 7 cm", PEER, ("3.5 cm", "7 cm")),
    ("packing (preparation)", "poured at µpp 0.16 … 0.04, swum at 0.08 (looser … closer)",
     "packing: poured at mu_pp 0.16 (loose)", "packing: poured at mu_pp 0.04 (close)", POURED,
     ("loose", "close")),
    ("grain density", "905 … 1190 kg/m³ (PP … PMMA)",
     "grain density 905 kg/m3", "grain density 1190 kg/m3", POURED, ("905", "1190")),
]


def table(dirname):
    """label -> η of the finished runs in DIR/sweep.csv, else in its shard tables."""
    path = os.path.join(dirname, "sweep.csv")
    paths = [path] if os.path.exists(path) else sorted(
        os.path.join(dirname, f) for f in os.listdir(dirname) if f.startswith("sweep-shard-") and f.endswith(".csv")
    ) if os.path.isdir(dirname) else []
    return {r["label"]: float(r["eta"]) for p in paths for r in csv.DictReader(open(p))
            if r["completed"] == "true" and r["eta"] not in ("", "NaN")}


def main():
    args = [a for a in sys.argv[1:] if a != "--out"]
    budget_dir, friction_dir = args[0], args[1]
    out = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else budget_dir
    eta = {**table(friction_dir), **table(budget_dir)}
    rows = []
    print("| assumption | range (source) | baseline η | η at the low end | η at the high end | swing |")
    print("|---|---|---|---|---|---|")
    for name, rng, lo, hi, base, ends in ROWS:
        b = eta.get(base)
        l = b if lo is None else eta.get(lo)
        h = eta.get(hi)
        fmt = lambda v, e: "(not run)" if v is None or b is None else f"{v:.3f} ({100 * (v / b - 1):+.1f} %, {e})"
        swing = "" if None in (b, l, h) else f"{abs(h - l):.3f}"
        print(f"| {name} | {rng} | {'(not run)' if b is None else f'{b:.3f}'} | {fmt(l, ends[0])} | {fmt(h, ends[1])} | {swing} |")
        if None not in (b, l, h):
            rows.append((name, b, l, h, ends))
    if not rows:
        return
    # The plausible range and the combination nearest the experiment, each row's change added
    # to the baseline (an estimate: the effects need not add; a run of the combination checks it).
    peer = eta.get(PEER)
    if peer is not None:
        lo_sum = sum(min(l - b, h - b, 0.0) for _, b, l, h, _ in rows)
        hi_sum = sum(max(l - b, h - b, 0.0) for _, b, l, h, _ in rows)
        print(f"\nThe rows' changes added: η from {peer + lo_sum:.3f} to {peer + hi_sum:.3f} over the plausible ranges "
              f"(baseline {peer:.3f}; the experiment {EXPERIMENT} ± {EXPERIMENT_ERR}).")
        best = None
        for choice in itertools.product(range(3), repeat=len(rows)):
            delta = sum((0.0, l - b, h - b)[c] for c, (_, b, l, h, _) in zip(choice, rows))
            picked = [(name, ends[c - 1]) for c, (name, _, _, _, ends) in zip(choice, rows) if c]
            off = abs(peer + delta - EXPERIMENT)
            # inside the band: the fewest changes first; outside it: the nearest
            key = (0, len(picked), off) if off <= EXPERIMENT_ERR else (1, off, len(picked))
            if best is None or key < best[0]:
                best = (key, delta, picked)
        _, delta, picked = best
        what = ", ".join(f"{n} {e}" for n, e in picked) or "the baseline"
        print(f"The fewest changes inside the experiment's band (else the nearest): {what}: η ≈ {peer + delta:.3f} "
              f"({100 * (peer + delta - EXPERIMENT) / EXPERIMENT:+.1f} % from {EXPERIMENT}), the changes added.")
    rows.sort(key=lambda r: -abs(r[3] - r[2]))
    write_svg(os.path.join(out, "eta-budget.svg"), rows, peer)
    print(f"chart: {os.path.join(out, 'eta-budget.svg')}")


def write_svg(path, rows, peer):
    w, left, right, top, bar_h, gap = 760, 190, 30, 60, 22, 12
    h = top + len(rows) * (bar_h + gap) + 60
    vals = [v for _, b, l, hh, _ in rows for v in (b, l, hh)] + [EXPERIMENT - EXPERIMENT_ERR]
    lo = min(vals) - 0.02
    hi = max(vals) + 0.02
    x = lambda v: left + (v - lo) / (hi - lo) * (w - left - right)
    s = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
         f'<rect width="{w}" height="{h}" fill="white"/>',
         f'<text x="{w / 2}" y="20" text-anchor="middle" font-size="14">η budget of the paper scene: each assumption at the ends of its range</text>',
         f'<rect x="{x(EXPERIMENT - EXPERIMENT_ERR):.1f}" y="{top - 10}" width="{x(EXPERIMENT + EXPERIMENT_ERR) - x(EXPERIMENT - EXPERIMENT_ERR):.1f}" '
         f'height="{len(rows) * (bar_h + gap) + 10}" fill="#c8e6c9"/>',
         f'<text x="{x(EXPERIMENT):.1f}" y="{top - 14}" text-anchor="middle" fill="#2e7d32">experiment 0.34 ± 0.02</text>']
    if peer is not None:
        s.append(f'<rect x="{x(peer * (1 - SPREAD)):.1f}" y="{top - 10}" width="{x(peer * (1 + SPREAD)) - x(peer * (1 - SPREAD)):.1f}" '
                 f'height="{len(rows) * (bar_h + gap) + 10}" fill="#eeeeee"/>')
    for i, (name, b, l, hh, ends) in enumerate(rows):
        y = top + i * (bar_h + gap)
        s.append(f'<text x="{left - 8}" y="{y + bar_h * 0.7:.1f}" text-anchor="end">{name}</text>')
        for v, end, colour in ((l, ends[0], "#1565c0"), (hh, ends[1], "#c62828")):
            x0, x1 = sorted((x(b), x(v)))
            s.append(f'<rect x="{x0:.1f}" y="{y}" width="{max(x1 - x0, 1):.1f}" height="{bar_h}" fill="{colour}" fill-opacity="0.75"/>')
        if (l - b) * (hh - b) > 0:
            # both ends on one side: one label beyond the farther end, the nearer end first
            near, far = sorted(((l, ends[0]), (hh, ends[1])), key=lambda e: abs(e[0] - b))
            anchor, dx = ("start", 4) if far[0] >= b else ("end", -4)
            s.append(f'<text x="{x(far[0]) + dx:.1f}" y="{y + bar_h * 0.7:.1f}" text-anchor="{anchor}" font-size="11">'
                     f'{near[1]}: {near[0]:.3f}, {far[1]}: {far[0]:.3f}</text>')
        else:
            for v, end in ((l, ends[0]), (hh, ends[1])):
                anchor, dx = ("start", 4) if v >= b else ("end", -4)
                s.append(f'<text x="{x(v) + dx:.1f}" y="{y + bar_h * 0.7:.1f}" text-anchor="{anchor}" font-size="11">{end}: {v:.3f}</text>')
        s.append(f'<line x1="{x(b):.1f}" y1="{y - 2}" x2="{x(b):.1f}" y2="{y + bar_h + 2}" stroke="black"/>')
    axis_y = top + len(rows) * (bar_h + gap) + 5
    s.append(f'<line x1="{left}" y1="{axis_y}" x2="{w - right}" y2="{axis_y}" stroke="black"/>')
    t = round(lo, 2)
    while t <= hi:
        s.append(f'<line x1="{x(t):.1f}" y1="{axis_y}" x2="{x(t):.1f}" y2="{axis_y + 5}" stroke="black"/>')
        s.append(f'<text x="{x(t):.1f}" y="{axis_y + 18}" text-anchor="middle">{t:.2f}</text>')
        t = round(t + 0.02, 2)
    s.append(f'<text x="{(left + w - right) / 2}" y="{axis_y + 38}" text-anchor="middle">wave efficiency η '
             f'(tick: the row\'s baseline; grey: ±1.5 % spread; blue: low end, red: high end)</text>')
    s.append("</svg>")
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    open(path, "w").write("\n".join(s) + "\n")


if __name__ == "__main__":
    main()
