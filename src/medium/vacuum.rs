//! No medium at all: the robot only feels gravity (if the scene sets any) and its motors.
//! A gait in vacuum must not swim: the test of momentum conservation.

use super::build::MediumPlan;
use super::Medium;
use crate::error::Result;
use crate::step::{LinkShapes, LinkState, Wrench};

/// The empty medium.
#[derive(Clone, Copy, Debug, Default)]
pub struct Vacuum;

impl Medium for Vacuum {
    fn kind(&self) -> &'static str {
        "vacuum"
    }

    fn link_wrenches(
        &mut self,
        _time: f64,
        _links: &[LinkState],
        _shapes: &[LinkShapes],
        _out: &mut [Wrench],
    ) -> Result<()> {
        Ok(())
    }
}

/// Nothing to prepare: the plan of a vacuum is the vacuum.
impl MediumPlan for Vacuum {
    fn build(
        &self,
        _links: &[LinkState],
        _shapes: &[LinkShapes],
        _step: &crate::medium::build::StepChoice,
    ) -> Result<Box<dyn Medium>> {
        Ok(Box::new(Vacuum))
    }
}
