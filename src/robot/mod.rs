//! The robot: URDF → validated model → rapier multibody, servos, joint read-out.

pub mod model;
pub mod urdf;

pub use model::{Geometry, JointKind, JointModel, LinkModel, RobotModel, ShapeModel};
