//! sandswim: robots that swim through sand — a URDF multibody (rapier) in a granular medium
//! (DEM of Hertz–Coulomb spheres, or resistive force theory).

pub mod cli_dem;
pub mod error;
pub mod math;
pub mod medium;
pub mod robot;

pub use error::{Error, Result};
pub mod bench;
pub mod binio;
pub mod checkpoint;
pub mod control;
pub mod coupling;
pub mod metrics;
pub mod output;
pub mod progress;
pub mod run;
pub mod scene;
pub mod setup;
pub mod sim;
pub mod study;
