//! The math types of the whole crate: parry's f64 glam types (what rapier 0.36 speaks).

pub use parry3d_f64::math::{Pose, Real, Rotation, Vector};

/// Gravity of the scene frame: z up.
pub const STANDARD_GRAVITY: f64 = 9.81;
