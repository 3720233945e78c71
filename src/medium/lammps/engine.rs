//! The LAMMPS medium: LAMMPS owns the grains (spread over the MPI ranks by its domain
//! decomposition) and integrates them with the paper's law (`pair granular`, mapped exactly as
//! in the peers' `contact.lmp`); sandswim's coupling (`medium::grains::Coupler`, the native
//! DEM's code) puts the robot's forces on each rank's own grains through `fix external`.
//!
//! Sequencing (velocity Verlet, the native DEM's order, `dem::medium`): the simulation calls
//! `link_wrenches(t_n)`, steps the robot, then `advance`. Here `link_wrenches(t_n)` runs the
//! LAMMPS step that *ends* at t_n (`run 1 pre no post no`: half kick with F_{n−1}, drift to
//! x_n, grain forces at x_n, then our callback at `post_force` couples the robot at t_n to the
//! grains at x_n with their half-step velocities, then the second half kick with F_n); the
//! very first call is `run 0` (forces at x_0 and the callback, no motion). `advance` only
//! counts. So each body force acts on the grains for one dt, as natively, and the grains see
//! exactly what the native DEM's grains see.
//!
//! Under MPI every rank advances the same robot (the link wrenches are summed over the ranks
//! with the same bits everywhere, `parallel::sum`), each rank couples its own atoms, and the
//! tunnelling watch is decided collectively so that every rank stops at the same step.

use super::ffi;
use super::view::{Candidate, LammpsForce, LocalGrains};
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::dem::watchdog;
use crate::medium::grains::{
    overlapping_particles, ContactParams, Coupler, CouplingStats, Grain, PairParams,
    RollingResistance, TangentialHistory,
};
use crate::medium::Medium;
use crate::parallel;
use crate::step::{LinkShapes, LinkState, Wrench};
use std::ffi::{CStr, CString};
use std::os::raw::{c_int, c_void};
use std::time::Instant;

/// What the grains are: the bed as read and its box, and the copies LAMMPS makes of it.
pub struct LammpsBed {
    pub states: Vec<crate::medium::dem::ParticleState>,
    /// Box size (m) of the bed as read; x, y periodic or walled, floor at z = 0.
    pub size: [f64; 3],
    pub periodic: [bool; 2],
    /// Copies in x and y (`replicate`; 1 along a walled side).
    pub copies: [usize; 2],
}

impl LammpsBed {
    /// The replicated box's x and y lengths.
    pub fn replicated_size(&self, axis: usize) -> f64 {
        self.size[axis] * self.copies[axis] as f64
    }

    /// The grains after replication.
    pub fn replicated_count(&self) -> usize {
        self.states.len() * self.copies[0] * self.copies[1]
    }
}

/// Everything the `fix external` callback needs; boxed so that its address stays put.
struct CallbackCtx {
    handle: *mut c_void,
    links: Vec<LinkState>,
    shapes: Vec<LinkShapes>,
    law: PairParams,
    coupler: Coupler<LammpsForce>,
    /// This rank's share of the link wrenches of the last call.
    out: Vec<Wrench>,
    stats: CouplingStats,
    period: [Option<f64>; 2],
    r_max: f64,
    dt: f64,
    called: bool,
    coupling_s: f64,
}

/// The LAMMPS medium (see the module docs).
pub struct LammpsMedium {
    ctx: Box<CallbackCtx>,
    params: ContactParams,
    /// The tangential spring, when the scene asks for it (recorded in the summary).
    history: Option<TangentialHistory>,
    /// Rolling resistance, when the scene asks for it (recorded in the summary).
    rolling: Option<RollingResistance>,
    first: bool,
    natoms: usize,
    max_tunnel_fraction: f64,
    lammps_s: f64,
    steps_here: u64,
    buf: Vec<f64>,
}

// SAFETY: the LAMMPS handle is used only from the thread that owns the medium.
unsafe impl Send for LammpsMedium {}

fn cstring(s: &str) -> CString {
    CString::new(s).expect("LAMMPS commands have no NUL bytes")
}

impl CallbackCtx {
    fn command(&mut self, cmd: &str) -> Result<()> {
        let c = cstring(cmd);
        // SAFETY: a live handle and a NUL-terminated command.
        unsafe { ffi::lammps_command(self.handle, c.as_ptr()) };
        check_error(self.handle, cmd)
    }
}

fn check_error(handle: *mut c_void, cmd: &str) -> Result<()> {
    // SAFETY: a live handle; the buffer is large enough for the length given.
    unsafe {
        if ffi::lammps_has_error(handle) == 0 {
            return Ok(());
        }
        let mut buf = vec![0u8; 2048];
        ffi::lammps_get_last_error_message(handle, buf.as_mut_ptr().cast(), buf.len() as c_int);
        let msg = CStr::from_bytes_until_nul(&buf)
            .map(|m| m.to_string_lossy().trim().to_string())
            .unwrap_or_default();
        Err(Error::run(format!("LAMMPS refused `{cmd}`: {msg}")))
    }
}

/// LAMMPS's `tagint`/`bigint` sizes this module was written for (`LAMMPS_SMALLBIG`).
fn check_integer_sizes(handle: *mut c_void) -> Result<()> {
    let get = |k: &str| {
        let c = cstring(k);
        // SAFETY: a live handle, a NUL-terminated keyword.
        unsafe { ffi::lammps_extract_setting(handle, c.as_ptr()) }
    };
    let (tag, big) = (get("tagint"), get("bigint"));
    if (tag, big) != (4, 8) {
        return Err(Error::run(format!(
            "this liblammps uses {tag}-byte atom ids and {big}-byte step counts; sandswim's \
             LAMMPS medium is written for a LAMMPS_SMALLBIG build (4 and 8), as Debian's"
        )));
    }
    Ok(())
}

impl LammpsMedium {
    /// LAMMPS set up with `bed` (replicated by LAMMPS), minus the grains that overlap the robot
    /// (`links` with their `shapes`, each rank removing its own), the law `params` (µ_bp for
    /// the coupling) with the tangential spring if `history`, gravity (m/s², along −z), step
    /// `dt` and a neighbour skin of `skin` grain diameters.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        bed: &LammpsBed,
        params: ContactParams,
        history: Option<TangentialHistory>,
        rolling: Option<RollingResistance>,
        gravity: f64,
        dt: f64,
        skin: f64,
        max_tunnel_fraction: f64,
        links: &[LinkState],
        shapes: &[LinkShapes],
    ) -> Result<LammpsMedium> {
        parallel::init()?;
        let (d, rho) = monodisperse(&bed.states)?;
        // LAMMPS's screen (its banner and two lines per step) only when asked: a LAMMPS
        // built without exceptions prints its errors there and exits.
        let screen = std::env::var_os("SANDSWIM_LAMMPS_SCREEN").is_some();
        // SAFETY: a static query.
        let exceptions = unsafe { ffi::lammps_config_has_exceptions() } != 0;
        if !exceptions && !screen && parallel::rank() == 0 {
            eprintln!(
                "note: this liblammps has no C++ exceptions, so a LAMMPS error ends the run \
                 with LAMMPS's own exit; rerun with SANDSWIM_LAMMPS_SCREEN=1 to see its message"
            );
        }
        // SAFETY: MPI is initialised; the flag selects the argument list only.
        let handle = unsafe { ffi::ss_lammps_open((!screen) as c_int) };
        if handle.is_null() {
            return Err(Error::run("LAMMPS could not be opened (lammps_open)"));
        }
        check_integer_sizes(handle)?;
        let r_max = 0.5 * d;
        let period = [0, 1].map(|a| bed.periodic[a].then_some(bed.replicated_size(a)));
        let mut ctx = Box::new(CallbackCtx {
            handle,
            links: Vec::new(),
            shapes: Vec::new(),
            law: params.body_particle(),
            coupler: Coupler::default(),
            out: Vec::new(),
            stats: CouplingStats::default(),
            period,
            r_max,
            dt,
            called: false,
            coupling_s: 0.0,
        });
        let data = data_file_path();
        if parallel::rank() == 0 {
            super::datafile::write(&data, bed)?;
        }
        let script = super::script::input(
            &data.to_string_lossy(),
            bed,
            &params,
            history.as_ref(),
            rolling.as_ref(),
            d,
            rho,
            gravity,
            dt,
            skin,
        );
        for line in script.lines().filter(|l| !l.trim().is_empty()) {
            let r = ctx.command(line);
            if line.starts_with("read_data") && parallel::rank() == 0 {
                let _ = std::fs::remove_file(&data);
            }
            r?;
        }
        let removed = remove_overlapping(&mut ctx, links, shapes)?;
        let id = cstring(super::script::FIX_ID);
        let ptr: *mut CallbackCtx = &mut *ctx;
        // SAFETY: the context is boxed (its address is stable) and outlives the handle, which
        // `Drop` closes first.
        unsafe {
            ffi::lammps_set_fix_external_callback(handle, id.as_ptr(), callback, ptr.cast());
        }
        // SAFETY: a live handle.
        let natoms = unsafe { ffi::lammps_get_natoms(handle) } as usize;
        let want = bed.replicated_count() - removed;
        if natoms != want {
            return Err(Error::run(format!(
                "LAMMPS holds {natoms} grains, not the bed's {} copies of {} minus the {removed} \
                 inside the robot ({want})",
                bed.copies[0] * bed.copies[1],
                bed.states.len()
            )));
        }
        Ok(LammpsMedium {
            ctx,
            params,
            history,
            rolling,
            first: true,
            natoms,
            max_tunnel_fraction,
            lammps_s: 0.0,
            steps_here: 0,
            buf: Vec::new(),
        })
    }

    /// Statistics of the last coupling pass on this rank.
    pub fn last_coupling(&self) -> CouplingStats {
        self.ctx.stats
    }
}

impl Drop for LammpsMedium {
    fn drop(&mut self) {
        // SAFETY: the handle was opened by `new` and is closed once.
        unsafe { ffi::lammps_close(self.ctx.handle) };
    }
}

/// The grains' diameter and density, which must be the same for all: `pair granular`'s
/// Hertz law scales with the pair's effective radius and mass, and the mapping to the paper's
/// k and Gn (`contact.lmp`) is exact for equal spheres only.
fn monodisperse(states: &[crate::medium::dem::ParticleState]) -> Result<(f64, f64)> {
    let Some(first) = states.first() else {
        return Err(Error::input(
            "medium.kind = \"lammps\": the bed has no grains",
        ));
    };
    let (mut r, mut rho) = ((first.radius, first.radius), (first.density, first.density));
    for s in states {
        r = (r.0.min(s.radius), r.1.max(s.radius));
        rho = (rho.0.min(s.density), rho.1.max(s.density));
    }
    let spread = |(a, b): (f64, f64)| (b - a) / b;
    if spread(r) > 1e-9 || spread(rho) > 1e-9 {
        return Err(Error::input(format!(
            "medium.kind = \"lammps\": the bed's grains have diameters {:.6e} … {:.6e} m and \
             densities {} … {} kg/m³; LAMMPS's Hertz law scales with each pair's effective \
             radius and mass, so the paper's k and Gn map onto it exactly only for equal \
             spheres: use a monodisperse bed, or medium.kind = \"dem\"",
            2.0 * r.0,
            2.0 * r.1,
            rho.0,
            rho.1
        )));
    }
    Ok((2.0 * first.radius, first.density))
}

/// Where rank 0 writes the bed for `read_data`: one name on every rank (LAMMPS checks the
/// file on each), rank 0's process id in it.
fn data_file_path() -> std::path::PathBuf {
    let mut pid = [if parallel::rank() == 0 {
        std::process::id() as f64
    } else {
        0.0
    }];
    parallel::sum(&mut pid);
    std::env::temp_dir().join(format!("sandswim-lammps-{}.data", pid[0] as u64))
}

/// Raw per-atom array of LAMMPS (`x`, `v`, `omega`, `torque`: rows of 3; `radius`, `rmass`:
/// one double; `id`: ints).
fn atom_array<T>(handle: *mut c_void, name: &str) -> *mut T {
    let c = cstring(name);
    // SAFETY: a live handle, a NUL-terminated name; null for unknown names (checked by use).
    unsafe { ffi::lammps_extract_atom(handle, c.as_ptr()).cast() }
}

/// The robot's reach: the box around every shape's world box, grown by `r_max` (a grain
/// radius).
fn reach(links: &[LinkState], shapes: &[LinkShapes], r_max: f64) -> (Vector, Vector) {
    let mut lo = Vector::splat(f64::INFINITY);
    let mut hi = Vector::splat(f64::NEG_INFINITY);
    for (link, ls) in links.iter().zip(shapes) {
        for (local, shape) in &ls.shapes {
            let aabb = shape.compute_aabb(&(link.pose * *local));
            lo = lo.min(aabb.mins);
            hi = hi.max(aabb.maxs);
        }
    }
    let grow = Vector::splat(r_max);
    (lo - grow, hi + grow)
}

/// This rank's atoms (the first `n` of LAMMPS's arrays, positions `x`, ids `ids`) whose centre
/// lies in the box `lo`…`hi` (in x and y with their periodic images), read into the coupling's
/// grains, sorted by grain id (= LAMMPS id − 1).
///
/// # Safety
/// `ids` and `x` must be LAMMPS's live arrays of at least `n` atoms, `h` its live handle.
unsafe fn local_candidates(
    h: *mut c_void,
    n: usize,
    ids: *const c_int,
    x: *mut *mut f64,
    lo: Vector,
    hi: Vector,
    period: [Option<f64>; 2],
) -> Vec<Candidate> {
    let (v, omega) = (
        atom_array::<*mut f64>(h, "v"),
        atom_array::<*mut f64>(h, "omega"),
    );
    let radius = atom_array::<f64>(h, "radius");
    let row = |a: *mut *mut f64, i: usize| {
        // SAFETY: i < n and each row holds 3 doubles.
        unsafe {
            let r = *a.add(i);
            Vector::new(*r, *r.add(1), *r.add(2))
        }
    };
    let near = |p: Vector| {
        let inside = |c: f64, a: f64, b: f64, l: Option<f64>| match l {
            None => c >= a && c <= b,
            Some(l) => [c, c - l, c + l].iter().any(|&c| c >= a && c <= b),
        };
        inside(p.x, lo.x, hi.x, period[0])
            && inside(p.y, lo.y, hi.y, period[1])
            && p.z >= lo.z
            && p.z <= hi.z
    };
    let mut out = Vec::new();
    for i in 0..n {
        let pos = row(x, i);
        if near(pos) {
            // SAFETY: i < n.
            let (id, r) = unsafe { (*ids.add(i), *radius.add(i)) };
            out.push(Candidate {
                local: i as u32,
                grain: Grain {
                    id: (id - 1) as u32,
                    pos,
                    vel: row(v, i),
                    omega: row(omega, i),
                    radius: r,
                },
            });
        }
    }
    out.sort_unstable_by_key(|c| c.grain.id);
    out
}

/// Deletes the grains that overlap the robot, each rank finding its own with the coupling's
/// test ([`overlapping_particles`], as the native DEM removes them from the whole bed) and all
/// ranks deleting the union (`delete_atoms` is collective). Ids are kept (`compress no`), so a
/// grain's id stays the DEM's. Returns how many went.
fn remove_overlapping(
    ctx: &mut CallbackCtx,
    links: &[LinkState],
    shapes: &[LinkShapes],
) -> Result<usize> {
    let h = ctx.handle;
    let key = cstring("nlocal");
    // SAFETY: a live handle, a NUL-terminated keyword.
    let n = unsafe { ffi::lammps_extract_setting(h, key.as_ptr()) }.max(0) as usize;
    let (ids, x) = (atom_array::<c_int>(h, "id"), atom_array::<*mut f64>(h, "x"));
    let (lo, hi) = reach(links, shapes, ctx.r_max);
    let view = LocalGrains {
        // SAFETY: LAMMPS's arrays of its n local atoms, read before any run.
        candidates: unsafe { local_candidates(h, n, ids, x, lo, hi, ctx.period) },
        period: ctx.period,
        dt: ctx.dt,
        // the overlap test only reads the grains
        fext: std::ptr::null_mut(),
        torque: std::ptr::null_mut(),
    };
    let mine = overlapping_particles(&view, links, shapes);
    // gather the ranks' lists through the sum (every id below 2^53 is exact in f64; each
    // atom is local to one rank only)
    let (rank, size) = (parallel::rank(), parallel::size());
    let mut counts = vec![0.0; size];
    counts[rank] = mine.len() as f64;
    parallel::sum(&mut counts);
    let offset = counts[..rank].iter().sum::<f64>() as usize;
    let mut all = vec![0.0; counts.iter().sum::<f64>() as usize];
    for (slot, &id) in all[offset..].iter_mut().zip(&mine) {
        *slot = id as f64;
    }
    parallel::sum(&mut all);
    if all.is_empty() {
        return Ok(0);
    }
    let mut lammps_ids: Vec<u64> = all.iter().map(|&g| g as u64 + 1).collect();
    lammps_ids.sort_unstable();
    for chunk in lammps_ids.chunks(512) {
        let list: Vec<String> = chunk.iter().map(u64::to_string).collect();
        ctx.command(&format!("group sandswim_inside id {}", list.join(" ")))?;
    }
    ctx.command("delete_atoms group sandswim_inside compress no")?;
    ctx.command("group sandswim_inside delete")?;
    Ok(lammps_ids.len())
}

/// `fix external`'s callback, at `post_force` of every LAMMPS step (and at the setup of
/// `run 0`): couples the robot to this rank's own atoms.
extern "C" fn callback(
    ptr: *mut c_void,
    _step: i64,
    nlocal: c_int,
    ids: *mut c_int,
    x: *mut *mut f64,
    fext: *mut *mut f64,
) {
    let start = Instant::now();
    // SAFETY: `ptr` is the boxed context registered in `new`, alive while LAMMPS runs.
    let ctx = unsafe { &mut *ptr.cast::<CallbackCtx>() };
    let n = nlocal.max(0) as usize;
    let h = ctx.handle;
    let torque = atom_array::<*mut f64>(h, "torque");
    for i in 0..n {
        // SAFETY: fexternal has nlocal rows of 3 doubles; LAMMPS leaves them as we set them.
        unsafe {
            let f = *fext.add(i);
            *f = 0.0;
            *f.add(1) = 0.0;
            *f.add(2) = 0.0;
        }
    }
    let (lo, hi) = reach(&ctx.links, &ctx.shapes, ctx.r_max);
    let mut view = LocalGrains {
        // SAFETY: the callback's own arrays, nlocal rows.
        candidates: unsafe { local_candidates(h, n, ids, x, lo, hi, ctx.period) },
        period: ctx.period,
        dt: ctx.dt,
        fext,
        torque,
    };
    view.candidates.sort_unstable_by_key(|c| c.grain.id);
    ctx.out.clear();
    ctx.out.resize(ctx.links.len(), Wrench::ZERO);
    ctx.stats = ctx
        .coupler
        .couple(&mut view, &ctx.links, &ctx.shapes, &ctx.law, &mut ctx.out);
    ctx.called = true;
    ctx.coupling_s += start.elapsed().as_secs_f64();
}

impl Medium for LammpsMedium {
    fn kind(&self) -> &'static str {
        "lammps"
    }

    fn link_wrenches(
        &mut self,
        _time: f64,
        links: &[LinkState],
        shapes: &[LinkShapes],
        out: &mut [Wrench],
    ) -> Result<()> {
        let start = Instant::now();
        let ctx = &mut *self.ctx;
        ctx.links.clear();
        ctx.links.extend_from_slice(links);
        if ctx.shapes.len() != shapes.len() {
            ctx.shapes = shapes.to_vec();
        }
        ctx.called = false;
        let cmd = if self.first {
            "run 0 post no"
        } else {
            "run 1 pre no post no"
        };
        ctx.command(cmd)?;
        if !ctx.called {
            return Err(Error::run(format!(
                "LAMMPS did not call sandswim's fix external during `{cmd}`"
            )));
        }
        self.first = false;
        // this rank's wrenches and its tunnelling verdict, summed over the ranks
        let frac = self.max_tunnel_fraction;
        let tunnel = ctx.stats.tunnel.filter(|t| t.trips(frac));
        self.buf.clear();
        for w in &ctx.out {
            self.buf.extend([w.force.x, w.force.y, w.force.z]);
            self.buf.extend([w.torque.x, w.torque.y, w.torque.z]);
        }
        self.buf.push(tunnel.is_some() as u8 as f64);
        parallel::sum(&mut self.buf);
        for (w, b) in out.iter_mut().zip(self.buf.chunks_exact(6)) {
            w.force += Vector::new(b[0], b[1], b[2]);
            w.torque += Vector::new(b[3], b[4], b[5]);
        }
        self.lammps_s += start.elapsed().as_secs_f64();
        if *self.buf.last().unwrap() > 0.0 {
            let step = self.steps_here;
            let time = step as f64 * ctx.dt;
            return Err(match tunnel {
                Some(t) => {
                    let name = shapes.get(t.link).map_or("?", |s| s.name.as_str());
                    watchdog::tunnelling(&t, name, step, time, frac, ctx.dt)
                }
                None => Error::run(format!(
                    "a grain tunnelled through the robot at step {step} (t = {time:.6} s) on \
                     another MPI rank; its message is that rank's"
                )),
            });
        }
        Ok(())
    }

    fn advance(&mut self, dt: f64) -> Result<()> {
        let own = self.ctx.dt;
        if (dt - own).abs() > 1e-12 * own {
            return Err(Error::run(format!(
                "LAMMPS medium steps with dt = {own:e} s but was advanced by {dt:e} s"
            )));
        }
        // the LAMMPS step to t_{n+1} runs in the next link_wrenches (module docs)
        self.steps_here += 1;
        Ok(())
    }

    /// The grains' momentum at the native DEM's half-step velocities: Σ m·v_n + ½·dt·Σ F_n
    /// (every impulse applied so far, as `DemMedium::momentum`), summed over the ranks.
    fn momentum(&self) -> Vector {
        let h = self.ctx.handle;
        let nlocal = {
            let c = cstring("nlocal");
            // SAFETY: a live handle.
            unsafe { ffi::lammps_extract_setting(h, c.as_ptr()) }.max(0) as usize
        };
        let (v, f) = (
            atom_array::<*mut f64>(h, "v"),
            atom_array::<*mut f64>(h, "f"),
        );
        let m = atom_array::<f64>(h, "rmass");
        let half = if self.first { 0.0 } else { 0.5 * self.ctx.dt };
        let mut p = [0.0; 3];
        for i in 0..nlocal {
            // SAFETY: i < nlocal; v and f rows of 3, rmass one double per atom.
            unsafe {
                let (vi, fi, mi) = (*v.add(i), *f.add(i), *m.add(i));
                for (k, pk) in p.iter_mut().enumerate() {
                    *pk += mi * *vi.add(k) + half * *fi.add(k);
                }
            }
        }
        parallel::sum(&mut p);
        Vector::new(p[0], p[1], p[2])
    }

    fn particle_count(&self) -> usize {
        self.natoms
    }

    fn parameters(&self) -> Vec<(&'static str, f64)> {
        let c = &self.params;
        let mut p = vec![
            ("k", c.k),
            ("gn", c.gn),
            ("mu_pp", c.mu_pp),
            ("mu_wall", c.mu_wall),
            ("mu_bp", c.mu_bp),
            ("v_reg_m_s", 0.0),
            ("x_gt", c.x_gt),
            ("mpi_ranks", parallel::size() as f64),
        ];
        // the tangential spring's constants, only when it is on (`medium.tangential_history`)
        if let Some(h) = &self.history {
            p.extend([
                ("tangential_history", 1.0),
                ("poisson_ratio", h.poisson_ratio),
                ("tangential_damping", h.damping),
            ]);
        }
        if let Some(r) = &self.rolling {
            p.push(("rolling_mu", r.mu));
        }
        p
    }

    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("coupling", self.ctx.coupling_s),
            ("lammps_step", self.lammps_s - self.ctx.coupling_s),
        ]
    }

    fn work_counts(&self) -> Vec<(&'static str, u64)> {
        vec![("steps", self.steps_here)]
    }

    fn checkpoint_refusal(&self) -> Option<String> {
        Some(
            "medium.kind = \"lammps\" cannot be checkpointed yet: its grains live in LAMMPS, \
             spread over the MPI ranks; run without --checkpoint-every"
                .into(),
        )
    }
}
