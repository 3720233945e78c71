//! The scene file's schema (TOML). Unknown keys are rejected by serde with the key's name and
//! the valid ones. Units are in the field names.

pub use crate::control::trajectory::Interpolation;
use crate::error::Result;
use crate::medium::build::{MediumPlan, SceneContext};
use crate::medium::dem::DemPlan;
use crate::medium::lammps::LammpsPlan;
// Each medium's section lives with the medium; re-exported where the schema is read.
pub use crate::medium::dem::{ActiveRegionSection, DemSection, Replicate};
pub use crate::medium::floor::FloorSection;
use crate::medium::rft::RftPlan;
pub use crate::medium::rft::RftSection;
use crate::medium::vacuum::Vacuum;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A whole scene.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A name for the outputs (defaults to the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Gravity vector (m/s²), z up.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: [f64; 3],
    pub robot: RobotSection,
    #[serde(default)]
    pub servo: ServoSection,
    pub controller: ControllerSection,
    pub medium: MediumSection,
    pub time: TimeSection,
    #[serde(default)]
    pub output: OutputSection,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -crate::math::STANDARD_GRAVITY]
}

impl Scene {
    /// Periods on the body of the wave controller (1 for other controllers).
    pub fn controller_periods(&self) -> f64 {
        match &self.controller {
            ControllerSection::Wave {
                periods_on_body, ..
            } => *periods_on_body,
            _ => 1.0,
        }
    }
}

/// The robot and its start pose.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// URDF file, relative to the scene file, or `builtin:sandfish7`.
    pub urdf: String,
    /// World position of the root link frame (m).
    #[serde(default)]
    pub position_m: [f64; 3],
    /// Heading of the root link's x axis about z (degrees).
    #[serde(default)]
    pub heading_deg: f64,
    /// Start angle per joint name (rad); joints not named start at 0.
    #[serde(default)]
    pub joint_angles_rad: BTreeMap<String, f64>,
    /// Correct rapier's O(dt) linear-momentum drift after each step (`robot::multibody`).
    #[serde(default = "yes")]
    pub momentum_projection: bool,
}

fn yes() -> bool {
    true
}

/// Servo settings: defaults for every joint (from the URDF limits when absent) and per-joint
/// overrides (`robot::servo` describes the model).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSection {
    /// Proportional gain for every joint (N·m/rad).
    pub kp: Option<f64>,
    /// Derivative gain for every joint (N·m·s/rad).
    pub kd: Option<f64>,
    /// Stall torque for every joint (N·m).
    pub max_torque_n_m: Option<f64>,
    /// No-load speed for every joint (rad/s).
    pub max_speed_rad_s: Option<f64>,
    /// Position-error deadband for every joint (rad).
    pub deadband_rad: Option<f64>,
    /// Linear torque–speed curve on (default) or off for every joint.
    pub torque_speed_curve: Option<bool>,
    /// Position resolution of measured angle and set point (rad); 0 = exact.
    pub resolution_rad: Option<f64>,
    /// Servo loop rate (Hz), torque held between updates; absent = continuous.
    pub rate_hz: Option<f64>,
    /// Per joint name.
    #[serde(default)]
    pub joints: BTreeMap<String, ServoOverride>,
}

impl ServoSection {
    /// The settings that apply to every joint.
    pub fn all(&self) -> ServoOverride {
        ServoOverride {
            kp: self.kp,
            kd: self.kd,
            max_torque_n_m: self.max_torque_n_m,
            max_speed_rad_s: self.max_speed_rad_s,
            deadband_rad: self.deadband_rad,
            torque_speed_curve: self.torque_speed_curve,
            resolution_rad: self.resolution_rad,
            rate_hz: self.rate_hz,
        }
    }
}

/// Optional servo parameters; `None` keeps the default.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoOverride {
    /// Proportional gain (N·m/rad).
    pub kp: Option<f64>,
    /// Derivative gain (N·m·s/rad).
    pub kd: Option<f64>,
    /// Stall torque (N·m).
    pub max_torque_n_m: Option<f64>,
    /// No-load speed (rad/s).
    pub max_speed_rad_s: Option<f64>,
    /// Position-error deadband (rad).
    pub deadband_rad: Option<f64>,
    /// Linear torque–speed curve on or off.
    pub torque_speed_curve: Option<bool>,
    /// Position resolution (rad); 0 = exact.
    pub resolution_rad: Option<f64>,
    /// Servo loop rate (Hz); absent = continuous.
    pub rate_hz: Option<f64>,
}

/// The controller.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSection {
    /// The traveling-wave gait.
    Wave {
        frequency_hz: f64,
        #[serde(default = "one")]
        periods_on_body: f64,
        /// Body-shape amplitude A/λ (give this or `joint_amplitude_rad`).
        #[serde(default)]
        amplitude_over_wavelength: Option<f64>,
        /// Joint amplitude θ₀ (rad).
        #[serde(default)]
        joint_amplitude_rad: Option<f64>,
        #[serde(default = "default_ramp")]
        ramp_s: f64,
        /// Control rate (Hz); absent = every physics step.
        #[serde(default)]
        rate_hz: Option<f64>,
    },
    /// An external process speaking JSON lines on stdin/stdout (`control::process`).
    Process {
        /// Program and arguments; a relative program path (one with a `/`) resolves against the
        /// scene's directory, which is also the process's working directory.
        command: Vec<String>,
        /// Control rate (Hz); absent = every physics step.
        #[serde(default)]
        rate_hz: Option<f64>,
        /// Seconds to wait for each reply (ready, targets) before the run fails.
        #[serde(default = "default_timeout")]
        timeout_s: f64,
        /// Targets computed from tick K apply at tick K + latency_ticks.
        #[serde(default)]
        latency_ticks: u64,
        /// Send each link's medium wrench (force, torque) in every state message.
        #[serde(default)]
        link_wrenches: bool,
    },
    /// Playback of joint targets from a CSV file (`control::trajectory`).
    Trajectory {
        /// CSV file, relative to the scene: `time_s` and one column per joint (`<joint>` or
        /// `<joint>_target_rad`).
        file: String,
        #[serde(default)]
        interpolation: Interpolation,
        /// Repeat the trajectory after its last time.
        #[serde(default, rename = "loop")]
        looped: bool,
        /// Control rate (Hz); absent = every physics step.
        #[serde(default)]
        rate_hz: Option<f64>,
    },
}

impl ControllerSection {
    /// Scene keyword of the controller.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSection::Wave { .. } => "wave",
            ControllerSection::Process { .. } => "process",
            ControllerSection::Trajectory { .. } => "trajectory",
        }
    }

    /// The controller as a medium's validity range sees it.
    pub fn drive(&self) -> crate::medium::build::Drive {
        use crate::medium::build::Drive;
        match self {
            ControllerSection::Wave {
                frequency_hz,
                periods_on_body,
                amplitude_over_wavelength,
                ..
            } => Drive::Wave {
                frequency_hz: *frequency_hz,
                periods_on_body: *periods_on_body,
                amplitude_over_wavelength: *amplitude_over_wavelength,
            },
            other => Drive::Other { kind: other.kind() },
        }
    }
}

fn default_timeout() -> f64 {
    5.0
}

fn one() -> f64 {
    1.0
}
fn default_ramp() -> f64 {
    0.5
}

/// The medium: one variant per medium, its fields in the medium's own folder (the section
/// type), turned into the medium by that folder's plan ([`MediumSection::plan`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MediumSection {
    /// No forces.
    Vacuum {},
    /// A rigid floor with the paper's contact law (`medium::floor`).
    Floor(FloorSection),
    /// A DEM bed of spheres coupled to the robot (`medium::dem`).
    Dem(DemSection),
    /// The same bed integrated by LAMMPS, under MPI (`medium::lammps`, feature `lammps`).
    Lammps(DemSection),
    /// Resistive force theory (`medium::rft`).
    Rft(RftSection),
}

impl MediumSection {
    /// Scene keyword of the medium.
    pub fn kind(&self) -> &'static str {
        match self {
            MediumSection::Vacuum {} => "vacuum",
            MediumSection::Floor(_) => "floor",
            MediumSection::Dem(_) => "dem",
            MediumSection::Lammps(_) => "lammps",
            MediumSection::Rft(_) => "rft",
        }
    }

    /// The medium's plan: its folder's builder, given the scene around the section (a DEM
    /// bed is loaded or poured here).
    pub fn plan(&self, ctx: &SceneContext) -> Result<Box<dyn MediumPlan>> {
        Ok(match self {
            MediumSection::Vacuum {} => Box::new(Vacuum),
            MediumSection::Floor(s) => Box::new(s.clone()),
            MediumSection::Dem(s) => Box::new(DemPlan::new(s, ctx)?),
            MediumSection::Lammps(s) => Box::new(LammpsPlan::new(s, ctx)?),
            MediumSection::Rft(s) => Box::new(RftPlan::new(s, ctx)?),
        })
    }
}

/// Time stepping.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSection {
    /// Simulated duration (s).
    pub duration_s: f64,
    /// Time step (s), shared by robot and medium, or `"auto"` (resolved once at set-up,
    /// `setup::time_step`; everything after the set-up sees the number).
    pub dt_s: super::TimeStep,
}

/// What is written.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Time-series sampling rate (Hz).
    #[serde(default = "default_sample_hz")]
    pub sample_hz: f64,
    /// VTK frames (robot shapes and particles) per simulated second for ParaView; 0 = none.
    #[serde(default)]
    pub frames_hz: f64,
    /// Also write the medium's wrench on every link (force and torque about its COM, world
    /// frame, full precision) into `timeseries.csv`, for comparing media and engines.
    #[serde(default)]
    pub link_wrenches: bool,
    /// Also write every link's kinematic state (its body frame's pose: the centre of mass and
    /// the URDF link axes; linear and angular velocity, world frame, full precision) into
    /// `timeseries.csv`: with `link_wrenches`, the data a drag law is fitted to
    /// (`calibrate-rft --from-swim`).
    #[serde(default)]
    pub link_states: bool,
}

fn default_sample_hz() -> f64 {
    100.0
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            sample_hz: default_sample_hz(),
            frames_hz: 0.0,
            link_wrenches: false,
            link_states: false,
        }
    }
}
