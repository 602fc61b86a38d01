//! Prints the verification report: `cargo run --release -p quadtrack-verify --example report --
//! [exact|paper] [POINTS] [SEED]` (the `quadtrack verify` subcommand does the same).

fn main() {
    let mut args = std::env::args().skip(1);
    let mut config = quadtrack_verify::Config::default();
    if let Some(v) = args.next() {
        config.variant = v.parse().unwrap_or_else(|e| panic!("{e}"));
    }
    if let Some(n) = args.next() {
        config.points = n.parse().expect("POINTS is a count");
    }
    if let Some(s) = args.next() {
        config.seed = s.parse().expect("SEED is an integer");
    }
    let report = quadtrack_verify::run(&config);
    print!("{report}");
    std::process::exit(if report.ok() { 0 } else { 1 });
}
