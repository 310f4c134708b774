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
  cloe run (--config FILE | --preset NAME) [--json] [--csv FILE]
  cloe defaults [--preset NAME]
  cloe bench [--json] [--reps N]
  cloe sweep [--config FILE | --preset NAME] [--seeds N] [--first S] [--json]
  cloe presets
  cloe help";

struct Options {
    json: bool,
    csv: Option<String>,
    config: Option<String>,
    preset: Option<String>,
    reps: usize,
    seeds: u64,
    first: u64,
}

fn parse_options(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        json: false,
        csv: None,
        config: None,
        preset: None,
        reps: 5,
        seeds: 10,
        first: 1,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--json" => o.json = true,
            "--csv" => {
                o.csv = Some(it.next().ok_or("--csv needs a file name")?.clone());
            }
            "--reps" => {
                let v = it.next().ok_or("--reps needs a number")?;
                o.reps = v
                    .parse()
                    .ok()
                    .filter(|n| (1..=1000).contains(n))
                    .ok_or_else(|| format!("--reps must be an integer in [1, 1000], got `{v}`"))?;
            }
            "--seeds" | "--first" => {
                let v = it.next().ok_or(format!("{a} needs a number"))?;
                let n: u64 = v
                    .parse()
                    .ok()
                    .filter(|n| *a == "--first" || (1..=10_000).contains(n))
                    .ok_or_else(|| {
                        format!(
                            "{a} must be a non-negative integer (--seeds in [1, 10000]), got `{v}`"
                        )
                    })?;
                if a == "--seeds" {
                    o.seeds = n;
                } else {
                    o.first = n;
                }
            }
            "--preset" => {
                o.preset = Some(
                    it.next()
                        .ok_or("--preset needs a name (see `cloe presets`)")?
                        .clone(),
                );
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
            report: &report,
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

/// The scenario of `--config FILE` or `--preset NAME` (not both), if any.
fn load_scenario(opts: &Options) -> Result<Option<Scenario>, String> {
    match (&opts.config, &opts.preset) {
        (Some(_), Some(_)) => Err("give either --config or --preset, not both".into()),
        (Some(path), None) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read config file `{path}`: {e}"))?;
            Scenario::from_json(&text)
                .map(Some)
                .map_err(|e| format!("{path}: {e}"))
        }
        (None, Some(name)) => Scenario::preset(name).map(Some).ok_or_else(|| {
            format!(
                "unknown preset `{name}`; one of {}",
                Scenario::PRESETS.join(", ")
            )
        }),
        (None, None) => Ok(None),
    }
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
            let scenario =
                load_scenario(&opts)?.ok_or("`cloe run` needs --config FILE or --preset NAME")?;
            let paper = scenario == Scenario::paper();
            run(scenario, &opts, paper)
        }
        "presets" => {
            for p in Scenario::PRESETS {
                println!("{p}");
            }
            Ok(())
        }
        "bench" => {
            let results = cloe_drone::bench::measure_all(opts.reps);
            if opts.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&results).map_err(|e| e.to_string())?
                );
            } else {
                println!(
                    "{:<6} {:>5} {:>9} {:>12} {:>16} {:>14} {:>22} {:>10}",
                    "config",
                    "cases",
                    "steps",
                    "ns/step",
                    "ns/(case·step)",
                    "steps/s",
                    "full run s (min–max)",
                    "history"
                );
                for r in &results {
                    println!(
                        "{:<6} {:>5} {:>9} {:>12.0} {:>16.0} {:>14.0} {:>22} {:>7.2} MB",
                        r.config,
                        r.cases,
                        r.steps,
                        r.ns_per_step,
                        r.ns_per_case_step,
                        r.steps_per_s,
                        format!(
                            "{:.3} ({:.3}–{:.3})",
                            r.run_s_median, r.run_s_min, r.run_s_max
                        ),
                        r.history_bytes as f64 / 1e6
                    );
                }
            }
            Ok(())
        }
        "sweep" => {
            let scenario = load_scenario(&opts)?.unwrap_or_else(Scenario::paper);
            let seeds: Vec<u64> = (opts.first..opts.first.saturating_add(opts.seeds)).collect();
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            let progress = |done: usize, total: usize| {
                eprint!("\rsweep: {done}/{total} seeds");
                if done == total {
                    eprintln!();
                }
            };
            let result = cloe_drone::sweep::sweep(&scenario, &seeds, threads, &progress)
                .map_err(|e| e.to_string())?;
            if opts.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&result).map_err(|e| e.to_string())?
                );
            } else {
                print!("{}", cloe_drone::report::format_sweep(&result));
            }
            Ok(())
        }
        "defaults" => {
            let s = load_scenario(&opts)?.unwrap_or_default();
            println!("{}", s.to_json());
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
