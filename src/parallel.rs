//! The MPI world sandswim runs in, when it runs under `mpirun` (feature `lammps`): every rank
//! runs the whole program (robot, controller, metrics), the LAMMPS medium splits the grains,
//! and rank 0 alone writes the outputs. Without the feature, or outside a launcher, this is a
//! world of one rank and every call is free.
//!
//! Collective calls (`sum`, `any`) must be made by every rank in the same order; the step loop
//! and the LAMMPS medium make them once per step.

#[cfg(feature = "lammps")]
mod mpi {
    use std::os::raw::c_int;
    use std::sync::atomic::{AtomicBool, Ordering};

    extern "C" {
        fn ss_mpi_init() -> c_int;
        fn ss_mpi_rank() -> c_int;
        fn ss_mpi_size() -> c_int;
        fn ss_mpi_sum(buf: *mut f64, n: c_int);
        fn ss_mpi_abort(code: c_int);
    }

    static STARTED: AtomicBool = AtomicBool::new(false);

    pub fn init() -> crate::Result<()> {
        if STARTED.load(Ordering::SeqCst) {
            return Ok(());
        }
        // SAFETY: ss_mpi_init calls MPI_Init once (a no-op when already initialised).
        if unsafe { ss_mpi_init() } != 0 {
            return Err(crate::Error::run("MPI_Init failed"));
        }
        STARTED.store(true, Ordering::SeqCst);
        Ok(())
    }

    pub fn started() -> bool {
        STARTED.load(Ordering::SeqCst)
    }

    pub fn rank() -> usize {
        // SAFETY: MPI is initialised (callers check `started`).
        unsafe { ss_mpi_rank() as usize }
    }

    pub fn size() -> usize {
        // SAFETY: as above.
        unsafe { ss_mpi_size() as usize }
    }

    pub fn sum(buf: &mut [f64]) {
        // SAFETY: buf is valid for buf.len() doubles; every rank passes the same length.
        unsafe { ss_mpi_sum(buf.as_mut_ptr(), buf.len() as c_int) }
    }

    pub fn abort(code: i32) {
        // SAFETY: MPI is initialised.
        unsafe { ss_mpi_abort(code) }
    }
}

/// Environment variables by which MPI launchers (Open MPI's mpirun, MPICH/Hydra, PMIx,
/// Slurm's srun with PMI) tell a process it is one of several ranks.
const LAUNCHER_VARS: [&str; 4] = [
    "OMPI_COMM_WORLD_SIZE",
    "PMI_SIZE",
    "PMIX_RANK",
    "MPI_LOCALNRANKS",
];

/// Whether an MPI launcher started this process.
pub fn launched_by_mpi() -> bool {
    LAUNCHER_VARS.iter().any(|v| std::env::var_os(v).is_some())
}

/// Joins the MPI world (MPI_Init; alone, a world of one, when no launcher started the
/// process). An error without the `lammps` feature, which is what brings MPI.
pub fn init() -> crate::Result<()> {
    #[cfg(feature = "lammps")]
    {
        mpi::init()
    }
    #[cfg(not(feature = "lammps"))]
    {
        Err(crate::Error::input(
            "MPI: this sandswim was built without the \"lammps\" feature; rebuild with \
             `cargo build --release --features lammps` (docs/lammps.md \"Beyond one machine\")",
        ))
    }
}

/// This process's rank (0 outside MPI).
pub fn rank() -> usize {
    #[cfg(feature = "lammps")]
    if mpi::started() {
        return mpi::rank();
    }
    0
}

/// Ranks in the world (1 outside MPI).
pub fn size() -> usize {
    #[cfg(feature = "lammps")]
    if mpi::started() {
        return mpi::size();
    }
    1
}

/// Sums `buf` element-wise over the ranks, in place, with the same bits on every rank.
pub fn sum(buf: &mut [f64]) {
    #[cfg(feature = "lammps")]
    if mpi::started() && mpi::size() > 1 {
        mpi::sum(buf);
    }
    let _ = buf;
}

/// Whether `b` holds on any rank (every rank gets the same answer).
pub fn any(b: bool) -> bool {
    if size() == 1 {
        return b;
    }
    let mut v = [b as u8 as f64];
    sum(&mut v);
    v[0] > 0.0
}

/// Ends every rank with `code` (MPI_Abort) when there are several; a no-op alone. For errors
/// found by one rank only, which the others would wait on forever.
pub fn abort_others(code: i32) {
    #[cfg(feature = "lammps")]
    if mpi::started() && mpi::size() > 1 {
        mpi::abort(code);
    }
    let _ = code;
}
