//! `platoon`: simulate, verify and find certified attack thresholds for CACC platoons.

mod cli;
mod cmd;
mod interrupt;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    interrupt::install();
    let code = match cmd::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", clip(&e.message));
            if let Some(help) = &e.help {
                eprintln!("  help: {}", clip(help));
            }
            e.code
        }
    };
    std::process::exit(code);
}

/// Longest line of an error message shown in full.
const MAX_LINE: usize = 400;

/// Each line of a message cut at [`MAX_LINE`] characters: a huge argument
/// (a 100 kB key or formula) is not echoed back in full.
fn clip(message: &str) -> String {
    let lines: Vec<String> = message
        .split('\n')
        .map(|l| {
            let n = l.chars().count();
            if n <= MAX_LINE {
                l.to_string()
            } else {
                let head: String = l.chars().take(MAX_LINE).collect();
                format!("{head}…({n} characters in all)")
            }
        })
        .collect();
    lines.join("\n")
}
