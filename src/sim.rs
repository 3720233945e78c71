//! One `Simulation`: robot, servos, controller and medium, advanced one dt at a time.
//!
//! The stages of `step`, in order (design.md, "Data flow of one step"):
//! 1. read the joint state; 2. tick the controller if due (targets held between ticks);
//! 3. servos turn targets into motor commands (rate limit, PD gains, torque limit);
//! 4. the medium computes one wrench per link from the links' state at t;
//! 5. wrenches replace last step's external forces, rapier steps the multibody;
//! 6. the medium advances its own state; 7. the watchdog checks the robot's state.

use crate::control::{ControlInput, Controller, JointTarget};
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::{LinkState, Medium, Wrench};
use crate::robot::{MotorCommand, RobotBody, RobotModel, Servo, ServoCommand};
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
    /// An extra force on one link (tests and probes).
    probe: Option<(usize, Vector)>,
    /// Wall seconds per stage of `step`, for the run's profile.
    profile: StageSeconds,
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
    /// Servo torque the PD law asked for, after clamping (N·m).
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
        let mut sim = Simulation {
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
    pub fn link_shapes(&self) -> &[crate::medium::LinkShapes] {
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

    /// Heading of the root link's x axis in the horizontal plane (rad).
    pub fn heading(&self) -> f64 {
        let x = self.links[0].pose.rotation * Vector::X;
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
            let heading = self.heading();
            let st = &mut self.state;
            let input = ControlInput {
                com: [com.x, com.y, com.z],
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
            let cmd = servo.command(t.position, t.velocity, self.dt);
            st.commands[k] = cmd;
            let angle = st.positions[k];
            st.torques[k] = servo.pd_torque(&cmd, angle, st.velocities[k]);
            let p = servo.params;
            self.motor_cmds[k] = MotorCommand {
                target_position: servo.p_set_point(cmd.position, angle),
                target_velocity: cmd.velocity,
                kp: p.kp,
                kd: p.kd,
                max_effort: p.max_torque,
            };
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
        self.robot.apply_wrenches(&self.wrenches);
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

    /// The robot's state must stay finite.
    fn check_robot(&self) -> Result<()> {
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
        if !(t.position.is_finite() && t.velocity.is_finite()) {
            return Err(Error::run(format!(
                "controller returned a non-finite target for joint {k} at t = {time:.6} s"
            )));
        }
    }
    Ok(())
}
