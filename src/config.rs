//! Configuration: command-line flags, each with an environment variable and
//! a documented default.

use std::{net::SocketAddr, path::PathBuf};

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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

impl Cli {
    /// Parse `args` (the program name first). The service's settings are
    /// accepted after a subcommand as before it (`headneck serve --workers
    /// 4`, `headneck healthcheck --addr …`): they are made global.
    pub fn parse_from_args<I, T>(args: I) -> Result<Cli, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        let cmd = Cli::command().mut_args(|a| {
            if a.is_positional() || matches!(a.get_id().as_str(), "help" | "version") {
                a
            } else {
                a.global(true)
            }
        });
        let matches = cmd.try_get_matches_from(args)?;
        Cli::from_arg_matches(&matches)
    }
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API (the default).
    Serve,
    /// Print the OpenAPI document (as committed in `openapi.yaml`).
    Openapi,
    /// Probe `GET /healthz` of the server at `--addr` (loopback if it is a
    /// wildcard); exit 0 when alive (also while it waits for its job
    /// database; `GET /readyz` says when it serves). For container health
    /// checks, where no curl is installed.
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
    /// (`postgres://user:password@host:port/database`; TLS as libpq's
    /// `?sslmode=` and `&sslrootcert=` say, `prefer` by default); unset:
    /// the embedded SQLite store in the data directory.
    #[arg(long, env = "HEADNECK_DATABASE_URL", hide_env_values = true,
          value_parser = DatabaseUrlParser)]
    pub database_url: Option<DatabaseUrl>,
    /// Seconds to keep retrying at start while the `--database-url`
    /// database cannot be reached yet (refused, silent, name not
    /// resolving, connection closed, starting up), as when both start
    /// together; then the service exits, at most 5 s past it. A wrong
    /// password, role or database fails at once. 0: one attempt.
    #[arg(long, env = "HEADNECK_DATABASE_WAIT_S", default_value_t = 60,
          value_parser = whole_u64(0, 3_600))]
    pub database_wait_s: u64,
    /// Seconds in-flight requests may take to finish after SIGTERM/SIGINT
    /// (running jobs are handed back at once); then they are closed. Under
    /// `docker stop`'s default grace of 10 s.
    #[arg(long, env = "HEADNECK_SHUTDOWN_TIMEOUT_S", default_value_t = 8,
          value_parser = whole_u64(0, 86_400))]
    pub shutdown_timeout_s: u64,
    /// Connections open at once (each holds a socket and its buffers; the
    /// requests among them are capped by `--max-in-flight`); beyond them
    /// `--probe-connections` spare ones, then the listen backlog until one
    /// closes.
    #[arg(long, env = "HEADNECK_MAX_CONNECTIONS", default_value_t = 1024,
          value_parser = whole(1, 1_000_000))]
    pub max_connections: usize,
    /// Connections beyond `--max-connections` kept for health, readiness
    /// and metrics probes (one request each; `/v1/*` on them gets 503 +
    /// `Retry-After` at once): probes answer while the others are all
    /// open. Beyond both, new connections wait in the listen backlog.
    #[arg(long, env = "HEADNECK_PROBE_CONNECTIONS", default_value_t = 64,
          value_parser = whole(0, 1_000_000))]
    pub probe_connections: usize,
    /// Seconds a connection may take to send a request's headers, or stay
    /// idle between requests; then it is closed (a client that sends
    /// nothing, or a byte at a time, held its connection for ever). Above
    /// a proxy's idle timeout for its upstream connections (commonly 60 s),
    /// or a request it sends as the connection closes fails.
    #[arg(long, env = "HEADNECK_HEADER_TIMEOUT_S", default_value_t = 65,
          value_parser = whole_u64(1, 3_600))]
    pub header_timeout_s: u64,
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

/// A PostgreSQL URL; it never appears in `Debug` output or in an error
/// (it may hold a password, in its user part or its query).
#[derive(Clone)]
pub struct DatabaseUrl(pub String);

impl std::fmt::Debug for DatabaseUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("DatabaseUrl(<redacted>)")
    }
}

/// Reads `--database-url` without echoing it when it is refused (clap's
/// own message quotes the value, and a container's log would keep the
/// password).
#[derive(Clone)]
struct DatabaseUrlParser;

impl clap::builder::TypedValueParser for DatabaseUrlParser {
    type Value = DatabaseUrl;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        _: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<DatabaseUrl, clap::Error> {
        value
            .to_str()
            .filter(|s| s.starts_with("postgres://") || s.starts_with("postgresql://"))
            .map(|s| DatabaseUrl(s.to_string()))
            .ok_or_else(|| {
                clap::Error::raw(
                    clap::error::ErrorKind::ValueValidation,
                    "--database-url (HEADNECK_DATABASE_URL) must start postgres:// or \
                     postgresql://, as in postgres://user:password@host:port/database \
                     (the value given is not shown: it may hold a password)\n",
                )
                .with_cmd(cmd)
            })
    }
}

/// A whole number from `lo` to `hi`, for a flag.
fn whole(lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone {
    move |s: &str| match s.trim().parse::<usize>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(format!("must be a whole number from {lo} to {hi}")),
    }
}

/// Most of anything a flag counts (requests stay within memory anyway).
const MANY: usize = 1 << 40;

/// [`whole`] as a `u64` (seconds).
fn whole_u64(lo: usize, hi: usize) -> impl Fn(&str) -> Result<u64, String> + Clone {
    move |s: &str| whole(lo, hi)(s).map(|v| v as u64)
}

fn sim_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 86_400.0 => Ok(v),
        _ => Err("must be a number of seconds above 0, at most 86400".into()),
    }
}

fn retention_hours(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        // 0 would delete every job as it finished, before its client
        // could read the result.
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e6 => Ok(v),
        _ => Err("must be a number of hours above 0, at most 1000000".into()),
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
    #[arg(long, env = "HEADNECK_MAX_BODY_BYTES", default_value_t = 16 * 1024 * 1024,
          value_parser = whole(1024, 1 << 32))]
    pub max_body_bytes: usize,
    /// Most cases in one `POST /v1/admittance`.
    #[arg(long, env = "HEADNECK_MAX_BATCH", default_value_t = 100_000,
          value_parser = whole(1, MANY))]
    pub max_batch: usize,
    /// Most cells in a synchronous sweep (`c7 steps × oc steps`); larger
    /// grids run as a background job (202), up to `--max-job-grid-cells`.
    #[arg(long, env = "HEADNECK_MAX_GRID_CELLS", default_value_t = 2_000_000,
          value_parser = whole(1, MANY))]
    pub max_grid_cells: usize,
    /// Most cells of a sweep run as a background job (larger than
    /// `--max-grid-cells`); larger grids get 422. Memory: ~28 bytes a cell (44 in plane mode
    /// while the contact file is written).
    #[arg(
        long,
        env = "HEADNECK_MAX_JOB_GRID_CELLS",
        default_value_t = 20_000_000,
        value_parser = whole(1, MANY)
    )]
    pub max_job_grid_cells: usize,
    /// Most output samples of a simulation (`duration × sample_rate + 1`),
    /// most input samples of a metrics request, and of a fit trial (there
    /// at most 1 000 000, a trace force's limit).
    #[arg(long, env = "HEADNECK_MAX_SAMPLES", default_value_t = 1_000_000,
          value_parser = whole(2, MANY))]
    pub max_samples: usize,
    /// Most integrator steps of one simulation.
    #[arg(
        long,
        env = "HEADNECK_MAX_INTEGRATOR_STEPS",
        default_value_t = 1_000_000,
        value_parser = whole(1, MANY)
    )]
    pub max_integrator_steps: usize,
    /// Wall-time budget of one simulation, s.
    #[arg(long, env = "HEADNECK_MAX_SIM_SECONDS", default_value_t = 20.0,
          value_parser = sim_seconds)]
    pub max_sim_seconds: f64,
    /// Background-job worker threads (default: the number of cores).
    #[arg(long, env = "HEADNECK_WORKERS", default_value_t = default_parallelism(),
          value_parser = whole(1, 1024))]
    pub workers: usize,
    /// Most queued jobs (all replicas' together when they share a
    /// database: give them the same value); further submissions get 503 +
    /// `Retry-After` (jobs handed back to the queue are not refused).
    #[arg(long, env = "HEADNECK_MAX_QUEUED", default_value_t = 64,
          value_parser = whole(1, 1_000_000))]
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
    #[arg(long, env = "HEADNECK_MAX_CONCURRENT", default_value_t = default_parallelism(),
          value_parser = whole(1, 1_000_000))]
    pub max_concurrent: usize,
    /// Most `/v1/*` requests in flight; further ones get 503 +
    /// `Retry-After` before their body is read (each may hold a body of up
    /// to `--max-body-bytes`: the default 256 × 16 MiB bounds that at 4 GiB).
    #[arg(long, env = "HEADNECK_MAX_IN_FLIGHT", default_value_t = 256,
          value_parser = whole(1, 1_000_000))]
    pub max_in_flight: usize,
    /// Seconds a request may take before it is answered 503.
    #[arg(long, env = "HEADNECK_REQUEST_TIMEOUT_S", default_value_t = 60,
          value_parser = whole_u64(1, 86_400))]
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
            max_in_flight: 256,
            request_timeout_s: 60,
        }
    }
}

fn default_parallelism() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::parse_from_args(std::iter::once("headneck").chain(args.iter().copied()))
    }

    #[test]
    fn settings_follow_a_subcommand_as_well() {
        let cli = parse(&["serve", "--workers", "3"]).unwrap();
        assert!(matches!(cli.command, Some(Command::Serve)));
        assert_eq!(cli.serve.limits.workers, 3);
        let cli = parse(&["--workers", "3", "serve"]).unwrap();
        assert_eq!(cli.serve.limits.workers, 3);
        let cli = parse(&["healthcheck", "--addr", "127.0.0.1:9000"]).unwrap();
        assert_eq!(cli.serve.addr.port(), 9000);
        assert_eq!(parse(&[]).unwrap().serve.addr.port(), 8080);
    }

    #[test]
    fn limits_that_would_break_the_service_are_refused() {
        for (flag, value) in [
            ("--max-sim-seconds", "inf"),
            ("--max-sim-seconds", "NaN"),
            ("--max-sim-seconds", "0"),
            ("--max-sim-seconds", "-1"),
            ("--max-sim-seconds", "1e20"),
            ("--max-queued", "0"),
            ("--workers", "0"),
            ("--max-concurrent", "0"),
            ("--max-concurrent", "4611686018427387904"),
            ("--request-timeout-s", "0"),
            ("--max-body-bytes", "0"),
            ("--job-retention-hours", "0"),
            ("--max-samples", "1"),
        ] {
            let e = parse(&[&format!("{flag}={value}")])
                .err()
                .unwrap_or_else(|| panic!("{flag} {value} accepted"));
            let text = e.to_string();
            assert!(
                text.contains(flag) && text.contains("must be"),
                "{flag} {value}: {text}"
            );
        }
        let cli = parse(&["--max-sim-seconds", "0.5", "--job-retention-hours", "0.01"]).unwrap();
        assert_eq!(cli.serve.limits.max_sim_seconds, 0.5);
    }

    /// A refused database URL is not echoed (it may hold a password); an
    /// accepted one's `Debug` shows none of it.
    #[test]
    fn database_urls_are_never_shown() {
        for bad in [
            "\"postgres://app:s3cret@db/app\"",
            "host=db password=s3cret",
            "postgresql+psycopg://app:s3cret@db/app",
        ] {
            let text = parse(&["--database-url", bad]).err().unwrap().to_string();
            assert!(!text.contains("s3cret"), "{text}");
            assert!(text.contains("postgres://"), "{text}");
        }
        let cli = parse(&[
            "--database-url",
            "postgres://db/app?user=app&password=s3cret",
        ])
        .unwrap();
        let shown = format!("{cli:?}");
        assert!(
            !shown.contains("s3cret") && shown.contains("DatabaseUrl(<redacted>)"),
            "{shown}"
        );
    }
}
