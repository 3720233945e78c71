//! `medium.kind = "lammps"`: LAMMPS as a distributed DEM engine behind the [`Medium`] trait,
//! for beds that outgrow one machine (docs/lammps.md "Beyond one machine"). The scene section is
//! the DEM's ([`DemSection`](crate::medium::dem::DemSection)): the same bed sources, replication,
//! burial, overlap removal and contact overrides (`build`, through the DEM's own plan), then the
//! grains go to LAMMPS, which integrates them on every MPI rank's share of the box (`engine`), and
//! sandswim's coupling pushes them through `fix external` (`view`).
//!
//! Behind the cargo feature `lammps` (liblammps and MPI, linked by `build.rs`); without it the
//! section is read and refused with the command that builds it.
//!
//! [`Medium`]: crate::medium::Medium

pub mod build;
#[cfg(feature = "lammps")]
mod datafile;
#[cfg(feature = "lammps")]
pub mod engine;
#[cfg(feature = "lammps")]
mod ffi;
#[cfg(feature = "lammps")]
pub mod script;
#[cfg(feature = "lammps")]
mod view;

pub use build::LammpsPlan;
