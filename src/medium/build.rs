//! How a medium is made from its scene section, in the words `setup` and every medium's
//! builder share. `setup` hands a medium's folder its section and a [`SceneContext`]; the
//! folder answers with a [`MediumPlan`] (its inputs loaded: a bed read or poured), which
//! places the robot's root, warns about the set-up and, once the robot stands there, builds
//! the [`Medium`]. So `setup` assembles any medium the same way, and a new medium is its
//! folder, a variant of `scene::MediumSection` and its line in `MediumSection::plan`.

use super::Medium;
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::grains::{GrainLaw, ImpactEstimate};
use crate::step::{LinkShapes, LinkState};
use std::path::PathBuf;

/// What a medium's builder reads of the scene besides its own section.
pub struct SceneContext<'a> {
    /// The scene's name in errors (a file path, or `builtin:…`).
    pub source: &'a str,
    /// Resolves a path given in the scene against the scene's directory.
    pub resolve: Box<dyn Fn(&str) -> PathBuf + 'a>,
    /// Gravity (m/s²), z up.
    pub gravity_m_s2: [f64; 3],
    /// Simulated duration (s).
    pub duration_s: f64,
    /// Where the robot will go, for media sized to its path (a DEM bed's copies): asked only
    /// when needed, since only the wave controller can foresee it (`None` for the others).
    pub swim_path: Box<dyn Fn() -> Result<Option<SwimPath>> + 'a>,
    /// Each link's direction of the robot's body axis in its own frame at zero joint angles
    /// (`RobotModel::link_body_axes`): along the chain, for laws that treat a link as a rod;
    /// empty without a robot.
    pub link_body_axes: Vec<crate::math::Vector>,
    /// The robot's `<robot name>` (empty without a robot).
    pub robot_name: String,
    /// What drives the joints, for media whose validity is bounded by gait (an RFT law).
    pub drive: Drive,
}

/// The controller of a scene, in the terms a medium's validity range uses.
#[derive(Clone, Debug, PartialEq)]
pub enum Drive {
    /// The traveling wave: its frequency, waves on the body ξ and A/λ (`None` when the scene
    /// gives the joint amplitude instead).
    Wave {
        frequency_hz: f64,
        periods_on_body: f64,
        amplitude_over_wavelength: Option<f64>,
    },
    /// Any other controller, by its `kind`.
    Other { kind: &'static str },
}

impl SceneContext<'_> {
    /// Resolves a path given in the scene.
    pub fn resolve(&self, p: &str) -> PathBuf {
        (self.resolve)(p)
    }

    /// Puts the scene's name in front of an input error.
    pub fn prefix_input(&self, e: Error) -> Error {
        prefix_input(self.source, e)
    }
}

/// Puts the name of scene `source` in front of an input error (other errors name their file).
pub fn prefix_input(source: &str, e: Error) -> Error {
    match e {
        Error::Input(m) => Error::input(format!("scene {source}: {m}")),
        e => e,
    }
}

/// The step robot and medium share, as the set-up chose it (`setup::time_step`), and why:
/// `summary.json`'s `time_step`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepChoice {
    pub dt_s: f64,
    /// The scene asked for `"auto"`.
    pub auto: bool,
    /// The fastest impacts foreseen (grain media; `None` for the others).
    pub estimate: Option<ImpactEstimate>,
    /// The estimate's collision time over dt.
    pub steps_per_collision: Option<f64>,
    /// One sentence of how dt follows from the estimate (grain media).
    pub reasoning: Option<String>,
}

impl StepChoice {
    /// The step `dt_s`, chosen by `"auto"` when `auto`, with the impacts foreseen.
    pub fn new(dt_s: f64, auto: bool, estimate: Option<ImpactEstimate>) -> StepChoice {
        StepChoice {
            dt_s,
            auto,
            estimate,
            steps_per_collision: estimate.map(|e| e.collision_s / dt_s),
            reasoning: estimate.map(|e| e.reasoning(dt_s)),
        }
    }
}

/// Where a wave-driven robot can go: its length, lateral envelope (half-width of the swept
/// band) and an upper estimate of its forward travel (m).
#[derive(Clone, Copy, Debug)]
pub struct SwimPath {
    pub body_length: f64,
    pub envelope: f64,
    pub travel: f64,
}

/// A medium whose inputs are loaded, waiting for the robot. `setup` calls, in order:
/// [`root_position`](Self::root_position) (before the robot is built),
/// [`start_warnings`](Self::start_warnings), [`grain_law`](Self::grain_law) (for the step),
/// [`build`](Self::build) (with the robot placed),
/// [`medium_warnings`](Self::medium_warnings).
pub trait MediumPlan {
    /// Hash of the medium's input file as read (a bed), for the summary and checkpoints;
    /// `None` for media without one.
    fn input_hash(&self) -> Option<String> {
        None
    }

    /// Where the robot's root frame starts, from the scene's `robot.position_m` (a buried
    /// robot: below the medium's surface).
    fn root_position(&self, position_m: [f64; 3]) -> Result<[f64; 3]> {
        Ok(position_m)
    }

    /// Height of the medium's free surface (m), where it has one (a bed's measured surface,
    /// RFT's surface): the depth a swim's drag data are referred to (`calibrate-rft
    /// --from-swim`), recorded in the summary.
    fn free_surface_height(&self) -> Option<f64> {
        None
    }

    /// What the user should know before trusting the result, for a robot whose root starts
    /// at `start` and moves along `path` (a bed too small for it, a law used outside the
    /// range it was validated on, …).
    fn start_warnings(&self, _start: Vector, _path: Option<SwimPath>) -> Vec<String> {
        Vec::new()
    }

    /// What the step depends on in the medium's grain law (`time.dt_s = "auto"`); `None`
    /// for media without grains, which refuse `"auto"`.
    fn grain_law(&self) -> Option<GrainLaw> {
        None
    }

    /// The medium around the robot at its start: every link's state and shapes, stepping
    /// with `step`.
    fn build(
        &self,
        links: &[LinkState],
        shapes: &[LinkShapes],
        step: &StepChoice,
    ) -> Result<Box<dyn Medium>>;

    /// What the user should know about the built medium stepping with `dt_s` (its cost, …).
    fn medium_warnings(&self, _medium: &dyn Medium, _dt_s: f64) -> Vec<String> {
        Vec::new()
    }
}
