//! `platoon`: simulate, verify and find certified attack thresholds for CACC platoons.

mod cli;
mod cmd;
mod interrupt;
mod specs;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    interrupt::install();
    let code = match cmd::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", e.message);
            if let Some(help) = &e.help {
                eprintln!("  help: {help}");
            }
            e.code
        }
    };
    std::process::exit(code);
}
