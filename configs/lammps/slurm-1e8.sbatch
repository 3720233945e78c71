#!/bin/bash
# A 1e8-grain swim on a cluster (docs/lammps.md "Beyond one machine", the projection behind the
# sizes): 1e8 grains at 1e5 grains per rank = 1024 ranks, 16 nodes × 64 cores. The bed: a LAMMPS
# data file (`medium.bed`) of the size wanted, e.g. the peers' bed replicated by LAMMPS itself
# (`replicate 100 100 1` of bed_plastic6mm.data.gz is 1.01e8 grains, 12 × 12 m).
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
# The scene's bed and copies for this size, e.g.
#   --set medium.bed=\"big.data.gz\" --set medium.bed_replicate=[1,1]
srun --mpi=pmix target/release/sandswim run "$SCENE" --out "out/$SLURM_JOB_ID" "$@"
