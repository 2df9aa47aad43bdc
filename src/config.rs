//! Configuration: command-line flags, each with an environment variable and
//! a documented default.

use std::{net::SocketAddr, path::PathBuf};

use clap::{Parser, Subcommand};

/// headneck: head–neck linkage biomechanics over HTTP.
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    /// What to do (default: serve).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Service settings (used by `serve`, the default).
    #[command(flatten)]
    pub serve: ServeConfig,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API (the default).
    Serve,
    /// Print the OpenAPI document (as committed in `openapi.yaml`).
    Openapi,
    /// Probe `GET /healthz` of the server at `--addr` (loopback if it is a
    /// wildcard); exit 0 when healthy. For container health checks, where
    /// no curl is installed.
    Healthcheck,
    /// Regenerate every figure and number of the paper the model can
    /// produce (SVG figures, `reproduction.md`, `numbers.json`) into a
    /// directory; `--out docs` refreshes the committed copy.
    Reproduce {
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
}

/// Settings of the HTTP service.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on.
    #[arg(long, env = "HEADNECK_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Directory for the service's data (created if missing).
    #[arg(long, env = "HEADNECK_DATA_DIR", default_value = "./headneck-data")]
    pub data_dir: PathBuf,
    /// PostgreSQL job store shared by replicas
    /// (`postgres://user:password@host:port/database`; no TLS); unset: the
    /// embedded SQLite store in the data directory.
    #[arg(long, env = "HEADNECK_DATABASE_URL", hide_env_values = true)]
    pub database_url: Option<DatabaseUrl>,
    /// Log format: `text` or `json`.
    #[arg(long, env = "HEADNECK_LOG_FORMAT", default_value = "text", value_parser = ["text", "json"])]
    pub log_format: String,
    /// Access control.
    #[command(flatten)]
    pub access: AccessConfig,
    /// Request limits.
    #[command(flatten)]
    pub limits: Limits,
}

/// A PostgreSQL URL; its password never appears in `Debug` output.
#[derive(Clone)]
pub struct DatabaseUrl(pub String);

impl std::str::FromStr for DatabaseUrl {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.starts_with("postgres://") || s.starts_with("postgresql://") {
            Ok(DatabaseUrl(s.to_string()))
        } else {
            Err("expected postgres://user:password@host:port/database".into())
        }
    }
}

impl std::fmt::Debug for DatabaseUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Keep the host and database, drop credentials.
        let rest = self.0.split_once('@').map_or(self.0.as_str(), |(_, r)| r);
        write!(f, "DatabaseUrl(postgres://<redacted>@{rest})")
    }
}

fn retention_hours(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=1e6).contains(&v) => Ok(v),
        _ => Err("must be a number of hours from 0 to 1000000".into()),
    }
}

fn lease_seconds(s: &str) -> Result<f64, String> {
    // At least 1 s: renewed every 250 ms (a third of a shorter lease, but
    // never under 50 ms), a lease of 0.1 s could lapse between a claim and
    // its first renewal, and other replicas would take the job over again
    // and again (found by review).
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (1.0..=1e6).contains(&v) => Ok(v),
        _ => Err("must be a number of seconds from 1 to 1000000".into()),
    }
}

/// Who may call the service.
#[derive(Clone, clap::Args)]
pub struct AccessConfig {
    /// Bearer token every `/v1/*` request must carry (`Authorization:
    /// Bearer <token>`); unset: no token needed. Health, readiness, the
    /// OpenAPI document and (unless `--metrics-require-token`) metrics stay
    /// open.
    #[arg(long, env = "HEADNECK_API_TOKEN", hide_env_values = true)]
    pub api_token: Option<String>,
    /// File of accepted tokens, one per line (`#` comments); combines with
    /// `--api-token`.
    #[arg(long, env = "HEADNECK_API_TOKEN_FILE")]
    pub api_token_file: Option<PathBuf>,
    /// `/metrics` also needs a token.
    #[arg(long, env = "HEADNECK_METRICS_REQUIRE_TOKEN", default_value_t = false)]
    pub metrics_require_token: bool,
    /// Origins allowed cross-origin (CORS), comma-separated, `*` for any;
    /// default none.
    #[arg(long, env = "HEADNECK_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
}

impl std::fmt::Debug for AccessConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AccessConfig")
            .field("api_token", &self.api_token.as_ref().map(|_| "<redacted>"))
            .field("api_token_file", &self.api_token_file)
            .field("metrics_require_token", &self.metrics_require_token)
            .field("cors_origins", &self.cors_origins)
            .finish()
    }
}

/// Request limits; each beyond-limit request gets a 4xx naming the limit.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct Limits {
    /// Largest accepted request body, bytes (16 MiB: a 100 000-case
    /// admittance batch fits).
    #[arg(long, env = "HEADNECK_MAX_BODY_BYTES", default_value_t = 16 * 1024 * 1024)]
    pub max_body_bytes: usize,
    /// Most cases in one `POST /v1/admittance`.
    #[arg(long, env = "HEADNECK_MAX_BATCH", default_value_t = 100_000)]
    pub max_batch: usize,
    /// Most cells in a synchronous sweep (`c7 steps × oc steps`); larger
    /// grids run as a background job (202), up to `--max-job-grid-cells`.
    #[arg(long, env = "HEADNECK_MAX_GRID_CELLS", default_value_t = 2_000_000)]
    pub max_grid_cells: usize,
    /// Most cells of a sweep run as a background job (larger than
    /// `--max-grid-cells`); larger grids get 422. Memory: ~28 bytes a cell (44 in plane mode
    /// while the contact file is written).
    #[arg(
        long,
        env = "HEADNECK_MAX_JOB_GRID_CELLS",
        default_value_t = 20_000_000
    )]
    pub max_job_grid_cells: usize,
    /// Most output samples of a simulation (`duration × sample_rate + 1`),
    /// most input samples of a metrics request, and of a fit trial (there
    /// at most 1 000 000, a trace force's limit).
    #[arg(long, env = "HEADNECK_MAX_SAMPLES", default_value_t = 1_000_000)]
    pub max_samples: usize,
    /// Most integrator steps of one simulation.
    #[arg(
        long,
        env = "HEADNECK_MAX_INTEGRATOR_STEPS",
        default_value_t = 1_000_000
    )]
    pub max_integrator_steps: usize,
    /// Wall-time budget of one simulation, s.
    #[arg(long, env = "HEADNECK_MAX_SIM_SECONDS", default_value_t = 20.0)]
    pub max_sim_seconds: f64,
    /// Background-job worker threads (default: the number of cores).
    #[arg(long, env = "HEADNECK_WORKERS", default_value_t = default_parallelism())]
    pub workers: usize,
    /// Most queued jobs; further submissions get 503 + `Retry-After`.
    #[arg(long, env = "HEADNECK_MAX_QUEUED", default_value_t = 64)]
    pub max_queued: usize,
    /// Hours finished jobs are kept (default 168: a week).
    #[arg(long, env = "HEADNECK_JOB_RETENTION_HOURS", default_value_t = 168.0,
          value_parser = retention_hours)]
    pub job_retention_hours: f64,
    /// Seconds a running job stays this replica's without a heartbeat
    /// (1 to 10⁶; renewed every 250 ms); with a shared PostgreSQL store, a
    /// job whose replica died is taken over by another after this long.
    #[arg(long, env = "HEADNECK_JOB_LEASE_SECONDS", default_value_t = 30.0,
          value_parser = lease_seconds)]
    pub job_lease_seconds: f64,
    /// Most heavy computations running at once (default: the number of
    /// cores); further requests wait for a slot.
    #[arg(long, env = "HEADNECK_MAX_CONCURRENT", default_value_t = default_parallelism())]
    pub max_concurrent: usize,
    /// Seconds a request may take before it is answered 503.
    #[arg(long, env = "HEADNECK_REQUEST_TIMEOUT_S", default_value_t = 60)]
    pub request_timeout_s: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_body_bytes: 16 * 1024 * 1024,
            max_batch: 100_000,
            max_grid_cells: 2_000_000,
            max_job_grid_cells: 20_000_000,
            max_samples: 1_000_000,
            max_integrator_steps: 1_000_000,
            max_sim_seconds: 20.0,
            workers: default_parallelism(),
            max_queued: 64,
            job_retention_hours: 168.0,
            job_lease_seconds: 30.0,
            max_concurrent: default_parallelism(),
            request_timeout_s: 60,
        }
    }
}

fn default_parallelism() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}
