/* The few MPI calls sandswim needs, in C so that MPI's handle types (MPI_Comm, MPI_Datatype,
 * MPI_Op: pointers in Open MPI, integers in MPICH) never cross into Rust: compiled with the
 * machine's mpicc by build.rs (feature "lammps"), so it works with whichever MPI LAMMPS was
 * built against. Every call is on MPI_COMM_WORLD, which LAMMPS also runs on. */
#include <mpi.h>
#include <stdlib.h>
#include "library.h"

static void ss_finalize_at_exit(void)
{
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  if (init && !fin) MPI_Finalize();
}

/* MPI_Init once (a singleton when not started by mpirun); 0 on success. */
int ss_mpi_init(void)
{
  int init = 0;
  MPI_Initialized(&init);
  if (init) return 0;
  if (MPI_Init(NULL, NULL) != MPI_SUCCESS) return 1;
  atexit(ss_finalize_at_exit);
  return 0;
}

int ss_mpi_rank(void)
{
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int ss_mpi_size(void)
{
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

/* Sum over ranks, in place, the same bits on every rank: reduced on rank 0 in the library's
 * fixed order, then broadcast (an allreduce need not give every rank identical bits, and the
 * robot, advanced on every rank, must stay identical). */
void ss_mpi_sum(double *buf, int n)
{
  int rank = ss_mpi_rank();
  if (rank == 0)
    MPI_Reduce(MPI_IN_PLACE, buf, n, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
  else
    MPI_Reduce(buf, NULL, n, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
  MPI_Bcast(buf, n, MPI_DOUBLE, 0, MPI_COMM_WORLD);
}

void ss_mpi_barrier(void) { MPI_Barrier(MPI_COMM_WORLD); }

void ss_mpi_abort(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

/* LAMMPS on MPI_COMM_WORLD, its log off, and its screen too when `quiet`. */
void *ss_lammps_open(int quiet)
{
  char *loud[] = {"sandswim", "-log", "none", "-nocite", NULL};
  char *hush[] = {"sandswim", "-log", "none", "-screen", "none", "-nocite", NULL};
  return quiet ? lammps_open(6, hush, MPI_COMM_WORLD, NULL)
               : lammps_open(4, loud, MPI_COMM_WORLD, NULL);
}
