#!/usr/bin/env bash
# LAMMPS's throughput on the peers' settled 1e5 bed with a moving body in it
# (contact_moving.lmp), to set beside sandswim's swimming throughput. Run it right after
# ../../../shared/peers/run_lammps_bench.sh 100000 RANKS (which installs LAMMPS and unpacks
# the bed) on the same machine, and compare the two rates.
#   ./run_moving_body.sh [RANKS] [STEPS]      (defaults: 2 ranks, 2000 steps after 200)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PEERS="${PEERS:-$HERE/../../../shared/peers}"
NP="${1:-2}"; STEPS="${2:-2000}"
WORK="$(mktemp -d)"; trap 'rm -rf "$WORK"' EXIT
cp "$PEERS/contact.lmp" "$PEERS/in.bench" "$HERE/contact_moving.lmp" "$WORK/"
gunzip -c "$PEERS/beds/bed_plastic6mm.data.gz" > "$WORK/bed.data"
cd "$WORK"
# 101 080 grains: the 10 108-grain bed replicated 5 x 2, as run_lammps_bench.sh does for 1e5
mpirun --allow-run-as-root --oversubscribe -np "$NP" lmp -in in.bench -var data bed.data \
  -var d 0.006 -var rho 1030 -var dt 1.0e-5 -var rx 5 -var ry 2 -var nrun "$STEPS" \
  -var newt on -var skin 0.1 -var contact contact_moving.lmp -log run.log > /dev/null
grep -E "^Neighbor list builds" run.log | tail -1
awk '/^Loop time of/{t=$4;m=$9;n=$12} END{printf "particle-steps/s %.4e (%d grains, %d steps)\n", n*m/t, n, m}' run.log
