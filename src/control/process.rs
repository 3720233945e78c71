//! An external controller process speaking JSON lines on its stdin/stdout (protocol 1,
//! docs/controllers.md "External controllers").
//!
//! The process is started when the simulation is built (a program that cannot be started is a
//! scene error); the handshake (`hello` → `ready`) happens at the first control tick, so every
//! failure of the process itself happens inside the run and leaves the run's outputs
//! (`completed: false`, the error in summary.json). Each tick sends one `state` line and waits
//! up to `timeout_s` for the `targets` line of that tick; a reader thread forwards the process's
//! stdout lines over a channel so the wait can time out. The process's stderr goes to the log
//! file given at construction (the runner passes `OUT/controller.log`), else to sandswim's own.
//! The child is killed when the controller is dropped.

use super::{ControlInput, Controller, JointTarget};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Protocol version sent in `hello`.
pub const PROTOCOL: u32 = 1;

/// Characters of an offending line quoted in an error.
const QUOTE_CHARS: usize = 200;

/// One joint as described in `hello`.
#[derive(Clone, Debug, Serialize)]
pub struct JointInfo {
    pub name: String,
    /// "revolute", "continuous" or "prismatic".
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Position limits (rad or m); null for continuous joints.
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    /// Effort limit (N·m or N).
    pub effort: f64,
    /// Speed limit (rad/s or m/s).
    pub velocity: f64,
}

/// The `hello` message.
#[derive(Clone, Debug, Serialize)]
pub struct Hello {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub protocol: u32,
    pub robot: String,
    pub joints: Vec<JointInfo>,
    /// Control rate (Hz): ticks per simulated second.
    pub rate_hz: f64,
    /// Physics time step (s).
    pub dt_s: f64,
}

/// How to start and talk to the process.
#[derive(Clone, Debug)]
pub struct ProcessSpec {
    /// Program and arguments.
    pub command: Vec<String>,
    /// Working directory (the scene's directory); a relative program path with a `/` resolves
    /// against it.
    pub cwd: Option<PathBuf>,
    /// Control rate (Hz), `None` = every physics step.
    pub rate_hz: Option<f64>,
    /// Wait per reply.
    pub timeout: Duration,
    /// Targets from tick K apply at tick K + latency_ticks.
    pub latency_ticks: usize,
    /// Where the process's stderr goes (`None`: inherited).
    pub log: Option<PathBuf>,
    /// Send each link's medium wrench in every state message.
    pub link_wrenches: bool,
}

/// A message from the process.
#[derive(Deserialize)]
struct Reply {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    tick: Option<u64>,
    #[serde(default)]
    position_rad: Option<Vec<f64>>,
    #[serde(default)]
    velocity_rad_s: Option<Vec<f64>>,
    #[serde(default)]
    torque_n_m: Option<Vec<f64>>,
    #[serde(default)]
    message: Option<String>,
}

#[derive(Serialize)]
struct StateMsg<'a> {
    #[serde(rename = "type")]
    kind: &'static str,
    tick: u64,
    time_s: f64,
    joints: StateJoints<'a>,
    com_m: [f64; 3],
    com_velocity_m_s: [f64; 3],
    heading_rad: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    link_wrenches: Option<LinkWrenches>,
}

/// Per link (model order), world frame: the medium's force (N) and torque about the link's
/// centre of mass (N·m) in the last step.
#[derive(Serialize)]
struct LinkWrenches {
    force_n: Vec<[f64; 3]>,
    torque_n_m: Vec<[f64; 3]>,
}

#[derive(Serialize)]
struct StateJoints<'a> {
    angle_rad: &'a [f64],
    velocity_rad_s: &'a [f64],
    torque_n_m: &'a [f64],
}

/// The controller.
pub struct ProcessController {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<std::io::Result<String>>,
    /// The command as typed, for messages.
    name: String,
    log: Option<PathBuf>,
    hello: Hello,
    rate_hz: Option<f64>,
    timeout: Duration,
    latency: usize,
    link_wrenches: bool,
    started: bool,
    finished: bool,
    tick: u64,
    queue: VecDeque<Vec<JointTarget>>,
    /// Targets before the first delayed ones arrive: the start angles, at rest.
    initial: Vec<JointTarget>,
}

/// The first `QUOTE_CHARS` characters of a line, in backticks, control characters escaped.
fn quote(line: &str) -> String {
    let mut q = String::from("`");
    for c in line.chars().take(QUOTE_CHARS) {
        if c.is_control() {
            q.extend(c.escape_default());
        } else {
            q.push(c);
        }
    }
    if line.chars().count() > QUOTE_CHARS {
        q.push('…');
    }
    q.push('`');
    q
}

impl ProcessController {
    /// Starts the process (the handshake waits for the first tick).
    pub fn spawn(spec: &ProcessSpec, hello: Hello) -> Result<Self> {
        let name = spec.command.join(" ");
        let mut program = PathBuf::from(&spec.command[0]);
        if let Some(dir) = &spec.cwd {
            if program.is_relative() && spec.command[0].contains('/') {
                program = dir.join(program);
            }
        }
        let mut cmd = Command::new(&program);
        cmd.args(&spec.command[1..])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped());
        if let Some(dir) = &spec.cwd {
            cmd.current_dir(dir);
        }
        match &spec.log {
            Some(path) => {
                let f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
                cmd.stderr(Stdio::from(f));
            }
            None => {
                cmd.stderr(Stdio::inherit());
            }
        }
        let mut child = cmd.spawn().map_err(|e| {
            Error::input(format!(
                "controller.command: cannot start `{name}` ({}{}): {e}",
                program.display(),
                spec.cwd
                    .as_ref()
                    .map(|d| format!(" in {}", d.display()))
                    .unwrap_or_default()
            ))
        })?;
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let end = line.is_err();
                if tx.send(line).is_err() || end {
                    break;
                }
            }
        });
        Ok(ProcessController {
            child,
            stdin,
            lines: rx,
            name,
            log: spec.log.clone(),
            hello,
            rate_hz: spec.rate_hz,
            timeout: spec.timeout,
            latency: spec.latency_ticks,
            link_wrenches: spec.link_wrenches,
            started: false,
            finished: false,
            tick: 0,
            queue: VecDeque::new(),
            initial: Vec::new(),
        })
    }

    fn fail(&self, time: f64, what: &str, line: Option<&str>) -> Error {
        let mut msg = format!(
            "controller process `{}` at tick {} (t = {time:.6} s): {what}",
            self.name, self.tick
        );
        if let Some(l) = line {
            msg.push_str("; line: ");
            msg.push_str(&quote(l));
        }
        if let Some(log) = &self.log {
            msg.push_str(&format!("; its stderr is in {}", log.display()));
        }
        Error::run(msg)
    }

    /// The exit status once the process has exited (waiting up to 1 s), as text.
    fn exit_status(&mut self) -> String {
        let until = Instant::now() + Duration::from_secs(1);
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return format!("it exited with {s}"),
                Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(5)),
                Ok(None) => return "it closed its stdout".into(),
                Err(e) => return format!("its status is unknown: {e}"),
            }
        }
    }

    fn send(&mut self, time: f64, line: &str) -> Result<()> {
        let ok = match self.stdin.as_mut() {
            Some(w) => w
                .write_all(line.as_bytes())
                .and_then(|_| w.write_all(b"\n"))
                .and_then(|_| w.flush())
                .is_ok(),
            None => false,
        };
        if ok {
            return Ok(());
        }
        let status = self.exit_status();
        Err(self.fail(
            time,
            &format!("cannot write to the process: {status}"),
            None,
        ))
    }

    /// The next non-blank line, within the timeout.
    fn receive(&mut self, time: f64, expecting: &str) -> Result<String> {
        let deadline = Instant::now() + self.timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(Ok(line)) if line.trim().is_empty() => continue,
                Ok(Ok(line)) => return Ok(line),
                Ok(Err(e)) => {
                    return Err(self.fail(time, &format!("reading its stdout failed: {e}"), None))
                }
                Err(RecvTimeoutError::Timeout) => {
                    return Err(self.fail(
                        time,
                        &format!(
                            "no {expecting} within timeout_s = {} s",
                            self.timeout.as_secs_f64()
                        ),
                        None,
                    ))
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.exit_status();
                    return Err(self.fail(
                        time,
                        &format!("{status} before sending {expecting}"),
                        None,
                    ));
                }
            }
        }
    }

    fn parse(&self, time: f64, line: &str) -> Result<Reply> {
        let r: Reply = serde_json::from_str(line).map_err(|e| {
            let nonfinite = ["NaN", "Infinity"].iter().any(|w| line.contains(w));
            let what = if nonfinite {
                "non-finite number (NaN or Infinity) in the message; JSON numbers must be finite"
                    .to_string()
            } else {
                format!("malformed line (not a JSON message: {e})")
            };
            self.fail(time, &what, Some(line))
        })?;
        if r.kind == "error" {
            let m = r.message.as_deref().unwrap_or("(no message)");
            return Err(self.fail(
                time,
                &format!("the controller reported an error: {m}"),
                Some(line),
            ));
        }
        Ok(r)
    }

    fn handshake(&mut self, time: f64) -> Result<()> {
        let hello = serde_json::to_string(&self.hello).map_err(|e| Error::run(e.to_string()))?;
        self.send(time, &hello)?;
        let line = self.receive(time, "\"ready\" reply to hello")?;
        let r = self.parse(time, &line)?;
        if r.kind != "ready" {
            return Err(self.fail(
                time,
                &format!("expected {{\"type\":\"ready\"}}, got type {:?}", r.kind),
                Some(&line),
            ));
        }
        Ok(())
    }

    /// Checks a targets reply and turns it into joint targets.
    fn targets_of(&self, time: f64, line: &str, angles: &[f64]) -> Result<Vec<JointTarget>> {
        let r = self.parse(time, line)?;
        let bad = |what: String| Err(self.fail(time, &what, Some(line)));
        if r.kind != "targets" {
            return bad(format!(
                "expected a \"targets\" message, got type {:?}",
                r.kind
            ));
        }
        match r.tick {
            Some(k) if k == self.tick => {}
            Some(k) => return bad(format!("targets for tick {k}, expected tick {}", self.tick)),
            None => return bad("targets without \"tick\"".into()),
        }
        let n = self.hello.joints.len();
        if let Some(tau) = r.torque_n_m {
            if r.position_rad.is_some() || r.velocity_rad_s.is_some() {
                return bad(
                    "targets with both \"torque_n_m\" and position/velocity: give \
                            position_rad (and optionally velocity_rad_s), or torque_n_m"
                        .into(),
                );
            }
            if tau.len() != n {
                return bad(format!(
                    "torque_n_m has {} values for {n} joints",
                    tau.len()
                ));
            }
            if let Some(k) = tau.iter().position(|t| !t.is_finite()) {
                return bad(format!(
                    "non-finite torque for joint {} ({})",
                    self.hello.joints[k].name, tau[k]
                ));
            }
            return Ok(tau
                .into_iter()
                .zip(angles)
                .map(|(t, &position)| JointTarget {
                    position,
                    velocity: 0.0,
                    torque: Some(t),
                })
                .collect());
        }
        let Some(pos) = r.position_rad else {
            return bad("targets without \"position_rad\" (or \"torque_n_m\")".into());
        };
        if pos.len() != n {
            return bad(format!(
                "position_rad has {} values for {n} joints",
                pos.len()
            ));
        }
        let vel = r.velocity_rad_s.unwrap_or_else(|| vec![0.0; n]);
        if vel.len() != n {
            return bad(format!(
                "velocity_rad_s has {} values for {n} joints",
                vel.len()
            ));
        }
        for (k, j) in self.hello.joints.iter().enumerate() {
            if !pos[k].is_finite() || !vel[k].is_finite() {
                return bad(format!(
                    "non-finite target for joint {} ({}, {})",
                    j.name, pos[k], vel[k]
                ));
            }
            if let (Some(lo), Some(hi)) = (j.lower, j.upper) {
                if pos[k] < lo || pos[k] > hi {
                    return bad(format!(
                        "target {} = {} is outside the joint's limits [{lo}, {hi}]",
                        j.name, pos[k]
                    ));
                }
            }
        }
        Ok(pos
            .into_iter()
            .zip(vel)
            .map(|(position, velocity)| JointTarget {
                position,
                velocity,
                torque: None,
            })
            .collect())
    }
}

impl Controller for ProcessController {
    fn kind(&self) -> &'static str {
        "process"
    }

    fn checkpoint_refusal(&self) -> Option<String> {
        Some(
            "an external controller process (controller.kind = \"process\") cannot be \
             checkpointed: its internal state lives in another program"
                .into(),
        )
    }

    fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    fn targets(&mut self, input: &ControlInput<'_>, out: &mut [JointTarget]) -> Result<()> {
        let time = input.time;
        if !self.started {
            self.started = true;
            self.initial = input
                .positions
                .iter()
                .map(|&position| JointTarget {
                    position,
                    velocity: 0.0,
                    torque: None,
                })
                .collect();
            self.handshake(time)?;
        }
        let msg = StateMsg {
            kind: "state",
            tick: self.tick,
            time_s: time,
            joints: StateJoints {
                angle_rad: input.positions,
                velocity_rad_s: input.velocities,
                torque_n_m: input.torques,
            },
            com_m: input.com,
            com_velocity_m_s: input.com_velocity,
            heading_rad: input.heading,
            link_wrenches: self.link_wrenches.then(|| LinkWrenches {
                force_n: input
                    .link_wrenches
                    .iter()
                    .map(|w| w.force.to_array())
                    .collect(),
                torque_n_m: input
                    .link_wrenches
                    .iter()
                    .map(|w| w.torque.to_array())
                    .collect(),
            }),
        };
        let line = serde_json::to_string(&msg).map_err(|e| Error::run(e.to_string()))?;
        self.send(time, &line)?;
        let reply = self.receive(time, &format!("targets for tick {}", self.tick))?;
        let t = self.targets_of(time, &reply, input.positions)?;
        self.queue.push_back(t);
        let apply = if self.queue.len() > self.latency {
            self.queue.pop_front()
        } else {
            None
        };
        out.copy_from_slice(apply.as_deref().unwrap_or(&self.initial));
        self.tick += 1;
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        if self.started {
            if let Some(mut w) = self.stdin.take() {
                let _ = w.write_all(b"{\"type\":\"bye\"}\n").and_then(|_| w.flush());
            }
        }
        self.stdin = None;
        // Give it the timeout to exit on its own; Drop kills it otherwise.
        let until = Instant::now() + self.timeout;
        while Instant::now() < until {
            if let Ok(Some(_)) = self.child.try_wait() {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(())
    }
}

impl Drop for ProcessController {
    fn drop(&mut self) {
        self.stdin = None;
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_truncated_in_errors() {
        let q = quote(&"x".repeat(1000));
        assert!(q.chars().count() < QUOTE_CHARS + 5, "{q}");
        assert!(q.ends_with("…`"));
        assert_eq!(quote("a\tb"), "`a\\tb`");
    }
}
