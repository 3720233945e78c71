//! The parts of LAMMPS's C library interface (`library.h`, liblammps) the LAMMPS medium calls,
//! and `ss_lammps_open` from `shim.c` (which passes MPI_COMM_WORLD, an MPI type that stays in
//! C). Debian's liblammps is built `LAMMPS_SMALLBIG`: atom ids (`tagint`) are 32-bit, step
//! counts (`bigint`) 64-bit, which the callback's signature follows.

use std::os::raw::{c_char, c_int, c_void};

/// `FixExternalFnPtr` of a `LAMMPS_SMALLBIG` build: (user pointer, timestep, nlocal, ids, x,
/// fexternal).
pub type FixExternalCallback =
    extern "C" fn(*mut c_void, i64, c_int, *mut c_int, *mut *mut f64, *mut *mut f64);

extern "C" {
    pub fn ss_lammps_open(quiet: c_int) -> *mut c_void;
    pub fn lammps_close(handle: *mut c_void);
    pub fn lammps_command(handle: *mut c_void, cmd: *const c_char) -> *mut c_char;
    pub fn lammps_extract_atom(handle: *mut c_void, name: *const c_char) -> *mut c_void;
    pub fn lammps_extract_setting(handle: *mut c_void, keyword: *const c_char) -> c_int;
    pub fn lammps_get_natoms(handle: *mut c_void) -> f64;
    pub fn lammps_set_fix_external_callback(
        handle: *mut c_void,
        id: *const c_char,
        funcptr: FixExternalCallback,
        ptr: *mut c_void,
    );
    pub fn lammps_config_has_exceptions() -> c_int;
    pub fn lammps_has_error(handle: *mut c_void) -> c_int;
    pub fn lammps_get_last_error_message(
        handle: *mut c_void,
        buffer: *mut c_char,
        buf_size: c_int,
    ) -> c_int;
}
