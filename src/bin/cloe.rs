//! `cloe`: command-line driver of the cloe-drone core.
//!
//! ```text
//! cloe paper [--json] [--csv FILE] [--crlb]               the paper's three cases, Tables II/III
//! cloe run (--config FILE | --preset NAME) [--json] [--csv FILE] [--crlb]   any scenario
//!   --crlb adds the Cramér–Rao bound of the run and each estimate's error in units of it
//! cloe defaults [--preset NAME]                           a scenario as JSON
//! cloe presets                                            the preset names
//! cloe cases                                              the registered cases (JSON)
//! cloe sweep [--config FILE | --preset NAME] [--seeds N] [--first S] [--crlb] [--json]
//! cloe family [--config FILE | --preset NAME] [--drones N] [--seed S] [--seeds K]
//!             [--first F] [--crlb] [--json]               drones nobody tuned for
//! cloe bench [--json] [--reps N]                          step throughput
//! cloe help
//! ```
//! Errors are one line on stderr. Exit codes ([`CliError::code`]): 0 success, 2 usage
//! (unknown command or option, missing argument), 3 invalid scenario (the message names
//! the field), 4 a file that cannot be read or written.

use cloe_drone::analysis::report::RunDocument;
use cloe_drone::output::{format_family, format_sweep, format_tables, history_csv};
use cloe_drone::{ConfigError, Report, Scenario, Simulation};
use std::process::ExitCode;

/// What can go wrong, with its exit code.
#[derive(Debug)]
enum CliError {
    /// Unknown command or option, missing or malformed argument (exit 2).
    Usage(String),
    /// The scenario (of the named file, if any) is invalid (exit 3).
    Config(Option<String>, ConfigError),
    /// A file cannot be read or written (exit 4).
    Io(String),
}

impl CliError {
    /// The process exit code.
    fn code(&self) -> u8 {
        match self {
            Self::Usage(_) => 2,
            Self::Config(..) => 3,
            Self::Io(_) => 4,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Usage(m) | Self::Io(m) => f.write_str(m),
            Self::Config(Some(file), e) => write!(f, "{file}: {e}"),
            Self::Config(None, e) => write!(f, "{e}"),
        }
    }
}

impl From<String> for CliError {
    fn from(m: String) -> Self {
        Self::Usage(m)
    }
}

impl From<&str> for CliError {
    fn from(m: &str) -> Self {
        Self::Usage(m.to_string())
    }
}

impl From<ConfigError> for CliError {
    fn from(e: ConfigError) -> Self {
        Self::Config(None, e)
    }
}

const USAGE: &str = "usage:
  cloe paper [--json] [--csv FILE] [--crlb]
  cloe run (--config FILE | --preset NAME) [--json] [--csv FILE] [--crlb]
  cloe defaults [--preset NAME]
  cloe bench [--json] [--reps N]
  cloe sweep [--config FILE | --preset NAME] [--seeds N] [--first S] [--crlb] [--json]
  cloe family [--config FILE | --preset NAME] [--drones N] [--seed S] [--seeds K] [--first F] [--crlb] [--json]
  cloe presets
  cloe cases
  cloe help
exit codes: 0 success, 2 usage, 3 invalid scenario, 4 unreadable or unwritable file";

struct Options {
    json: bool,
    crlb: bool,
    csv: Option<String>,
    config: Option<String>,
    preset: Option<String>,
    reps: usize,
    seeds: u64,
    first: u64,
    drones: usize,
    family_seed: u64,
}

fn parse_options(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        json: false,
        crlb: false,
        csv: None,
        config: None,
        preset: None,
        reps: 5,
        seeds: 10,
        first: 1,
        drones: 8,
        family_seed: 1,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--json" => o.json = true,
            "--crlb" => o.crlb = true,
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
            "--drones" => {
                let v = it.next().ok_or("--drones needs a number")?;
                o.drones = v
                    .parse()
                    .ok()
                    .filter(|n| (1..=1000).contains(n))
                    .ok_or_else(|| {
                        format!("--drones must be an integer in [1, 1000], got `{v}`")
                    })?;
            }
            "--seed" => {
                let v = it.next().ok_or("--seed needs a number")?;
                o.family_seed = v
                    .parse()
                    .map_err(|_| format!("--seed must be a non-negative integer, got `{v}`"))?;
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

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).expect("reports serialize")
}

fn run(scenario: Scenario, opts: &Options, paper: bool) -> Result<(), CliError> {
    let mut sim = Simulation::new(scenario)?;
    sim.run_to_end();
    let mut report = Report::of(&sim);
    if opts.crlb {
        report.add_crlb(&cloe_drone::analysis::crlb::Crlb::of(sim.scenario())?);
    }
    if let Some(path) = &opts.csv {
        std::fs::write(path, history_csv(&sim))
            .map_err(|e| CliError::Io(format!("cannot write CSV file `{path}`: {e}")))?;
    }
    let events = !sim.effective_scenario().plant.events.is_empty();
    let tracking = events.then(|| cloe_drone::analysis::tracking::tracking(&sim));
    if opts.json {
        let doc = RunDocument {
            scenario: sim.scenario(),
            report: &report,
            tracking,
            alarms: sim
                .effective_scenario()
                .alarm
                .enabled
                .then(|| cloe_drone::analysis::report::alarms(&sim)),
        };
        println!("{}", json(&doc));
    } else {
        print!("{}", format_tables(&report, paper));
        if let Some(t) = &tracking {
            print!("{}", cloe_drone::output::format_tracking(t));
        }
        print!("{}", cloe_drone::output::format_alarms(&report));
    }
    if report.plant_diverged || report.cases.iter().any(|c| c.diverged) {
        eprintln!("warning: at least one case diverged and was stopped (see the report)");
    }
    Ok(())
}

/// The scenario of `--config FILE` or `--preset NAME` (not both), if any.
fn load_scenario(opts: &Options) -> Result<Option<Scenario>, CliError> {
    match (&opts.config, &opts.preset) {
        (Some(_), Some(_)) => Err("give either --config or --preset, not both".into()),
        (Some(path), None) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| CliError::Io(format!("cannot read config file `{path}`: {e}")))?;
            Scenario::from_json(&text)
                .map(Some)
                .map_err(|e| CliError::Config(Some(path.clone()), e))
        }
        (None, Some(name)) => Scenario::preset(name).map(Some).ok_or_else(|| {
            CliError::Usage(format!(
                "unknown preset `{name}`; one of {}",
                Scenario::PRESETS.join(", ")
            ))
        }),
        (None, None) => Ok(None),
    }
}

fn main_inner(args: &[String]) -> Result<(), CliError> {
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
        "cases" => {
            println!("{}", json(&cloe_drone::estimator::case_infos()));
            Ok(())
        }
        "bench" => {
            let results = cloe_drone::analysis::bench::measure_all(opts.reps);
            if opts.json {
                println!("{}", json(&results));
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
            let result = if opts.crlb {
                cloe_drone::analysis::sweep::sweep_with_crlb(&scenario, &seeds, threads, &progress)?
            } else {
                cloe_drone::analysis::sweep::sweep(&scenario, &seeds, threads, &progress)?
            };
            if opts.json {
                println!("{}", json(&result));
            } else {
                print!("{}", format_sweep(&result));
            }
            Ok(())
        }
        "family" => {
            let scenario = load_scenario(&opts)?.unwrap_or_else(Scenario::paper);
            let seeds_given = args.iter().any(|a| a == "--seeds");
            let n = if seeds_given { opts.seeds } else { 1 };
            let seeds: Vec<u64> = (opts.first..opts.first.saturating_add(n)).collect();
            let members = cloe_drone::analysis::family::draw(opts.drones, opts.family_seed);
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            let progress = |done: usize, total: usize| {
                eprint!("\rfamily: {done}/{total} runs");
                if done == total {
                    eprintln!();
                }
            };
            let result = cloe_drone::analysis::family::run(
                &scenario, &members, &seeds, threads, opts.crlb, &progress,
            )?;
            if opts.json {
                println!("{}", json(&result));
            } else {
                print!("{}", format_family(&result));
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
        other => Err(format!("unknown command `{other}` (see `cloe help`)").into()),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match main_inner(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cloe: error: {}", e.to_string().replace('\n', " "));
            ExitCode::from(e.code())
        }
    }
}
