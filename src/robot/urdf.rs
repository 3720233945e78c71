//! URDF → `RobotModel`, with validation. (Being written.)

use super::model::RobotModel;
use crate::error::{Error, Result};
use std::path::Path;

/// Loads and validates a URDF file.
pub fn load(path: &Path) -> Result<RobotModel> {
    Err(Error::input(format!(
        "{}: URDF loader not written yet",
        path.display()
    )))
}
