//! Runs the paper's evaluation on the simulator until the CLI wires `tagsight eval`:
//! `cargo run --release --example eval -- [SEED] [OUT_DIR]` (defaults: 1, eval-out).

use std::path::PathBuf;

use tagsight::eval::{EvalOptions, run};

fn main() {
    tracing_subscriber::fmt().with_target(false).init();
    let mut args = std::env::args().skip(1);
    let seed = args
        .next()
        .map(|s| s.parse().expect("SEED must be an integer"))
        .unwrap_or(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "eval-out".into()));
    match run(&EvalOptions::paper(seed), &out) {
        Ok(report) => {
            for target in &report.targets {
                println!(
                    "{:<75} {:>10} target {:<40} {}",
                    target.what,
                    target.value.map_or("-".into(), |v| format!("{v:.3}")),
                    target.target,
                    if target.met { "met" } else { "NOT MET" }
                );
            }
            println!("report in {}", out.display());
        }
        Err(error) => {
            eprintln!("eval failed: {error}");
            std::process::exit(1);
        }
    }
}
