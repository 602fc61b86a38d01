//! `quadtrack`: the command line of the quadtrack toolkit.

mod atomic;
mod eval;

use clap::{Parser, Subcommand};
use quadtrack::Variant;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "quadtrack",
    version,
    about = "Generated, verified quadrotor tracking control (K. D. Do's law)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the generated law at points given as JSON (see the README for the schema).
    Eval {
        /// Input JSON file.
        #[arg(long)]
        input: PathBuf,
        /// Output JSON file (written atomically); standard output when absent.
        #[arg(long)]
        output: Option<PathBuf>,
        /// Which alpha_omega' the moment uses.
        #[arg(long, default_value = "exact", value_parser = parse_variant)]
        variant: Variant,
    },
}

fn parse_variant(s: &str) -> Result<Variant, String> {
    s.parse().map_err(|e: &str| e.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Eval {
            input,
            output,
            variant,
        } => run_eval(&input, output.as_deref(), variant),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("quadtrack: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn run_eval(
    input: &std::path::Path,
    output: Option<&std::path::Path>,
    variant: Variant,
) -> Result<(), String> {
    let text = std::fs::read_to_string(input).map_err(|e| format!("{}: {e}", input.display()))?;
    let out = eval::eval_str(&text, variant).map_err(|e| format!("{}: {e}", input.display()))?;
    match output {
        Some(p) => atomic::write(p, out.as_bytes()).map_err(|e| format!("{}: {e}", p.display())),
        None => {
            use std::io::Write;
            std::io::stdout()
                .write_all(out.as_bytes())
                .map_err(|e| format!("stdout: {e}"))
        }
    }
}
