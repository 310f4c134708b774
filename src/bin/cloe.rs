//! `cloe`: command-line driver of the cloe-drone core.
//!
//! ```text
//! cloe paper [--json] [--csv FILE]               the paper's three cases, Tables II/III
//! cloe run --config FILE [--json] [--csv FILE]   any scenario (JSON; missing fields default)
//! cloe defaults                                  the default scenario as JSON
//! ```
//! Errors are one line on stderr and a non-zero exit.

use cloe_drone::report::{RunDocument, format_tables, history_csv};
use cloe_drone::{Scenario, Simulation};
use std::process::ExitCode;

const USAGE: &str = "usage:
  cloe paper [--json] [--csv FILE]
  cloe run --config FILE [--json] [--csv FILE]
  cloe defaults
  cloe help";

struct Options {
    json: bool,
    csv: Option<String>,
    config: Option<String>,
}

fn parse_options(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        json: false,
        csv: None,
        config: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--json" => o.json = true,
            "--csv" => {
                o.csv = Some(it.next().ok_or("--csv needs a file name")?.clone());
            }
            "--config" => {
                o.config = Some(it.next().ok_or("--config needs a file name")?.clone());
            }
            other => return Err(format!("unknown option `{other}` (see `cloe help`)")),
        }
    }
    Ok(o)
}

fn run(scenario: Scenario, opts: &Options, paper: bool) -> Result<(), String> {
    let mut sim = Simulation::new(scenario).map_err(|e| e.to_string())?;
    sim.run_to_end();
    let report = sim.report();
    if let Some(path) = &opts.csv {
        std::fs::write(path, history_csv(&sim))
            .map_err(|e| format!("cannot write CSV file `{path}`: {e}"))?;
    }
    if opts.json {
        let doc = RunDocument {
            scenario: sim.scenario(),
            cases: &report.cases,
            time: report.time,
            horizon: report.horizon,
            plant_diverged: report.plant_diverged,
        };
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", format_tables(&report, paper));
    }
    if report.plant_diverged || report.cases.iter().any(|c| c.diverged) {
        eprintln!("warning: at least one case diverged and was stopped (see the report)");
    }
    Ok(())
}

fn main_inner(args: &[String]) -> Result<(), String> {
    let Some(cmd) = args.first() else {
        return Err("missing command (see `cloe help`)".into());
    };
    let opts = parse_options(&args[1..])?;
    match cmd.as_str() {
        "paper" => {
            if opts.config.is_some() {
                return Err("`cloe paper` takes no --config; use `cloe run --config FILE`".into());
            }
            run(Scenario::paper(), &opts, true)
        }
        "run" => {
            let path = opts
                .config
                .as_deref()
                .ok_or("`cloe run` needs --config FILE")?;
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read config file `{path}`: {e}"))?;
            let scenario = Scenario::from_json(&text).map_err(|e| format!("{path}: {e}"))?;
            let paper = scenario == Scenario::paper();
            run(scenario, &opts, paper)
        }
        "defaults" => {
            println!("{}", Scenario::default().to_json());
            Ok(())
        }
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(format!("unknown command `{other}` (see `cloe help`)")),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match main_inner(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cloe: error: {}", e.replace('\n', " "));
            ExitCode::from(2)
        }
    }
}
