#!/usr/bin/env bash
# check_rod_drag.sh -- CI's peer check of the intruder experiment: the infinite 6 mm rod of
# configs/drag-rod.toml dragged 4 cm at one depth (4 cm) in sandswim and in LAMMPS (rod_drag.lmp,
# installed from Debian if missing), drag and lift over the last 3 cm in 5 blocks of 6 mm (a grain
# diameter of travel, the force's correlation length) compared within 3 combined standard errors
# (compare_rod_drag.py --check). LAMMPS runs the law exactly as sandswim does, Fn >= 0 on every
# contact (CLAMP=1: limit_damping; without it LAMMPS lets the damping pull separating pairs
# together, which lowers the rod's lift below 4 cm: docs/validation.md "Validation"). ≈ 3 min on 2 cores plus the install. The full four-depth table is
# in docs/validation.md "Validation" (8 cm of travel each).
#   configs/lammps/check_rod_drag.sh [SANDSWIM_BINARY]
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$HERE/../.."
BIN="${1:-$ROOT/target/release/sandswim}"
OUT="$(mktemp -d)"; trap 'rm -rf "$OUT"' EXIT
"$BIN" drag "$ROOT/configs/drag-rod.toml" --out "$OUT/sandswim" --set motion.depth_m=0.04 \
  --set motion.travel_m=0.04 --set motion.transient_m=0.01 --set motion.blocks=5 > /dev/null
CLAMP=1 SUFFIX=-clamp TRAVEL=0.04 SKIP=0.01 "$HERE/run_rod_drag.sh" "$OUT/lammps" 0.04 \
  "$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['surface_height_m'])" "$OUT/sandswim/summary.json")" 2
python3 "$HERE/compare_rod_drag.py" "$OUT/sandswim" "$OUT/lammps" --suffix -clamp --check
