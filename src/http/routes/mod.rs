//! One module per resource, each with its own `router()`.

pub mod admittance;
pub mod fits;
pub mod jobs;
pub mod presets;
pub mod profile_admittance;
pub mod simulations;
pub mod studies;
pub mod sweeps;
pub mod system;
