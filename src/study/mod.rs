//! Studies built on the model: posture sweeps and profile scans (paper
//! Figs. 3, 4a, 6). Plain functions; parallel with rayon; no HTTP.

pub mod activation;
pub mod profile_scan;
pub mod sweep;
