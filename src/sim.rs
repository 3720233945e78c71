//! One `Simulation`: robot, servos, controller and medium, advanced one dt at a time.
//!
//! The stages of `step`, in order (design.md, "Data flow of one step"):
//! 1. read the joint state; 2. tick the controller if due (targets held between ticks);
//! 3. servos turn targets into motor commands or held joint torques (rate limit, quantisation,
//!    deadband, PD, torque–speed limit: `robot::servo`);
//! 4. the medium computes one wrench per link from the links' state at t;
//! 5. wrenches replace last step's external forces, rapier steps the multibody;
//! 6. the medium advances its own state; 7. the watchdog checks the robot's state.

use crate::control::{ControlInput, Controller, JointTarget};
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::Medium;
use crate::robot::{JointKind, MotorCommand, RobotBody, RobotModel, Servo, ServoCommand};
use crate::step::{LinkState, Wrench};
use std::time::Instant;

/// A running simulation.
pub struct Simulation {
    pub model: RobotModel,
    robot: RobotBody,
    servos: Vec<Servo>,
    controller: Box<dyn Controller>,
    medium: Box<dyn Medium>,
    dt: f64,
    steps: u64,
    /// Step index at which the controller ticks next.
    next_control_step: u64,
    /// Physics steps per controller tick.
    control_every: u64,
    state: JointArrays,
    links: Vec<LinkState>,
    wrenches: Vec<Wrench>,
    motor_cmds: Vec<MotorCommand>,
    /// Per servo: physics steps per update of a digital servo (`None`: continuous).
    servo_every: Vec<Option<u64>>,
    /// Per joint: its torque is applied explicitly this step (digital servo, torque target).
    explicit: Vec<bool>,
    /// Wrenches handed to rapier: the medium's, the probe and digital servos' joint torques.
    applied: Vec<Wrench>,
    /// An extra force on one link (tests and probes).
    probe: Option<(usize, Vector)>,
    /// Wall seconds per stage of `step`, for the run's profile.
    profile: StageSeconds,
    /// The body axis in the root frame (`robot::BodyFrame`), what the heading is measured on.
    body_axis: Vector,
}

/// Wall seconds spent in each stage of `Simulation::step` so far.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct StageSeconds {
    /// Joint read-out, controller, servos, motor commands.
    pub control: f64,
    /// The medium's wrenches on the links (DEM: coupling and the second half kick).
    pub medium_wrenches: f64,
    /// rapier's multibody step and the momentum projection.
    pub robot: f64,
    /// The medium's own advance (DEM: first half kick, drift, neighbour lists, forces).
    pub medium_advance: f64,
}

/// Per-joint quantities of the current step.
#[derive(Clone, Debug, Default)]
pub struct JointArrays {
    /// Controller targets (held between ticks).
    pub targets: Vec<JointTarget>,
    /// Rate-limited servo commands.
    pub commands: Vec<ServoCommand>,
    /// Joint displacements at the start of the step.
    pub positions: Vec<f64>,
    /// Joint velocities at the start of the step.
    pub velocities: Vec<f64>,
    /// Servo torque (N·m): the servo law after its limits, evaluated at the start of the step
    /// (continuous servos) or held since the last update (digital servos).
    pub torques: Vec<f64>,
}

impl Simulation {
    /// Assembles a simulation from its parts.
    pub fn new(
        model: RobotModel,
        robot: RobotBody,
        servos: Vec<Servo>,
        controller: Box<dyn Controller>,
        medium: Box<dyn Medium>,
    ) -> Result<Self> {
        let n = model.joints.len();
        if servos.len() != n {
            return Err(Error::input(format!(
                "{} servos for {} joints",
                servos.len(),
                n
            )));
        }
        let dt = robot.dt();
        let control_every = control_every(controller.rate_hz(), dt);
        let links = model.links.len();
        let servo_every = servos
            .iter()
            .map(|s| s.params.rate_hz.map(|hz| self::control_every(Some(hz), dt)))
            .collect();
        let body_axis = model.body_frame().axis;
        let mut sim = Simulation {
            body_axis,
            model,
            robot,
            servos,
            controller,
            medium,
            dt,
            steps: 0,
            next_control_step: 0,
            control_every,
            state: JointArrays {
                targets: vec![JointTarget::default(); n],
                commands: vec![ServoCommand::default(); n],
                positions: vec![0.0; n],
                velocities: vec![0.0; n],
                torques: vec![0.0; n],
            },
            links: Vec::with_capacity(links),
            wrenches: vec![Wrench::ZERO; links],
            motor_cmds: vec![MotorCommand::default(); n],
            servo_every,
            explicit: vec![false; n],
            applied: vec![Wrench::ZERO; links],
            probe: None,
            profile: StageSeconds::default(),
        };
        sim.robot.read_link_states(&mut sim.links);
        sim.robot.read_joint_positions(&mut sim.state.positions);
        Ok(sim)
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Per-joint arrays of the last step.
    pub fn joints(&self) -> &JointArrays {
        &self.state
    }

    /// Link states after the last step.
    pub fn links(&self) -> &[LinkState] {
        &self.links
    }

    /// Collision shapes of every link, posed in the link body frames of `links()`.
    pub fn link_shapes(&self) -> &[crate::step::LinkShapes] {
        self.robot.link_shapes()
    }

    /// The wrenches the medium applied in the last step.
    pub fn medium_wrenches(&self) -> &[Wrench] {
        &self.wrenches
    }

    /// The medium.
    pub fn medium(&self) -> &dyn Medium {
        self.medium.as_ref()
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.robot.link_masses().iter().sum()
    }

    /// Centre of mass of the robot (m).
    pub fn com(&self) -> Vector {
        let m = self.robot.link_masses();
        let total: f64 = m.iter().sum();
        self.links
            .iter()
            .zip(m)
            .fold(Vector::ZERO, |acc, (l, &mi)| acc + l.com * mi)
            / total
    }

    /// Linear momentum of the robot (kg·m/s).
    pub fn momentum(&self) -> Vector {
        self.links
            .iter()
            .zip(self.robot.link_masses())
            .fold(Vector::ZERO, |acc, (l, &mi)| acc + l.linvel * mi)
    }

    /// Heading of the body axis (`robot::BodyFrame`; the root link's x for a robot described
    /// along it) in the horizontal plane (rad).
    pub fn heading(&self) -> f64 {
        let x = self.links[0].pose.rotation * self.body_axis;
        x.y.atan2(x.x)
    }

    /// Adds an external force on link `link` at its centre of mass for the next steps, on top
    /// of the medium (for tests and probes). Cleared with `clear_probe_force`.
    pub fn set_probe_force(&mut self, link: usize, force: Vector) {
        self.probe = Some((link, force));
    }

    /// Removes the probe force.
    pub fn clear_probe_force(&mut self) {
        self.probe = None;
    }

    /// Wall seconds per stage so far.
    pub fn profile(&self) -> StageSeconds {
        self.profile
    }

    /// Replaces the controller (a library caller's own `Controller`, see `control`); it ticks
    /// first at the next step, then at its own rate.
    pub fn set_controller(&mut self, controller: Box<dyn Controller>) {
        self.control_every = control_every(controller.rate_hz(), self.dt);
        self.controller = controller;
        self.next_control_step = self.steps;
    }

    /// Sets the joint targets by hand, one per joint in `model.joints` order, held until the
    /// next call. The controller is replaced by [`Manual`](crate::control::Manual), which
    /// never changes targets, so from here on the caller drives the robot.
    pub fn set_targets(&mut self, targets: &[JointTarget]) -> Result<()> {
        if targets.len() != self.state.targets.len() {
            return Err(Error::input(format!(
                "set_targets: {} targets for {} joints",
                targets.len(),
                self.state.targets.len()
            )));
        }
        check_targets(targets, self.time())?;
        if self.controller.kind() != "manual" {
            self.set_controller(Box::new(crate::control::Manual));
        }
        self.state.targets.copy_from_slice(targets);
        Ok(())
    }

    /// The servos (parameters and state), in joint order.
    pub fn servos(&self) -> &[Servo] {
        &self.servos
    }

    /// Ends the run: tells the controller (an external process says goodbye and exits).
    pub fn finish(&mut self) -> Result<()> {
        self.controller.finish()
    }

    /// The simulation's dynamic state for a checkpoint (see `crate::checkpoint`): step counter,
    /// the joint arrays of the last step (targets are held between controller ticks), stage
    /// timers, servo set points, rapier's state and the medium's. Refused for a controller
    /// that cannot be checkpointed (an external process).
    pub fn save_state(&self) -> Result<Vec<u8>> {
        self.save_state_with(true)
    }

    /// [`save_state`](Self::save_state) with the wall-time counters (stage timers) written as
    /// 0: two runs in the same state give the same bytes (for comparing runs bit for bit).
    pub fn dynamic_state(&self) -> Result<Vec<u8>> {
        self.save_state_with(false)
    }

    fn save_state_with(&self, timers: bool) -> Result<Vec<u8>> {
        use crate::binio::Writer;
        if let Some(why) = self.controller.checkpoint_refusal() {
            return Err(Error::input(why));
        }
        if let Some(why) = self.medium.checkpoint_refusal() {
            return Err(Error::input(why));
        }
        // Not in checkpoint format 1: a digital servo's held torque and phase, torque targets.
        if self.servo_every.iter().any(Option::is_some) {
            return Err(Error::input(
                "digital servos (servo.rate_hz) cannot be checkpointed yet: their held torques \
                 are not in the checkpoint format; run without --checkpoint-every or use \
                 continuous servos",
            ));
        }
        if self.state.targets.iter().any(|t| t.torque.is_some()) {
            return Err(Error::input(
                "torque targets cannot be checkpointed yet; run without --checkpoint-every",
            ));
        }
        let mut w = Vec::new();
        w.put_u64(self.steps);
        w.put_u64(self.next_control_step);
        w.put_u64(self.control_every);
        let st = &self.state;
        w.put_u64(self.servos.len() as u64);
        for k in 0..self.servos.len() {
            let (t, c) = (st.targets[k], st.commands[k]);
            for x in [
                t.position,
                t.velocity,
                c.position,
                c.velocity,
                st.positions[k],
                st.velocities[k],
                st.torques[k],
            ] {
                w.put_f64(x);
            }
            match self.servos[k].set_point() {
                Some(x) => {
                    w.put_u8(1);
                    w.put_f64(x);
                }
                None => {
                    w.put_u8(0);
                    w.put_f64(0.0);
                }
            }
        }
        let p = self.profile;
        for x in [p.control, p.medium_wrenches, p.robot, p.medium_advance] {
            w.put_f64(if timers { x } else { 0.0 });
        }
        w.put_bytes(&self.robot.save_state()?);
        let mut m = Vec::new();
        self.medium.save_state(&mut m, timers);
        w.put_bytes(&m);
        Ok(w)
    }

    /// Restores [`save_state`](Self::save_state)'s bytes into a simulation built from the
    /// same scene.
    pub fn restore_state(&mut self, b: &[u8]) -> Result<()> {
        use crate::binio::Reader;
        let bad = |what: &str| Error::input(format!("checkpoint: simulation state: {what}"));
        let mut r = Reader::new(b);
        let t = || bad("truncated");
        let steps = r.u64().ok_or_else(t)?;
        let next_control_step = r.u64().ok_or_else(t)?;
        let control_every = r.u64().ok_or_else(t)?;
        if control_every != self.control_every {
            return Err(bad(&format!(
                "control every {control_every} steps, the scene's controller every {}",
                self.control_every
            )));
        }
        let n = r.count(8 * 8 + 1).ok_or_else(t)?;
        if n != self.servos.len() {
            return Err(bad(&format!(
                "{n} joints, the scene's robot has {}",
                self.servos.len()
            )));
        }
        let mut rows = Vec::with_capacity(n);
        for _ in 0..n {
            let mut a = [0.0; 7];
            for x in a.iter_mut() {
                *x = r.f64().ok_or_else(t)?;
            }
            let has = r.u8().ok_or_else(t)?;
            let sp = r.f64().ok_or_else(t)?;
            let sp = match has {
                0 => None,
                1 => Some(sp),
                _ => return Err(bad("set point flag not 0 or 1")),
            };
            rows.push((a, sp));
        }
        let mut prof = [0.0; 4];
        for x in prof.iter_mut() {
            *x = r.f64().ok_or_else(t)?;
        }
        let robot = r.bytes().ok_or_else(t)?;
        let medium = r.bytes().ok_or_else(t)?;
        if r.left() != 0 {
            return Err(bad("trailing bytes"));
        }
        self.robot.restore_state(robot)?;
        let mut mr = Reader::new(medium);
        self.medium.restore_state(&mut mr)?;
        if mr.left() != 0 {
            return Err(bad("trailing bytes after the medium's state"));
        }
        self.steps = steps;
        self.next_control_step = next_control_step;
        let st = &mut self.state;
        for (k, (a, sp)) in rows.into_iter().enumerate() {
            st.targets[k] = JointTarget {
                position: a[0],
                velocity: a[1],
                torque: None,
            };
            st.commands[k] = ServoCommand {
                position: a[2],
                velocity: a[3],
            };
            st.positions[k] = a[4];
            st.velocities[k] = a[5];
            st.torques[k] = a[6];
            self.servos[k].set_set_point(sp);
        }
        let [control, medium_wrenches, robot_s, medium_advance] = prof;
        self.profile = StageSeconds {
            control,
            medium_wrenches,
            robot: robot_s,
            medium_advance,
        };
        self.robot.read_link_states(&mut self.links);
        Ok(())
    }

    /// Advances by one dt.
    pub fn step(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let time = self.time();
        let st = &mut self.state;
        self.robot.read_joint_positions(&mut st.positions);
        self.robot.read_joint_velocities(&mut st.velocities);

        if self.steps >= self.next_control_step {
            let com = self.com();
            let v = self.momentum() / self.total_mass();
            let heading = self.heading();
            let st = &mut self.state;
            let input = ControlInput {
                com: [com.x, com.y, com.z],
                com_velocity: [v.x, v.y, v.z],
                link_wrenches: &self.wrenches,
                heading,
                time,
                positions: &st.positions,
                velocities: &st.velocities,
                torques: &st.torques,
            };
            self.controller.targets(&input, &mut st.targets)?;
            check_targets(&st.targets, time)?;
            self.next_control_step += self.control_every;
        }
        let st = &mut self.state;

        for k in 0..self.servos.len() {
            let t = st.targets[k];
            let servo = &mut self.servos[k];
            let (angle, velocity) = (st.positions[k], st.velocities[k]);
            if let Some(tau) = t.torque {
                // A torque target: the position loop is bypassed (its set point follows the
                // joint), the torque–speed limit still applies, applied explicitly.
                servo.command(angle, 0.0, self.dt);
                st.commands[k] = ServoCommand {
                    position: angle,
                    velocity: 0.0,
                };
                let limit = servo.params.torque_limit(tau, velocity);
                st.torques[k] = tau.clamp(-limit, limit);
                self.motor_cmds[k] = MotorCommand::default();
                self.explicit[k] = true;
                continue;
            }
            self.explicit[k] = self.servo_every[k].is_some();
            match self.servo_every[k] {
                None => {
                    // Continuous: rapier's implicit motor, its P set point moved so that the
                    // P term at the start of the step is kp·e, its max force the curve's limit.
                    let cmd = servo.command(t.position, t.velocity, self.dt);
                    let out = servo.evaluate(&cmd, angle, velocity);
                    st.commands[k] = cmd;
                    st.torques[k] = out.torque;
                    let p = servo.params;
                    self.motor_cmds[k] = MotorCommand {
                        target_position: angle + out.error,
                        target_velocity: cmd.velocity,
                        kp: p.kp,
                        kd: p.kd,
                        max_effort: out.limit,
                    };
                }
                Some(every) => {
                    // Digital: evaluate at the servo's ticks, hold the torque in between.
                    if self.steps.is_multiple_of(every) {
                        let cmd = servo.command(t.position, t.velocity, every as f64 * self.dt);
                        st.commands[k] = cmd;
                        st.torques[k] = servo.evaluate(&cmd, angle, velocity).torque;
                    }
                    self.motor_cmds[k] = MotorCommand::default();
                }
            }
        }
        self.robot.set_motors(&self.motor_cmds);
        let t1 = Instant::now();

        self.wrenches.fill(Wrench::ZERO);
        self.medium.link_wrenches(
            time,
            &self.links,
            self.robot.link_shapes(),
            &mut self.wrenches,
        )?;
        if let Some((link, f)) = self.probe {
            if let Some(w) = self.wrenches.get_mut(link) {
                w.force += f;
            }
        }
        let t2 = Instant::now();
        self.applied.clone_from(&self.wrenches);
        self.add_joint_torques();
        self.robot.apply_wrenches(&self.applied);
        self.robot.step();
        let t3 = Instant::now();
        self.medium.advance(self.dt)?;
        let t4 = Instant::now();
        let p = &mut self.profile;
        p.control += (t1 - t0).as_secs_f64();
        p.medium_wrenches += (t2 - t1).as_secs_f64();
        p.robot += (t3 - t2).as_secs_f64();
        p.medium_advance += (t4 - t3).as_secs_f64();
        self.steps += 1;
        self.robot.read_link_states(&mut self.links);
        self.check_robot()
    }

    /// Adds the explicit torques (digital servos, torque targets) to `applied` as joint actuation: an equal and
    /// opposite couple about the joint's world axis on child and parent (a prismatic joint:
    /// equal and opposite forces along the axis at the child's centre of mass), so the
    /// robot's total force and moment are unchanged.
    fn add_joint_torques(&mut self) {
        for (k, j) in self.model.joints.iter().enumerate() {
            if !self.explicit[k] {
                continue;
            }
            let tau = self.state.torques[k];
            let (p, c) = (j.parent, j.child);
            let axis = self.links[p].pose.rotation * (j.origin.rotation * j.axis);
            match j.kind {
                JointKind::Revolute | JointKind::Continuous => {
                    self.applied[c].torque += axis * tau;
                    self.applied[p].torque -= axis * tau;
                }
                JointKind::Prismatic => {
                    let f = axis * tau;
                    let lever = self.links[c].com - self.links[p].com;
                    self.applied[c].force += f;
                    self.applied[p].force -= f;
                    self.applied[p].torque -= lever.cross(f);
                }
            }
        }
    }

    /// The robot's state must stay finite, and no joint may turn faster than
    /// [`RUNAWAY_SPEED_FACTOR`] times its servo's no-load speed: a servo cannot drive it there,
    /// so a joint that gets there is a step gone unstable that has not reached infinity yet
    /// (the RFT paper scene at dt 5e-2 s: joint speeds ~1e21 rad/s, every number finite).
    fn check_robot(&self) -> Result<()> {
        for (k, (&w, s)) in self.state.velocities.iter().zip(&self.servos).enumerate() {
            let limit = RUNAWAY_SPEED_FACTOR * s.params.max_speed;
            if limit.is_finite() && w.abs() > limit {
                return Err(Error::run(format!(
                    "unstable: joint '{}' turns at {w:.3e} rad/s at step {} (t = {:.6} s), more \
                     than {RUNAWAY_SPEED_FACTOR}× its servo's no-load speed {} rad/s; reduce \
                     time.dt_s (now {:e} s) or the servo gains",
                    self.model.joints[k].name,
                    self.steps,
                    self.time(),
                    s.params.max_speed,
                    self.dt
                )));
            }
        }
        for (i, l) in self.links.iter().enumerate() {
            if !(l.com.is_finite() && l.linvel.is_finite() && l.angvel.is_finite()) {
                return Err(Error::run(format!(
                    "unstable: link '{}' has a non-finite position or velocity at step {} \
                     (t = {:.6} s); reduce time.dt_s (now {:e} s) or the servo gains",
                    self.model.links[i].name,
                    self.steps,
                    self.time(),
                    self.dt
                )));
            }
        }
        Ok(())
    }
}

/// A joint faster than this many times its servo's no-load speed trips the watchdog.
pub const RUNAWAY_SPEED_FACTOR: f64 = 20.0;

/// Physics steps per controller tick: round(1 / (rate·dt)), at least 1; every step without a
/// rate.
pub fn control_every(rate_hz: Option<f64>, dt: f64) -> u64 {
    match rate_hz {
        Some(hz) => ((1.0 / (hz * dt)).round() as u64).max(1),
        None => 1,
    }
}

fn check_targets(targets: &[JointTarget], time: f64) -> Result<()> {
    for (k, t) in targets.iter().enumerate() {
        if !(t.position.is_finite()
            && t.velocity.is_finite()
            && t.torque.is_none_or(f64::is_finite))
        {
            return Err(Error::run(format!(
                "controller returned a non-finite target for joint {k} at t = {time:.6} s"
            )));
        }
    }
    Ok(())
}
