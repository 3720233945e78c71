//! `time.dt_s` resolved once, after the medium's plan (its bed read) and before the robot is
//! built, since robot and medium share the step: a number is taken as given; `"auto"` is the
//! collision time of the fastest impact the scene can make over the steps per collision the
//! convergence study justified (`medium::grains::time_step`), rounded down to divide the
//! duration. Everything after the set-up
//! sees the number (`StepChoice::dt_s`); the choice and its reasoning go into summary.json's
//! `time_step` and, for `"auto"`, to stderr at the start.

use super::controller::{gait_speed, GaitSpeed};
use crate::error::{Error, Result};
use crate::medium::build::{MediumPlan, StepChoice};
use crate::medium::grains::ImpactEstimate;
use crate::robot::RobotModel;
use crate::scene::{LoadedScene, TimeStep};

/// The step of `scene` for `model` in the medium `plan` (see the module doc). `"auto"` is
/// refused, naming the field, for media without grains and for controllers whose speeds
/// cannot be foreseen.
pub fn resolve(
    scene: &LoadedScene,
    model: &RobotModel,
    plan: &dyn MediumPlan,
) -> Result<StepChoice> {
    let s = &scene.scene;
    let gait = gait_speed(model, scene)?;
    let g = s.gravity_m_s2;
    let g = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let estimate = plan
        .grain_law()
        .map(|law| ImpactEstimate::new(law, gait.map(|v| v.total()), g));
    let dt = match s.time.dt_s {
        TimeStep::Seconds(dt) => return Ok(with_gait(StepChoice::new(dt, false, estimate), gait)),
        TimeStep::Auto => {
            let refuse = |why: String| {
                Error::input(format!(
                    "scene {}: time.dt_s = \"auto\": {why}; give the step in seconds, e.g. \
                     time.dt_s = 5e-5",
                    scene.source
                ))
            };
            let Some(e) = estimate else {
                return Err(refuse(format!(
                    "chooses the step from a grain contact law (medium.kind = \"dem\" or \
                     \"lammps\"); medium.kind = \"{}\" has none",
                    s.medium.kind()
                )));
            };
            if gait.is_none() {
                let kind = s.controller.kind();
                return Err(refuse(format!(
                    "needs the robot's speed, which sandswim foresees from the wave \
                     controller's gait only (controller.kind = \"{kind}\")"
                )));
            }
            // Rounded down to a step that divides the duration: the run then ends on the
            // duration (within rounding) instead of up to half a step short of it, where the
            // last cycle boundary, and with it η, would be missed.
            let d = s.time.duration_s;
            let dt = d / (d / e.auto_dt()).ceil();
            if dt > d {
                return Err(refuse(format!(
                    "dt = {dt:.3e} s is longer than time.duration_s = {}",
                    s.time.duration_s
                )));
            }
            dt
        }
    };
    let choice = with_gait(StepChoice::new(dt, true, estimate), gait);
    if let Some(r) = &choice.reasoning {
        eprintln!("time.dt_s = \"auto\": {r}");
    }
    Ok(choice)
}

/// Adds the gait's parts to the reasoning.
fn with_gait(mut c: StepChoice, gait: Option<GaitSpeed>) -> StepChoice {
    if let (Some(r), Some(g)) = (c.reasoning.as_mut(), gait) {
        r.push_str(&format!(
            " (robot speed {:.3} m/s = wave lateral A·ω {:.3} + forward ≤ f·λ {:.3} + turning \
             {:.3} at its half-width)",
            g.total(),
            g.lateral_m_s,
            g.forward_m_s,
            g.turning_m_s
        ));
    }
    c
}
