//! `sandswim._sandswim`: the Python extension module over the sandswim library (re-exported by
//! `pysrc/sandswim/__init__.py`; its types in `_sandswim.pyi`, its guide in docs/python.md).
//!
//! * `Scene`: a scene file or the built-in default, with `--set` overrides
//!   (`LoadedScene`);
//! * `Simulation`: `setup::build` of a scene, stepped by hand; its state as numpy arrays;
//!   targets set from Python or a Python controller object (`PyController`, a
//!   `control::Controller` that calls back into Python at its rate); `run()` to the end with
//!   the summary of `sandswim run` (`run::Tally`, the CLI's own summary code);
//! * `run_scene`: `sandswim run` itself (`run::run_scene`), outputs and all.
//!
//! The GIL is released while the simulation steps (a Python controller takes it back at its
//! ticks) and Ctrl-C is honoured between chunks of steps.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sandswim::control::{ControlInput, Controller, JointTarget};
use sandswim::math::Vector;
use sandswim::run::Tally;
use sandswim::scene::LoadedScene;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

// Named `sandswim.InputError`/`sandswim.RunError`, where users meet them.
create_exception!(
    sandswim,
    InputError,
    PyValueError,
    "Something supplied is invalid (scene key or value, URDF, bed file, targets): the message \
     names the file, the field and what would be valid."
);
create_exception!(
    sandswim,
    RunError,
    pyo3::exceptions::PyRuntimeError,
    "The simulation cannot continue (unstable, a controller failed, ...): the message names \
     the cause, the step and the likely fix."
);

/// sandswim's error as the Python exception of its kind.
fn py_err(e: sandswim::Error) -> PyErr {
    match e {
        sandswim::Error::Input(m) => InputError::new_err(m),
        e @ sandswim::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        sandswim::Error::Run(m) => RunError::new_err(m),
        sandswim::Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
    }
}

/// The names `Scene.load` takes for the built-in default scene (`sandswim run` without a
/// scene argument).
const BUILTIN_DEFAULT: [&str; 2] = ["builtin:default", "default"];

fn load_scene(source: Option<PathBuf>, set: &[String]) -> PyResult<LoadedScene> {
    let loaded = match source {
        None => LoadedScene::builtin_default(set),
        Some(p) if p.to_str().is_some_and(|s| BUILTIN_DEFAULT.contains(&s)) => {
            LoadedScene::builtin_default(set)
        }
        Some(p) => {
            if !p.exists() && p.to_string_lossy().starts_with("builtin:") {
                return Err(InputError::new_err(format!(
                    "scene '{}' is not built in; built-in scenes: {}",
                    p.display(),
                    BUILTIN_DEFAULT.join(", ")
                )));
            }
            LoadedScene::from_file(&p, set)
        }
    };
    loaded.map_err(py_err)
}

/// A parsed, validated scene (a TOML file or the built-in default) with its overrides.
#[pyclass(frozen, module = "sandswim")]
struct Scene {
    inner: LoadedScene,
}

#[pymethods]
impl Scene {
    /// Loads a scene file, or the built-in default scene for None, "default" or
    /// "builtin:default", applying `set` overrides ("key.path=value", as `--set`).
    #[staticmethod]
    #[pyo3(signature = (source = None, set = Vec::new()))]
    fn load(source: Option<PathBuf>, set: Vec<String>) -> PyResult<Scene> {
        Ok(Scene {
            inner: load_scene(source, &set)?,
        })
    }

    /// Parses scene text; `source` names it in messages, relative paths in it resolve against
    /// `base_dir` (the current directory when None).
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>".to_string(), base_dir = None, set = Vec::new()))]
    fn from_str(
        text: &str,
        source: String,
        base_dir: Option<PathBuf>,
        set: Vec<String>,
    ) -> PyResult<Scene> {
        let base = base_dir.or_else(|| Some(PathBuf::from(".")));
        Ok(Scene {
            inner: LoadedScene::from_str(text, &source, base, &set).map_err(py_err)?,
        })
    }

    /// This scene with more overrides applied after its own.
    fn with_overrides(&self, set: Vec<String>) -> PyResult<Scene> {
        Ok(Scene {
            inner: with_overrides(&self.inner, &set)?,
        })
    }

    /// Where the scene came from: its path, or "builtin:default".
    #[getter]
    fn source(&self) -> String {
        self.inner.source.clone()
    }

    /// The scene's `name`, else its file stem (the CLI's default output folder is out/NAME).
    #[getter]
    fn name(&self) -> String {
        self.inner.name()
    }

    /// The scene text as read, before overrides.
    #[getter]
    fn text(&self) -> String {
        self.inner.text.clone()
    }

    /// The overrides applied, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.inner.overrides.clone()
    }

    /// The medium's keyword ("vacuum", "floor", "dem", "rft", "lammps").
    #[getter]
    fn medium(&self) -> &'static str {
        self.inner.scene.medium.kind()
    }

    /// time.duration_s (s).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.scene.time.duration_s
    }

    /// time.dt_s (s); None for "auto" (resolved when the simulation is built: its
    /// summary's time_step says to what).
    #[getter]
    fn dt_s(&self) -> Option<f64> {
        self.inner.scene.time.dt_s.seconds()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(source={:?}, medium={:?}, overrides={:?})",
            self.inner.source,
            self.inner.scene.medium.kind(),
            self.inner.overrides
        )
    }
}

fn with_overrides(s: &LoadedScene, set: &[String]) -> PyResult<LoadedScene> {
    if set.is_empty() {
        return Ok(s.clone());
    }
    let all: Vec<String> = s.overrides.iter().chain(set).cloned().collect();
    LoadedScene::from_str(&s.text, &s.source, s.base_dir.clone(), &all).map_err(py_err)
}

/// `scene` as the first argument of `Simulation(...)` and `run_scene(...)` takes it: a
/// `Scene` (its overrides, then `set`), or a path / built-in name (None: the default).
fn scene_arg(scene: Option<&Bound<'_, PyAny>>, set: &[String]) -> PyResult<LoadedScene> {
    match scene {
        None => load_scene(None, set),
        Some(obj) => {
            if let Ok(s) = obj.cast::<Scene>() {
                return with_overrides(&s.get().inner, set);
            }
            let path: PathBuf = obj.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "scene: give a sandswim.Scene, a path or a built-in name, not {}",
                    obj.get_type()
                ))
            })?;
            load_scene(Some(path), set)
        }
    }
}

fn vec3(v: Vector) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rows of 3 as an (N, 3) float64 array.
fn rows3<'py>(py: Python<'py>, rows: impl Iterator<Item = [f64; 3]>) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.flatten().collect();
    let n = flat.len() / 3;
    Array2::from_shape_vec((n, 3), flat)
        .expect("3 values a row")
        .into_pyarray(py)
}

fn array1<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v.collect())
}

/// Where a Python controller's exception waits for `step` to raise it.
type ErrorSlot = Arc<Mutex<Option<PyErr>>>;

/// A Python object as a `control::Controller`: its `targets(state)` (or the object itself,
/// if it is a plain callable) is called at the controller's rate with the state as a dict of
/// numpy arrays and returns the joint set points.
struct PyController {
    obj: Py<PyAny>,
    rate_hz: Option<f64>,
    joints: usize,
    /// An exception raised by the object, kept for `step` to raise unchanged (the simulation
    /// sees a `sandswim::Error` naming it).
    slot: ErrorSlot,
}

impl PyController {
    fn call(
        &self,
        py: Python<'_>,
        input: &ControlInput<'_>,
        out: &mut [JointTarget],
    ) -> PyResult<()> {
        let state = PyDict::new(py);
        state.set_item("time", input.time)?;
        state.set_item("angles", PyArray1::from_slice(py, input.positions))?;
        state.set_item("velocities", PyArray1::from_slice(py, input.velocities))?;
        state.set_item("torques", PyArray1::from_slice(py, input.torques))?;
        state.set_item("com", PyArray1::from_slice(py, &input.com))?;
        state.set_item(
            "com_velocity",
            PyArray1::from_slice(py, &input.com_velocity),
        )?;
        state.set_item("heading", input.heading)?;
        let w = input.link_wrenches;
        state.set_item("link_forces", rows3(py, w.iter().map(|w| vec3(w.force))))?;
        state.set_item("link_torques", rows3(py, w.iter().map(|w| vec3(w.torque))))?;
        let obj = self.obj.bind(py);
        let result = if obj.hasattr("targets")? {
            obj.call_method1("targets", (state,))?
        } else {
            obj.call1((state,))?
        };
        let (positions, velocities) = if let Ok(d) = result.cast::<PyDict>() {
            let p = d.get_item("positions")?.ok_or_else(|| {
                PyValueError::new_err(
                    "controller: a dict of targets needs 'positions' (and may have \
                     'velocities')",
                )
            })?;
            (p, d.get_item("velocities")?)
        } else {
            (result, None)
        };
        let positions = self.joint_values(&positions, "positions")?;
        let velocities = match velocities {
            Some(v) => self.joint_values(&v, "velocities")?,
            None => vec![0.0; self.joints],
        };
        for (k, t) in out.iter_mut().enumerate() {
            *t = JointTarget {
                position: positions[k],
                velocity: velocities[k],
                torque: None,
            };
        }
        Ok(())
    }

    fn joint_values(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        let a: PyArrayLike1<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
            PyValueError::new_err(format!(
                "controller: {what}: give {} numbers (one per joint): {e}",
                self.joints
            ))
        })?;
        let v = a.as_array().to_vec();
        if v.len() != self.joints {
            return Err(PyValueError::new_err(format!(
                "controller: {} {what} for {} joints",
                v.len(),
                self.joints
            )));
        }
        Ok(v)
    }
}

impl Controller for PyController {
    fn kind(&self) -> &'static str {
        "python"
    }

    fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    fn targets(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut [JointTarget],
    ) -> sandswim::Result<()> {
        Python::attach(|py| self.call(py, input, out)).map_err(|e| {
            let msg = format!("Python controller at t = {} s: {e}", input.time);
            *self.slot.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            sandswim::Error::run(msg)
        })
    }

    fn checkpoint_refusal(&self) -> Option<String> {
        Some("a Python controller's state cannot go into a checkpoint".into())
    }
}

/// What a `Simulation` steps: the library's simulation and the tally of its run.
struct Inner {
    sim: sandswim::sim::Simulation,
    tally: Tally,
}

/// Wall seconds of steps between two looks at Ctrl-C.
const SIGNAL_CHECK_S: f64 = 0.1;

/// A simulation of a scene (see `sandswim.Scene`), stepped by hand or run to its end.
#[pyclass(module = "sandswim")]
struct Simulation {
    /// (a `Mutex` only for `Sync`: `&mut self` methods reach it with `get_mut`, no lock)
    inner: Mutex<Inner>,
    scene: LoadedScene,
    slot: ErrorSlot,
}

impl Simulation {
    fn inner(&mut self) -> &mut Inner {
        self.inner.get_mut().unwrap_or_else(|p| p.into_inner())
    }

    fn read(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Takes up to `n` steps (fewer only on an error), the GIL released, Ctrl-C looked at
    /// every `SIGNAL_CHECK_S`; a Python controller's exception is raised as it was raised.
    fn advance(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        if let Some(e) = self.inner().tally.error() {
            return Err(RunError::new_err(format!(
                "the simulation stopped at an error and cannot go on: {e}"
            )));
        }
        let mut left = n;
        while left > 0 {
            let inner = self.inner();
            let result = py.detach(|| {
                let start = Instant::now();
                while left > 0 {
                    inner.tally.step(&mut inner.sim)?;
                    left -= 1;
                    if start.elapsed().as_secs_f64() > SIGNAL_CHECK_S {
                        break;
                    }
                }
                Ok(())
            });
            if let Err(e) = result {
                let raised = self.slot.lock().unwrap_or_else(|p| p.into_inner()).take();
                return Err(raised.unwrap_or_else(|| py_err(e)));
            }
            py.check_signals()?;
        }
        Ok(())
    }

    fn summary_dict<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner();
        let text = inner.tally.summary_json(&inner.sim).map_err(py_err)?;
        py.import("json")?.call_method1("loads", (text,))
    }
}

#[pymethods]
impl Simulation {
    /// Builds the simulation of `scene` (a `Scene`, a path or a built-in name; None: the
    /// built-in default), with `set` overrides on top. A DEM bed is poured first if it is
    /// not cached yet (minutes).
    #[new]
    #[pyo3(signature = (scene = None, set = Vec::new()))]
    fn new(py: Python<'_>, scene: Option<&Bound<'_, PyAny>>, set: Vec<String>) -> PyResult<Self> {
        let loaded = scene_arg(scene, &set)?;
        if loaded.scene.medium.kind() == "lammps" {
            return Err(InputError::new_err(format!(
                "scene {}: medium.kind = \"lammps\" runs under MPI through the CLI \
                 (mpirun sandswim run); the Python package has the native media",
                loaded.source
            )));
        }
        let inner = py
            .detach(|| {
                let mut setup = sandswim::setup::build(&loaded)?;
                let tally = Tally::new(&loaded, &mut setup);
                Ok(Inner {
                    sim: setup.sim,
                    tally,
                })
            })
            .map_err(py_err)?;
        Ok(Simulation {
            inner: Mutex::new(inner),
            scene: loaded,
            slot: Arc::default(),
        })
    }

    /// Takes `n` steps of dt (the GIL released; a Python controller is called at its rate).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.advance(py, n)
    }

    /// Steps to the scene's end (time.duration_s; nothing if already there) and returns the
    /// run's summary: the keys and values of `sandswim run`'s summary.json.
    fn run<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner();
        let left = inner.tally.total_steps().saturating_sub(inner.sim.steps());
        self.advance(py, left)?;
        self.summary_dict(py)
    }

    /// The summary so far (summary.json's keys; `completed` is true once the run has reached
    /// its end without an error; `error` the error that stopped it).
    fn summary<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.summary_dict(py)
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.read().sim.time()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.read().sim.steps()
    }

    /// The time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.read().sim.dt()
    }

    /// The run's length (s): time.duration_s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.scene.scene.time.duration_s
    }

    /// Steps in the whole run (duration / dt, rounded).
    #[getter]
    fn total_steps(&self) -> u64 {
        self.read().tally.total_steps()
    }

    /// The scene this simulation was built from.
    #[getter]
    fn scene(&self) -> Scene {
        Scene {
            inner: self.scene.clone(),
        }
    }

    /// The medium's keyword.
    #[getter]
    fn medium(&self) -> &'static str {
        self.read().sim.medium().kind()
    }

    /// The moving joints' names, in the order of every per-joint array.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.read()
            .sim
            .model
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// The links' names, in the order of every per-link array (link 0 is the root).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.read()
            .sim
            .model
            .links
            .iter()
            .map(|l| l.name.clone())
            .collect()
    }

    /// The robot's total mass (kg).
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.read().sim.total_mass()
    }

    /// Grains in the medium (0 for continuum media).
    #[getter]
    fn particle_count(&self) -> usize {
        self.read().sim.medium().particle_count()
    }

    /// The robot's centre of mass (m, world frame), shape (3,).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, vec3(self.read().sim.com()).to_vec())
    }

    /// Heading of the robot's body axis in the horizontal plane (rad, from +x toward +y; the
    /// library's `Simulation::heading`).
    #[getter]
    fn heading(&self) -> f64 {
        self.read().sim.heading()
    }

    /// Per joint (joint_names order), float64 arrays of shape (n,): "targets" and
    /// "target_velocities" (the controller's set points, held between its ticks), "angles"
    /// (rad) and "velocities" (rad/s) at the start of the last step, "torques" (N·m, the
    /// servo's torque after its limits in the last step).
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.read();
        let j = g.sim.joints();
        let d = PyDict::new(py);
        d.set_item("targets", array1(py, j.targets.iter().map(|t| t.position)))?;
        d.set_item(
            "target_velocities",
            array1(py, j.targets.iter().map(|t| t.velocity)),
        )?;
        d.set_item("angles", PyArray1::from_slice(py, &j.positions))?;
        d.set_item("velocities", PyArray1::from_slice(py, &j.velocities))?;
        d.set_item("torques", PyArray1::from_slice(py, &j.torques))?;
        Ok(d)
    }

    /// Per link (link_names order), world frame, after the last step: "positions" (N, 3) the
    /// centre of mass, which is the origin of the link's body frame; "quaternions" (N, 4) the
    /// body frame's orientation as (x, y, z, w); "linear_velocities" and "angular_velocities"
    /// (N, 3); "forces" and "torques" (N, 3) the medium's wrench on each link in the last
    /// step (N and N·m, torque about the centre of mass; zero before the first step).
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.read();
        let l = g.sim.links();
        let w = g.sim.medium_wrenches();
        let d = PyDict::new(py);
        d.set_item("positions", rows3(py, l.iter().map(|l| vec3(l.com))))?;
        let q: Vec<f64> = l
            .iter()
            .flat_map(|l| {
                let r = l.pose.rotation;
                [r.x, r.y, r.z, r.w]
            })
            .collect();
        let q = Array2::from_shape_vec((l.len(), 4), q).expect("4 values a row");
        d.set_item("quaternions", q.into_pyarray(py))?;
        d.set_item(
            "linear_velocities",
            rows3(py, l.iter().map(|l| vec3(l.linvel))),
        )?;
        d.set_item(
            "angular_velocities",
            rows3(py, l.iter().map(|l| vec3(l.angvel))),
        )?;
        d.set_item("forces", rows3(py, w.iter().map(|w| vec3(w.force))))?;
        d.set_item("torques", rows3(py, w.iter().map(|w| vec3(w.torque))))?;
        Ok(d)
    }

    /// The grains of a DEM medium, in id order (the same at every step): "positions" (N, 3)
    /// (m), "velocities" (N, 3) (m/s, at the simulation's time), "radii" (N,) (m). None for
    /// media without grains.
    fn grains<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(gr) = self.read().sim.medium().grains() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("positions", rows3(py, gr.positions.into_iter().map(vec3)))?;
        d.set_item("velocities", rows3(py, gr.velocities.into_iter().map(vec3)))?;
        d.set_item("radii", PyArray1::from_vec(py, gr.radii))?;
        Ok(Some(d))
    }

    /// Sets every joint's set point (rad, joint_names order) and optionally its feed-forward
    /// velocity (rad/s), held until the next call. Replaces the controller: from here on the
    /// caller drives the joints.
    #[pyo3(signature = (positions, velocities = None))]
    fn set_targets(
        &mut self,
        positions: PyArrayLike1<'_, f64, AllowTypeChange>,
        velocities: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
    ) -> PyResult<()> {
        let p = positions.as_array();
        let v = velocities.as_ref().map(|v| v.as_array());
        if let Some(v) = &v {
            if v.len() != p.len() {
                return Err(InputError::new_err(format!(
                    "set_targets: {} positions but {} velocities",
                    p.len(),
                    v.len()
                )));
            }
        }
        let targets: Vec<JointTarget> = (0..p.len())
            .map(|k| JointTarget {
                position: p[k],
                velocity: v.as_ref().map_or(0.0, |v| v[k]),
                torque: None,
            })
            .collect();
        self.inner().sim.set_targets(&targets).map_err(py_err)
    }

    /// Drives the joints with `controller`: its `targets(state)` method (or the object itself
    /// if it is a plain callable) is called at `rate_hz` (default: its `rate_hz` attribute
    /// if it has one, else every step), first at the next step. `state` is a dict: "time"
    /// (s), "angles", "velocities", "torques" (per joint), "com", "com_velocity" (3,),
    /// "heading" (rad), "link_forces", "link_torques" (N, 3: the medium's last wrenches). It
    /// returns one set point per joint (rad), or a dict with "positions" and optionally
    /// "velocities". An exception it raises comes out of `step`/`run` unchanged and stops
    /// the simulation.
    #[pyo3(signature = (controller, rate_hz = None))]
    fn set_controller(
        &mut self,
        controller: Bound<'_, PyAny>,
        rate_hz: Option<f64>,
    ) -> PyResult<()> {
        if !controller.hasattr("targets")? && !controller.is_callable() {
            return Err(PyTypeError::new_err(
                "set_controller: give an object with a targets(state) method, or a callable",
            ));
        }
        let rate_hz = match rate_hz {
            Some(r) => Some(r),
            None if controller.hasattr("rate_hz")? => controller.getattr("rate_hz")?.extract()?,
            None => None,
        };
        if let Some(r) = rate_hz {
            if !(r > 0.0 && r.is_finite()) {
                return Err(InputError::new_err(format!(
                    "set_controller: rate_hz = {r}: give a positive number of Hz (or None: \
                     every step)"
                )));
            }
        }
        let slot = self.slot.clone();
        let inner = self.inner();
        let joints = inner.sim.model.joints.len();
        inner.sim.set_controller(Box::new(PyController {
            obj: controller.unbind(),
            rate_hz,
            joints,
            slot,
        }));
        Ok(())
    }

    fn __repr__(&self) -> String {
        let g = self.read();
        format!(
            "Simulation(scene={:?}, medium={:?}, time={} s of {} s, steps={})",
            self.scene.source,
            g.sim.medium().kind(),
            g.sim.time(),
            self.scene.scene.time.duration_s,
            g.sim.steps()
        )
    }
}

/// `sandswim run`: runs `scene` (as `Simulation` takes it) to its end, writing the CLI's
/// outputs into `out` (default out/NAME: summary.json, timeseries.csv, plots, ...), and
/// returns the summary as a dict. A run that fails raises after writing its summary. Ctrl-C
/// stops the run at the next step, as in the CLI.
#[pyfunction]
#[pyo3(signature = (scene = None, set = Vec::new(), out = None))]
fn run_scene<'py>(
    py: Python<'py>,
    scene: Option<&Bound<'_, PyAny>>,
    set: Vec<String>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let loaded = scene_arg(scene, &set)?;
    if loaded.scene.medium.kind() == "lammps" {
        return Err(InputError::new_err(format!(
            "scene {}: medium.kind = \"lammps\" runs under MPI through the CLI",
            loaded.source
        )));
    }
    let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(loaded.name()));
    let flag = Arc::new(AtomicBool::new(false));
    let opts = sandswim::run::RunOptions {
        progress: false,
        interrupt: Some(flag.clone()),
        checkpoint_every_s: None,
    };
    // The run on its own thread, this one looking at Ctrl-C meanwhile (a signal reaches
    // Python only on the main thread, while it holds the GIL).
    let mut interrupted = None;
    let result = std::thread::scope(|s| {
        let run = s.spawn(|| sandswim::run::run_scene(&loaded, &out_dir, &opts));
        while !run.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(50)));
            if interrupted.is_none() {
                if let Err(e) = py.check_signals() {
                    flag.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
        }
        run.join()
    });
    let summary = match result {
        Ok(r) => r,
        Err(_) => {
            return Err(RunError::new_err(
                "the run panicked (a bug: please report it)",
            ))
        }
    };
    if let Some(e) = interrupted {
        return Err(e);
    }
    let summary = summary.map_err(py_err)?;
    let text = serde_json::to_string(&summary).map_err(|e| RunError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The extension module.
#[pymodule]
fn _sandswim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scene>()?;
    m.add_class::<Simulation>()?;
    m.add_function(wrap_pyfunction!(run_scene, m)?)?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BUILTIN_SCENES", BUILTIN_DEFAULT.to_vec())?;
    Ok(())
}
