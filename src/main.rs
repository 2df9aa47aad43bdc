//! The `headneck` binary: parse configuration, build the app, serve.

use clap::Parser;
use headneck::{
    config::{Cli, Command},
    http,
};

#[tokio::main]
async fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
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
                eprintln!("headneck: {e}");
                std::process::ExitCode::FAILURE
            }
        },
    }
}
