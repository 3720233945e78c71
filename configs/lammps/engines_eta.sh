#!/usr/bin/env bash
# engines_eta.sh -- η of one swim (configs/lammps/engines-swim.toml) on the native DEM (two
# round-off realizations: Verlet skin 0.1 and 0.15 change only the summation order) and on
# the LAMMPS medium on 2 MPI ranks (1 rank gives the same wrenches to ~1e-18, tests/lammps.rs;
# NP1=1 runs it too). Prints one row per run and writes
# results/lammps-engines/eta.csv.
# Usage: configs/lammps/engines_eta.sh [BIN]  (a sandswim built with --features lammps)
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN="${1:-target/lammps/release/sandswim}"
OUT=results/lammps-engines
mkdir -p "$OUT"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
S=configs/lammps/engines-swim.toml
one() { # name np args...
  local name=$1 np=$2; shift 2
  if [ "$np" -gt 0 ]; then
    mpirun -np "$np" --oversubscribe "$BIN" run "$S" --out "$OUT/$name" "$@" >/dev/null 2>"$OUT/$name.log"
  else
    "$BIN" run "$S" --out "$OUT/$name" "$@" >/dev/null 2>"$OUT/$name.log"
  fi
  python3 -c "
import json; s = json.load(open('$OUT/$name/summary.json'))
print('$name', s['medium'], max($np, 1), s['eta'], s['forward_speed_m_s'], round(s['wall_time_s'], 1), sep=',')"
}
{
  echo "run,engine,ranks,eta,forward_speed_m_s,wall_s"
  one dem-skin0.10 0 --set medium.verlet_skin=0.1
  one dem-skin0.15 0 --set medium.verlet_skin=0.15
  if [ -n "${NP1:-}" ]; then one lammps-np1 1 --set 'medium.kind="lammps"'; fi
  one lammps-np2 2 --set 'medium.kind="lammps"'
} | tee "$OUT/eta.csv"
