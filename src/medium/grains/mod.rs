//! What every grain engine shares, whichever keeps the grains (the native DEM of `dem`, or an
//! engine elsewhere such as LAMMPS under MPI): the grain contact law and its parameters
//! ([`contact`]), the view of the grains the robot coupling reads and pushes ([`view`]), and the
//! robot–grain coupling over that view ([`coupling`], with the one-shape, one-grain contact of
//! [`body_contact`]). An engine implements [`GrainView`] and calls [`Coupler::couple`] from its
//! `Medium::link_wrenches`.

pub mod body_contact;
pub mod contact;
pub mod coupling;
pub mod impact_watch;
pub mod time_step;
pub mod view;

pub use body_contact::{body_sphere_contact, contact_force, thinnest_dimension, BodyContact};
pub use contact::{
    ContactOverrides, ContactParams, PairParams, RollingResistance, TangentialHistory,
};
pub use coupling::{overlapping_particles, Coupler, CouplingStats, TunnelCandidate};
pub use impact_watch::{ImpactWatch, Impacts};
pub use time_step::{GrainLaw, ImpactEstimate};
pub use view::{Grain, GrainView, PendingForce};
