//! Scene → running `Simulation`: the robot loaded and placed, its servos, its controller and
//! one medium, whichever the scene names. The medium's folder does the medium's part
//! (`scene::MediumSection::plan` → `medium::build::MediumPlan`: its bed, burial, margins, the
//! medium itself); this module only calls the plan's steps in order.

pub mod controller;
pub mod robot;
pub mod servos;
pub mod time_step;

pub use controller::{body_chain, joint_infos, swim_path};
pub use robot::{load_robot, robot_hash, start_pose};
pub use servos::{continuous_servo_warnings, digital_servo_warnings, servo_params};

use crate::error::Result;
use crate::math::Vector;
use crate::medium::build::{MediumPlan, SceneContext, StepChoice};
use crate::medium::Medium;
use crate::metrics::GaitInfo;
use crate::robot::{RobotBody, RobotModel};
use crate::scene::LoadedScene;
use crate::sim::Simulation;
use std::path::PathBuf;

/// What the runner needs besides the simulation.
pub struct Setup {
    pub sim: Simulation,
    pub gait: Option<GaitInfo>,
    pub body_length_m: f64,
    /// Things the user should know before trusting the result (bed too small, …).
    pub warnings: Vec<String>,
    /// The joint amplitude the controller uses (rad), for the summary.
    pub joint_amplitude_rad: Option<f64>,
    /// Hash of the URDF text (see [`robot_hash`]).
    pub robot_hash: String,
    /// Hash of the medium's input file as read (a DEM bed: see
    /// `medium::dem::build::scene_bed`); `None` without one.
    pub bed_hash: Option<String>,
    /// The medium's free surface height (m; see `MediumPlan::free_surface_height`).
    pub free_surface_height_m: Option<f64>,
    /// The step robot and medium share, and why (`time_step`).
    pub time_step: StepChoice,
}

/// Options of `build_with` that a scene does not say.
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {
    /// Where an external controller process's stderr goes (the runner passes
    /// `OUT/controller.log`); `None` leaves it on sandswim's stderr.
    pub controller_log: Option<PathBuf>,
}

/// What a medium's builder reads of `scene`; the robot's path (for a bed sized to it) is
/// foreseen for `model` (none without a model).
pub fn scene_context<'a>(
    scene: &'a LoadedScene,
    model: Option<&'a RobotModel>,
) -> SceneContext<'a> {
    let s = &scene.scene;
    SceneContext {
        source: &scene.source,
        resolve: Box::new(|p| scene.resolve(p)),
        gravity_m_s2: s.gravity_m_s2,
        duration_s: s.time.duration_s,
        swim_path: Box::new(move || match model {
            Some(m) => swim_path(m, scene),
            None => Ok(None),
        }),
        link_body_axes: model.map(RobotModel::link_body_axes).unwrap_or_default(),
        robot_name: model.map(|m| m.name.clone()).unwrap_or_default(),
        drive: s.controller.drive(),
    }
}

/// Builds the simulation a scene describes.
pub fn build(scene: &LoadedScene) -> Result<Setup> {
    build_with(scene, &BuildOptions::default())
}

/// Builds the simulation a scene describes, with `opts`.
pub fn build_with(scene: &LoadedScene, opts: &BuildOptions) -> Result<Setup> {
    let model = load_robot(scene)?;
    let robot_hash = robot_hash(scene)?;
    let ctx = scene_context(scene, Some(&model));
    let plan = scene.scene.medium.plan(&ctx)?;
    let s = &scene.scene;
    let g = s.gravity_m_s2;
    let step = time_step::resolve(scene, &model, plan.as_ref())?;
    let dt = step.dt_s;
    let start = start_pose(&model, scene, plan.as_ref())?;
    let mut robot = RobotBody::build(&model, &start, dt, Vector::new(g[0], g[1], g[2]))?;
    robot.momentum_projection = s.robot.momentum_projection;
    let servos = servo_params(&model, scene)?;
    let body_length_m = model.body_length();
    let control = controller::build(&model, scene, dt, opts.controller_log.as_ref())?;
    let mut warnings = model.warnings.clone();
    warnings.extend(plan.start_warnings(start.root.translation, (ctx.swim_path)()?));
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let servo_warnings = digital_servo_warnings(&model, &servos, dt)
        .into_iter()
        .chain(continuous_servo_warnings(&model, &servos, dt));
    for w in servo_warnings {
        eprintln!("warning: {w}");
        warnings.push(w);
    }
    let medium = medium_for(plan.as_ref(), &robot, &step)?;
    for w in plan.medium_warnings(medium.as_ref(), dt) {
        eprintln!("warning: {w}");
        warnings.push(w);
    }
    let bed_hash = plan.input_hash();
    let free_surface_height_m = plan.free_surface_height();
    // The plan's inputs (a bed of 10⁵ grains) are not needed once the medium holds its own,
    // and the context borrows the model that the simulation takes.
    drop(plan);
    drop(ctx);
    let sim = Simulation::new(model, robot, servos, control.controller, medium)?;
    Ok(Setup {
        sim,
        gait: control.gait,
        body_length_m,
        joint_amplitude_rad: control.joint_amplitude_rad,
        warnings,
        robot_hash,
        bed_hash,
        free_surface_height_m,
        time_step: step,
    })
}

/// The step `scene` would run with (`time_step::resolve`), from the robot and the medium's
/// plan (its bed read or poured) without building the simulation: `sandswim run --dry-run`,
/// and studies that derive steps from a scene's.
pub fn resolve_time_step(scene: &LoadedScene) -> Result<StepChoice> {
    let model = load_robot(scene)?;
    let ctx = scene_context(scene, Some(&model));
    let plan = scene.scene.medium.plan(&ctx)?;
    time_step::resolve(scene, &model, plan.as_ref())
}

/// The plan's medium around `robot` as it starts, stepping with `step`.
fn medium_for(
    plan: &dyn MediumPlan,
    robot: &RobotBody,
    step: &StepChoice,
) -> Result<Box<dyn Medium>> {
    let mut links = Vec::new();
    robot.read_link_states(&mut links);
    plan.build(&links, robot.link_shapes(), step)
}
