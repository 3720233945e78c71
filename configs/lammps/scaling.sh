#!/usr/bin/env bash
# scaling.sh -- throughput of the paper scene's bed (the peers' 6 mm bed 7 x 2 copies, 141 512
# grains) and of a 1e6-grain bed (10 x 10 copies, 1 010 800 grains) with the robot swimming in
# it: sandswim's native DEM on 1 and 2 threads against the LAMMPS medium on 1 and 2 MPI ranks,
# every grain moving (no active region), dt 4e-5 s. Prints one row per run and writes
# results/lammps-scaling/scaling.csv.
# Usage: configs/lammps/scaling.sh [BIN]   (BIN: a sandswim built with --features lammps;
#        default target/lammps/release/sandswim)   Env: STEPS_PAPER (250), STEPS_BIG (40)
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN="${1:-target/lammps/release/sandswim}"
OUT=results/lammps-scaling
mkdir -p "$OUT"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
DT=4e-5
row() { # name kind ranks threads replicate steps
  local name=$1 kind=$2 np=$3 th=$4 rep=$5 steps=$6 dir="$OUT/$1"
  local dur; dur=$(python3 -c "print($steps*$DT)")
  local args=(run configs/paper.toml --out "$dir" --set "medium.kind=\"$kind\""
    --set "medium.bed_replicate=$rep" --set medium.active_region.enabled=false
    --set "medium.threads=$th" --set "time.dt_s=$DT" --set "time.duration_s=$dur")
  if [ "$np" -gt 0 ]; then
    mpirun -np "$np" --oversubscribe "$BIN" "${args[@]}" >/dev/null 2>"$dir.log" || { cat "$dir.log"; exit 1; }
  else
    "$BIN" "${args[@]}" >/dev/null 2>"$dir.log" || { cat "$dir.log"; exit 1; }
  fi
  python3 - "$dir/summary.json" "$name" "$kind" "$np" "$th" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); name, kind, np_, th = sys.argv[2:]
p = s["profile_s"]; wall = s["wall_time_s"]; n = s["particles"]; steps = s["steps"]
coup = p.get("coupling", 0.0)
print(f"{name},{kind},{max(int(np_),1)},{th},{n},{steps},{wall:.3f},{n*steps/wall:.4g},{coup/wall:.4f}")
PY
}
{
  echo "run,engine,ranks,threads,particles,steps,wall_s,particle_steps_per_s,coupling_share"
  SP="${STEPS_PAPER:-250}"; SB="${STEPS_BIG:-40}"
  row paper-dem-t1 dem 0 1 "[7,2]" "$SP"
  row paper-dem-t2 dem 0 2 "[7,2]" "$SP"
  row paper-lammps-np1 lammps 1 1 "[7,2]" "$SP"
  row paper-lammps-np2 lammps 2 1 "[7,2]" "$SP"
  row big-dem-t2 dem 0 2 "[10,10]" "$SB"
  row big-lammps-np1 lammps 1 1 "[10,10]" "$SB"
  row big-lammps-np2 lammps 2 1 "[10,10]" "$SB"
} | tee "$OUT/scaling.csv"
