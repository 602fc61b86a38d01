//! Runs a scenario file with the PD **stand-in** law (not the paper's law) and writes
//! `trajectory.csv`, `summary.json` and the figures: a smoke test of the pipeline.
//!
//! `cargo run -p quadtrack-sim --example stand_in -- scenarios/hover.toml results/stand-in`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let scenario = args.next().unwrap_or_else(|| "scenarios/hover.toml".into());
    let out = args.next().unwrap_or_else(|| "results/stand-in".into());
    let sc = quadtrack_sim::Scenario::load(&scenario)?;
    for n in &sc.notes {
        eprintln!("note: {n}");
    }
    let t0 = std::time::Instant::now();
    let res = quadtrack_sim::run(&sc, &quadtrack_sim::law::pd_factory, None)?;
    let dir = std::path::Path::new(&out);
    let t1 = std::time::Instant::now();
    quadtrack_sim::output::write_outputs(dir, &res)?;
    let t2 = std::time::Instant::now();
    quadtrack_sim::plot::write_figures(dir, &res)?;
    let t3 = std::time::Instant::now();
    eprintln!(
        "simulation {:.2} s, csv+json {:.2} s, figures {:.2} s",
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t3 - t2).as_secs_f64()
    );
    eprintln!(
        "{} rows, final position error {:e} m, written to {out}",
        res.rows.len(),
        res.summary.final_position_error
    );
    Ok(())
}
