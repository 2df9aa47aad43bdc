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
        Command::Serve => match http::serve::run(cli.serve).await {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("headneck: {e}");
                std::process::ExitCode::FAILURE
            }
        },
    }
}
