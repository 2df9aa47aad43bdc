//! Impact simulation (MODEL.md §3, §5) and kinematic injury metrics
//! (MODEL.md §7). Plain functions on plain types; no HTTP.

pub mod dop853;
pub mod force;
pub mod impact;
pub mod integrate;
pub(crate) mod isa;
pub mod metrics;
pub(crate) mod trig;

pub use dop853::Dop853;
pub use force::{Breakpoints, ForceError, ForceProfile, MAX_FORCE};
pub use impact::{
    CANCELLED, ImpactSpec, ImpactTrace, Preload, Setup, SimError, angular_velocity_under,
    sample_times, simulate, simulate_at, simulate_with,
};
pub use integrate::{Breakpoint, Dopri5, Integrator, Tolerances};
pub use metrics::{
    Metrics, Peak, Stopped, damage, hic, hics, hics_until, kinematic_metrics,
    kinematic_metrics_until,
};
