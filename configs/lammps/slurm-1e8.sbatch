#!/bin/bash
# A 1e8-grain swim on a cluster (docs/lammps.md "Beyond one machine", the projection behind the
# sizes): 1e8 grains at 1e5 grains per rank = 1024 ranks, 16 nodes × 64 cores. The bed: a tile
# and its copies, which LAMMPS makes itself, each rank only its part (docs/lammps.md "Memory"):
# the peers' bed 100 × 100 (bed_plastic6mm.data.gz, 10 108 grains) is 1.01e8 grains, 12 × 12 m,
# ≈ 80 MB per rank at 1e5 grains per rank.
# Site-specific lines (modules, partition, account) are marked SITE.
#SBATCH --job-name=sandswim-1e8
#SBATCH --nodes=16
#SBATCH --ntasks-per-node=64
#SBATCH --cpus-per-task=1
#SBATCH --mem=0
#SBATCH --time=24:00:00
##SBATCH --partition=...   # SITE
##SBATCH --account=...     # SITE
set -euo pipefail
# module load openmpi lammps   # SITE: the MPI and liblammps sandswim was built against
export OMP_NUM_THREADS=1
SCENE="${SCENE:-configs/paper-lammps.toml}"
# The scene's bed and copies for this size (a tile, not one 1e8-grain file: sandswim reads the
# bed as given on every rank to find its surface)
srun --mpi=pmix target/release/sandswim run "$SCENE" --out "out/$SLURM_JOB_ID" \
  --set 'medium.bed_replicate=[100,100]' "$@"
