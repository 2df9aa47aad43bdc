//! The `headneck` binary: parse configuration, build the app, serve.

use headneck::{
    config::{Cli, Command},
    http,
};

/// mimalloc, not the system allocator: glibc's malloc hands a freed
/// trace's pages back to the kernel and faults them in again on the next
/// simulation, as often as the heap's layout happens to make it. The
/// 10 kHz lab impact (`cargo bench --bench impact`, which uses this
/// allocator too; three alternating runs of each build under `perf stat -e
/// page-faults`): 224–244 µs with 526k–638k page faults on glibc, 163–171 µs
/// with at most 2.5k on mimalloc; the 2 kHz one 104–110 µs on both.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[tokio::main]
async fn main() -> std::process::ExitCode {
    let cli = Cli::parse_from_args(std::env::args_os()).unwrap_or_else(|e| e.exit());
    match cli.command.unwrap_or(Command::Serve) {
        Command::Openapi => {
            print!("{}", http::openapi::yaml());
            std::process::ExitCode::SUCCESS
        }
        Command::Healthcheck => match http::serve::healthcheck(cli.serve.addr) {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("headneck healthcheck: {e}");
                std::process::ExitCode::FAILURE
            }
        },
        Command::Reproduce { out } => {
            let started = std::time::Instant::now();
            match headneck::reproduce::run().and_then(|r| headneck::reproduce::write(&r, &out)) {
                Ok(()) => {
                    eprintln!(
                        "headneck reproduce: wrote {} in {:.1} s",
                        out.display(),
                        started.elapsed().as_secs_f64()
                    );
                    std::process::ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("headneck reproduce: {e}");
                    std::process::ExitCode::FAILURE
                }
            }
        }
        Command::Serve => match http::serve::run(cli.serve).await {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                // In the log's own format (a JSON log pipeline keeps the
                // line saying why the service stopped), and plainly on
                // stderr.
                tracing::error!(error = %e, "headneck cannot serve");
                eprintln!("headneck: {e}");
                std::process::ExitCode::FAILURE
            }
        },
    }
}
