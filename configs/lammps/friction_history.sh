#!/usr/bin/env bash
# friction_history.sh -- the tangential spring's side of configs/friction-history.toml: the
# same proxy scene (its `set` list, read from that file) on the LAMMPS engine, with the
# paper's sliding law, with the Hertz–Mindlin spring (`medium.tangential_history = {}`) and
# with the sliding law plus rolling resistance (`medium.rolling_resistance = { mu = 0.1 }`),
# at µpp 0.04 and 0.16. One row per run in results/friction-history/lammps.csv.
# Usage: configs/lammps/friction_history.sh [BIN] [NP]  (BIN built with --features lammps)
#   RUNS="mindlin-0.04 mindlin-0.16" limits it to those runs (default: all six).
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN="${1:-target/lammps/release/sandswim}"
NP="${2:-2}"
OUT=results/friction-history
mkdir -p "$OUT"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mapfile -t SETS < <(python3 -c "
import tomllib
for s in tomllib.load(open('configs/friction-history.toml', 'rb'))['set']:
    print(s)")
ARGS=()
for s in "${SETS[@]}"; do ARGS+=(--set "$s"); done
RUNS="${RUNS:-sliding-0.04 sliding-0.16 mindlin-0.04 mindlin-0.16 rolling-0.04 rolling-0.16}"
[ -f "$OUT/lammps.csv" ] || echo "run,law,mu_pp,ranks,eta,forward_speed_m_s,wall_s" > "$OUT/lammps.csv"
for run in $RUNS; do
  law=${run%-*} mu=${run#*-}
  extra=(--set 'medium.kind="lammps"' --set "medium.contact.mu_pp=$mu")
  if [ "$law" = mindlin ]; then extra+=(--set 'medium.tangential_history={}'); fi
  if [ "$law" = rolling ]; then extra+=(--set 'medium.rolling_resistance={mu=0.1}'); fi
  name="lammps-$run"
  mpirun -np "$NP" --oversubscribe "$BIN" run configs/paper.toml --out "$OUT/$name" \
    "${ARGS[@]}" "${extra[@]}" >/dev/null 2>"$OUT/$name.log"
  python3 -c "
import json; s = json.load(open('$OUT/$name/summary.json'))
print('$name', '$law', $mu, $NP, s['eta'], s['forward_speed_m_s'], round(s['wall_time_s'], 1), sep=',')" \
    | tee -a "$OUT/lammps.csv"
done
