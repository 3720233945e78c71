//! The scene's controller: the traveling wave (with its body-shape model and the path it
//! foresees), an external process (with the hello that tells it the robot), or trajectory
//! playback.

use crate::control::process::{Hello, JointInfo, ProcessController, ProcessSpec, PROTOCOL};
use crate::control::trajectory::Trajectory;
use crate::control::wave::shape::{Chain, WaveShape};
use crate::control::wave::TravelingWave;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::medium::build::{prefix_input, SwimPath};
use crate::metrics::GaitInfo;
use crate::robot::{BodyFrame, JointKind, RobotModel};
use crate::scene::{ControllerSection, LoadedScene};
use std::path::PathBuf;
use std::time::Duration;

/// A controller and what the summary says about it.
pub struct Built {
    pub controller: Box<dyn Controller>,
    /// The wave's frequency, wavelength and ramp (`None` for other controllers).
    pub gait: Option<GaitInfo>,
    /// The joint amplitude the controller uses (rad).
    pub joint_amplitude_rad: Option<f64>,
}

/// The controller of `scene` for `model` stepping with `dt_s`; an external process's stderr
/// goes to `controller_log` (`None`: sandswim's stderr).
pub fn build(
    model: &RobotModel,
    scene: &LoadedScene,
    dt_s: f64,
    controller_log: Option<&PathBuf>,
) -> Result<Built> {
    let s = &scene.scene;
    Ok(match &s.controller {
        ControllerSection::Wave {
            frequency_hz,
            periods_on_body,
            amplitude_over_wavelength,
            joint_amplitude_rad,
            ramp_s,
            rate_hz,
        } => {
            let chain = body_chain(model, *periods_on_body);
            let theta0 = joint_amplitude(
                &chain,
                *amplitude_over_wavelength,
                *joint_amplitude_rad,
                scene,
            )?
            .ok_or_else(|| {
                Error::input(format!(
                    "scene {}: controller: give amplitude_over_wavelength or joint_amplitude_rad",
                    scene.source
                ))
            })?;
            let wave = TravelingWave {
                frequency_hz: *frequency_hz,
                periods_on_body: *periods_on_body,
                joint_amplitude_rad: theta0,
                ramp_s: *ramp_s,
                joints: wave_joints(&model.body_frame()),
                rate_hz: *rate_hz,
            };
            let gait = GaitInfo {
                frequency_hz: *frequency_hz,
                wavelength_m: chain.shape(theta0).wavelength_m,
                ramp_s: *ramp_s,
            };
            Built {
                controller: Box::new(wave),
                gait: Some(gait),
                joint_amplitude_rad: Some(theta0),
            }
        }
        ControllerSection::Process {
            command,
            rate_hz,
            timeout_s,
            latency_ticks,
            link_wrenches,
        } => {
            let spec = ProcessSpec {
                command: command.clone(),
                cwd: scene.base_dir.clone(),
                rate_hz: *rate_hz,
                timeout: Duration::from_secs_f64(*timeout_s),
                latency_ticks: *latency_ticks as usize,
                log: controller_log.cloned(),
                link_wrenches: *link_wrenches,
            };
            let hello = Hello {
                kind: "hello",
                protocol: PROTOCOL,
                robot: model.name.clone(),
                joints: joint_infos(model),
                // The rate the ticks really have: they fall on whole steps.
                rate_hz: 1.0 / (crate::sim::control_every(*rate_hz, dt_s) as f64 * dt_s),
                dt_s,
            };
            let c = ProcessController::spawn(&spec, hello)
                .map_err(|e| prefix_input(&scene.source, e))?;
            Built {
                controller: Box::new(c),
                gait: None,
                joint_amplitude_rad: None,
            }
        }
        ControllerSection::Trajectory {
            file,
            interpolation,
            looped,
            rate_hz,
        } => {
            let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
            let t = Trajectory::load(
                &scene.resolve(file),
                &names,
                *interpolation,
                *looped,
                *rate_hz,
            )?;
            Built {
                controller: Box::new(t),
                gait: None,
                joint_amplitude_rad: None,
            }
        }
    })
}

/// Node positions along the body (head first) for the gait's shape model: the robot at zero
/// joint angles in its body frame (`robot::BodyFrame`: x along the chain, head at +x); nodes
/// are the two tips and the lateral joints (the others are held at zero, so the links between
/// two lateral joints bend as one).
pub fn body_chain(model: &RobotModel, periods_on_body: f64) -> Chain {
    let frame = model.body_frame();
    let poses = model.link_poses_at_zero();
    let (lo, hi) = model
        .body_aabb(&frame)
        .map(|(lo, hi)| (lo.x, hi.x))
        .unwrap_or((0.0, 0.0));
    let mut nodes = vec![hi];
    let mut joints: Vec<f64> = model
        .joints
        .iter()
        .zip(&frame.lateral)
        .filter(|(_, lateral)| lateral.is_some())
        .map(|(j, _)| frame.to_body(poses[j.child].translation).x)
        .collect();
    joints.sort_by(|a, b| b.total_cmp(a));
    nodes.extend(joints);
    nodes.push(lo);
    Chain {
        nodes,
        periods_on_body,
    }
}

/// Each joint's part in the wave: the lateral joints, head first, with the signs of their
/// axes along the body plane's normal; the others held at zero.
fn wave_joints(frame: &BodyFrame) -> Vec<Option<(usize, f64)>> {
    let mut i = 0;
    frame
        .lateral
        .iter()
        .map(|l| {
            l.map(|sign| {
                i += 1;
                (i - 1, sign)
            })
        })
        .collect()
}

/// The wave's joint amplitude: from A/λ through the chain's shape model when given (it wins),
/// else the explicit amplitude; `None` when the scene gives neither.
fn joint_amplitude(
    chain: &Chain,
    amplitude_over_wavelength: Option<f64>,
    joint_amplitude_rad: Option<f64>,
    scene: &LoadedScene,
) -> Result<Option<f64>> {
    match (amplitude_over_wavelength, joint_amplitude_rad) {
        (Some(a), _) => chain
            .amplitude_for(a)
            .map(Some)
            .map_err(|e| Error::input(format!("scene {}: {e}", scene.source))),
        (None, t) => Ok(t),
    }
}

/// What a wave gait will look like, foreseen from the scene: its frequency and ramp, the
/// body's wave shape and the body's half-width across its plane. `None` for other
/// controllers, whose motion sandswim cannot foresee, and for a wave without an amplitude.
struct ForeseenWave {
    frequency_hz: f64,
    ramp_s: f64,
    shape: WaveShape,
    half_width: f64,
}

fn foreseen_wave(model: &RobotModel, scene: &LoadedScene) -> Result<Option<ForeseenWave>> {
    let ControllerSection::Wave {
        frequency_hz,
        periods_on_body,
        amplitude_over_wavelength,
        joint_amplitude_rad,
        ramp_s,
        ..
    } = &scene.scene.controller
    else {
        return Ok(None);
    };
    let chain = body_chain(model, *periods_on_body);
    let Some(theta0) = joint_amplitude(
        &chain,
        *amplitude_over_wavelength,
        *joint_amplitude_rad,
        scene,
    )?
    else {
        return Ok(None);
    };
    // Across the body, in its plane.
    let half_width = model
        .body_aabb(&model.body_frame())
        .map_or(0.0, |(lo, hi)| 0.5 * (hi.y - lo.y));
    Ok(Some(ForeseenWave {
        frequency_hz: *frequency_hz,
        ramp_s: *ramp_s,
        shape: chain.shape(theta0),
        half_width,
    }))
}

/// The [`SwimPath`] of a scene with the wave controller (`None` for other controllers, whose
/// motion sandswim cannot foresee).
pub fn swim_path(model: &RobotModel, scene: &LoadedScene) -> Result<Option<SwimPath>> {
    let Some(w) = foreseen_wave(model, scene)? else {
        return Ok(None);
    };
    // Upper estimate of the path: η = 0.5 (the sandfish's, above the robot's 0.34) at the
    // wave speed after the ramp-in.
    let swim_time = (scene.scene.time.duration_s - w.ramp_s).max(0.0);
    Ok(Some(SwimPath {
        body_length: model.body_length(),
        envelope: w.shape.amplitude_m + w.half_width,
        travel: 0.5 * w.frequency_hz * w.shape.wavelength_m * swim_time,
    }))
}

/// The robot's peak surface speed foreseen from a wave gait (m/s), as the sum of bounds on
/// its parts (the triangle inequality: they need not peak together):
/// * the wave's lateral speed `A·ω` (the shape model's amplitude; `ω = 2πf`);
/// * the forward speed, at most the wave speed `f·λ` (η ≤ 1: faster than its own wave only
///   inside a rigid tube);
/// * the turning of a segment about its own axis, at most the wave's slope amplitude
///   `2πA/λ` times `ω`, at the body's half-width.
///
/// It ignores the recoil of the whole body and the servo's lag, which make it slower.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GaitSpeed {
    pub lateral_m_s: f64,
    pub forward_m_s: f64,
    pub turning_m_s: f64,
}

impl GaitSpeed {
    pub fn total(&self) -> f64 {
        self.lateral_m_s + self.forward_m_s + self.turning_m_s
    }
}

/// The [`GaitSpeed`] of a scene with the wave controller (`None` for other controllers, whose
/// motion sandswim cannot foresee).
pub fn gait_speed(model: &RobotModel, scene: &LoadedScene) -> Result<Option<GaitSpeed>> {
    let Some(w) = foreseen_wave(model, scene)? else {
        return Ok(None);
    };
    let omega = 2.0 * std::f64::consts::PI * w.frequency_hz;
    let slope = 2.0 * std::f64::consts::PI * w.shape.amplitude_m / w.shape.wavelength_m;
    Ok(Some(GaitSpeed {
        lateral_m_s: w.shape.amplitude_m * omega,
        forward_m_s: w.frequency_hz * w.shape.wavelength_m,
        turning_m_s: slope * omega * w.half_width,
    }))
}

/// The `hello` joints of a robot (the external controller is told the robot in its own words,
/// so `control` needs no robot type).
pub fn joint_infos(model: &RobotModel) -> Vec<JointInfo> {
    model
        .joints
        .iter()
        .map(|j| JointInfo {
            name: j.name.clone(),
            kind: match j.kind {
                JointKind::Revolute => "revolute",
                JointKind::Continuous => "continuous",
                JointKind::Prismatic => "prismatic",
            },
            lower: j.limits.map(|l| l.0),
            upper: j.limits.map(|l| l.1),
            effort: j.effort,
            velocity: j.velocity,
        })
        .collect()
}
