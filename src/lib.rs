//! # headneck
//!
//! The two-pivot head–neck rigid-linkage model of *"Dependency of Head
//! Impact Rotation on Head-Neck Positioning and Soft Tissue Forces"*: the
//! cervical spine as a manipulator whose end effector is the head, with
//! spring-damper soft tissue and the force-rotational admittance (FRA) that
//! predicts how strongly a blow at a skull point rotates the head.
//!
//! ## Layout
//!
//! - [`model`] — anatomy and presets, subject joint parameters (Table II),
//!   kinematics, the corrected equations of motion, admittances. Pure
//!   functions on fixed-size types; no HTTP, runtime or storage.
//! - [`sim`] — force profiles, the impact simulation (DOP853 behind a small
//!   trait, restarted at force breakpoints), kinematic injury metrics.
//! - [`fit`] — the fitting objective, seeded differential evolution and
//!   Levenberg–Marquardt, VAF and parameter intervals.
//! - [`study`] — posture sweeps (rayon, bitwise deterministic) and profile
//!   scans.
//! - [`render`] — SVG/PNG plots and the NPY encoder.
//! - [`reproduce`] — the paper's figures and numbers, regenerated
//!   (`headneck reproduce --out DIR`).
//! - [`jobs`] — the job store (SQLite) and the worker pool.
//! - [`http`] — the thin axum shell: routes, request types and their
//!   validation into domain types, RFC 9457 errors, metrics, OpenAPI.
//! - [`config`] — command-line and environment configuration.
//!
//! Dependencies point inward: `http` and `jobs` use the domain modules
//! (`model`, `sim`, `fit`, `study`), never the reverse.

pub mod config;
pub mod fit;
pub mod http;
pub mod jobs;
pub mod model;
pub mod render;
pub mod reproduce;
pub mod sim;
pub mod study;
#[doc(hidden)]
pub mod testkit;
