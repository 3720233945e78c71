#!/bin/sh
# The dt convergence study (docs/dem.md "The time step"): configs/dt-study.toml at
# dt = t_c/N (rounded down to the next step that divides the duration when t_c/N's steps
# would end short of it, so the last cycle boundary is reached and η measured), and a second
# run at N = 40 with another Verlet skin (the same physics, the force sums in another order)
# for the run-to-run spread; two streams of one thread each.
# Usage: configs/dt_study.sh SANDSWIM OUT [N …], then python3 configs/dt_study.py OUT results/dt-auto
set -u
bin=${1:-target/release/sandswim}
out=${2:-runs/dt-study}
shift 2 2>/dev/null
tc=8.121753028378597e-4   # t_c of the scene's estimate (`run --dry-run`)
mkdir -p "$out"
one() { # N [extra --set]
  dt=$(python3 -c "
import math
dt, d = $tc / $1, 2.0
print(dt if round(d / dt) * dt >= d else d / math.ceil(d / dt))")
  name=n$1${2:+-skin0.2}
  "$bin" run configs/dt-study.toml --set "time.dt_s=$dt" ${2:+--set "$2"} --out "$out/$name" \
    >"$out/$name.log" 2>&1
}
if [ $# -gt 0 ]; then
  for n in "$@"; do one "$n"; done
else
  (one 40; one 12; one 5; one 3) &
  (one 40 medium.verlet_skin=0.2; one 20; one 8; one 12 medium.verlet_skin=0.2) &
  wait
fi
# The contact-level half (deterministic, < 1 s): restitution and elastic-gas energy error
# against dt/t_c = 1/N, t_c at 1 m/s.
"$bin" stability dem --out "$out/contact" \
  --dt-over-tc 0.0125,0.025,0.05,0.0833333,0.125,0.2,0.3333333 >"$out/contact.log" 2>&1
