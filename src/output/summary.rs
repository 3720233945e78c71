//! `summary.json`: one object describing a run. Written at the start (`completed: false`),
//! refreshed during long runs and replaced at the end.

use serde::Serialize;

/// The run summary. Field meanings are in docs/outputs.md ("Outputs").
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    pub sandswim_version: String,
    pub scene: String,
    pub scene_hash: String,
    /// Hash of the robot's URDF text.
    pub robot_hash: String,
    /// Hash of the bed file's bytes (null without a bed).
    pub bed_hash: Option<String>,
    pub overrides: Vec<String>,
    pub robot: String,
    pub medium: String,
    pub completed: bool,
    /// Warnings about the set-up (bed too small, …).
    pub warnings: Vec<String>,
    pub error: Option<String>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub steps: u64,
    pub dt_s: f64,
    /// How dt was chosen: the scene's number or `"auto"`, the impacts foreseen (grain
    /// media), the steps per collision at them and the reasoning (`medium::build::StepChoice`).
    pub time_step: Option<crate::medium::build::StepChoice>,
    /// The fastest impacts the run made (grain media watching them,
    /// `medium::grains::impact_watch`): peak grain and grain–link speeds, peak overlaps,
    /// and the steps per collision they left.
    pub impacts: Option<crate::medium::grains::Impacts>,
    pub particles: usize,
    /// The medium's physical parameters in force (DEM: the contact law after the scene's
    /// `medium.contact` and `mu_body_particle`; see `Medium::parameters`).
    pub medium_parameters: std::collections::BTreeMap<String, f64>,
    /// The medium's free surface height (m; null for media without one).
    pub free_surface_height_m: Option<f64>,
    pub body_length_m: f64,
    pub mass_kg: f64,
    pub frequency_hz: Option<f64>,
    pub joint_amplitude_rad: Option<f64>,
    pub wavelength_m: Option<f64>,
    pub wave_speed_m_s: Option<f64>,
    pub forward_speed_m_s: Option<f64>,
    pub lateral_speed_m_s: Option<f64>,
    pub vertical_speed_m_s: Option<f64>,
    /// Depth of the COM below the free surface, averaged over the measured cycles (m; null
    /// without a free surface or whole cycles): where a sinking robot actually swam, the
    /// depth to run a reduced model at for a like-for-like comparison (docs/rft.md).
    pub mean_com_depth_m: Option<f64>,
    pub body_lengths_per_cycle: Option<f64>,
    pub eta: Option<f64>,
    pub cycles_measured: usize,
    pub com_displacement_m: [f64; 3],
    pub joint_tracking_rms_rad: Option<f64>,
    pub mean_abs_torque_n_m: Option<f64>,
    pub mean_mechanical_power_w: Option<f64>,
    pub wall_s_per_sim_s: f64,
    /// Particle-steps per wall second of the whole run, all particles counted (frozen ones
    /// of an active region included; 0 without particles).
    pub particle_steps_per_s: f64,
    /// Time-averaged fraction of particles integrated (DEM with an active region).
    #[serde(default)]
    pub mean_active_fraction: Option<f64>,
    /// Wall seconds per stage of the step (see `sim::StageSeconds`) plus the medium's own
    /// sub-stages (DEM: `coupling`).
    pub profile_s: std::collections::BTreeMap<String, f64>,
    /// The medium's work by kind, done by this process (DEM: neighbour rebuilds, close-list
    /// filters, fused steps, activity updates; see `DemWorld::work_counts`); empty for
    /// media without such work. Like `profile_s`, a resumed run counts from its resume.
    pub medium_work: std::collections::BTreeMap<String, u64>,
}
