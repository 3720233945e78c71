//! The LAMMPS input that sets up the grains: the bed's box and atoms (`read_data`), the
//! paper's law mapped onto `pair granular` exactly as the peers' `contact.lmp` maps it (and
//! as `configs/lammps/rod_drag.lmp` runs it), with `limit_damping`, the native law's Fn ≥ 0
//! clamp, on every contact, gravity, velocity-Verlet with rotation (`nve/sphere`), and the
//! `fix external` through which sandswim's coupling pushes the grains.
//!
//! The one difference from the native law: LAMMPS's `linear_nohistory` friction ramp is
//! capped only by x_γt·Gn·√δ·|vt|, without the native law's slip-speed scale v_reg (1e-4
//! m/s), which lowers the ramp at the lightest contacts (docs/lammps.md "Beyond one
//! machine").
//!
//! With `medium.tangential_history` the friction is `tangential mindlin kt x µ` instead, on
//! grains and walls alike: LAMMPS keeps each contact's tangential displacement ξ (carried
//! across neighbour-list rebuilds and ranks) and applies `−kt·a·ξ − x·Gn·√δ·vt` capped at
//! µ·Fn, with a = √(R_eff·δ) and kt the Hertz–Mindlin stiffness of the paper's k
//! ([`TangentialHistory::stiffness_over_kn`] times kn).

use super::engine::LammpsBed;
use crate::medium::grains::{ContactParams, RollingResistance, TangentialHistory};
use std::f64::consts::PI;

/// The id of the `fix external` that carries the robot's forces.
pub const FIX_ID: &str = "sandswim_robot";

/// One command per line.
#[allow(clippy::too_many_arguments)]
pub fn input(
    data: &str,
    bed: &LammpsBed,
    c: &ContactParams,
    history: Option<&TangentialHistory>,
    rolling: Option<&RollingResistance>,
    d: f64,
    rho: f64,
    gravity: f64,
    dt: f64,
    skin: f64,
) -> String {
    let (r, m) = (0.5 * d, rho * PI / 6.0 * d.powi(3));
    // grain–grain: Reff = d/4, meff = m/2; grain–wall: Reff = r, meff = m (contact.lmp)
    let (reff, meff) = (0.25 * d, 0.5 * m);
    let kn = c.k / reff.sqrt();
    let etan = c.gn / (meff * reff.sqrt());
    let knw = c.k / r.sqrt();
    let etaw = c.gn / (m * r.sqrt());
    let law = |kn: f64, eta: f64, mu: f64| {
        let tangential = match history {
            None => format!("linear_nohistory {:.17e} {mu:.17e}", c.x_gt),
            // mindlin multiplies kt by the contact radius a; its damping is x times the
            // normal dashpot (viscoelastic: η·m_eff·a = Gn·√δ with the η above)
            Some(h) => format!(
                "mindlin {:.17e} {:.17e} {mu:.17e}",
                h.stiffness_over_kn() * kn,
                h.damping
            ),
        };
        let rolling = match rolling {
            None => String::new(),
            Some(r) => format!(
                " rolling sds {:.17e} {:.17e} {:.17e}",
                r.stiffness(c),
                r.damping(c),
                r.mu
            ),
        };
        format!(
            "hertz {kn:.17e} {eta:.17e} tangential {tangential}{rolling} damping viscoelastic \
             limit_damping"
        )
    };
    let side = |p: bool| if p { "p" } else { "f" };
    let mut s = String::new();
    let mut line = |l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line("units si".into());
    line("atom_style sphere".into());
    // the top grows with the grains (m): nothing is lost upwards
    line(format!(
        "boundary {} {} fm",
        side(bed.periodic[0]),
        side(bed.periodic[1])
    ));
    line("comm_modify vel yes".into());
    line(format!("read_data {data}"));
    // the copies, made by LAMMPS (each rank builds only its own part of them): before any fix
    // that keeps per-atom state, which `replicate` refuses
    if bed.copies != [1, 1] {
        line(format!("replicate {} {} 1", bed.copies[0], bed.copies[1]));
    }
    line("pair_style granular".into());
    line(format!("pair_coeff * * {}", law(kn, etan, c.mu_pp)));
    let wall = law(knw, etaw, c.mu_wall);
    line(format!(
        "fix floor all wall/gran granular {wall} zplane 0.0 NULL"
    ));
    for (a, name) in [(0, "x"), (1, "y")] {
        if !bed.periodic[a] {
            line(format!(
                "fix wall{name} all wall/gran granular {wall} {name}plane 0.0 {:.17e}",
                bed.size[a]
            ));
        }
    }
    line(format!("neighbor {:.17e} bin", skin * d));
    line("neigh_modify delay 0 every 1 check yes".into());
    line(format!("timestep {dt:.17e}"));
    line("fix integrate all nve/sphere".into());
    if gravity != 0.0 {
        line(format!(
            "fix gravity all gravity {gravity:.17e} vector 0 0 -1"
        ));
    }
    line(format!("fix {FIX_ID} all external pf/callback 1 1"));
    line("thermo_style custom step".into());
    line("thermo 0".into());
    s
}
