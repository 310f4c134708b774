//! `cloe`: the command-line driver of the cloe-drone core. It runs the paper's scenario, any
//! scenario of a JSON file or a preset, sweeps over noise seeds, families of drones nobody
//! tuned for and the step benchmark, and prints their reports as tables or JSON.
//!
//! The grammar is in [`args`] (`cloe help`, `cloe help <command>` or `cloe <command> --help`
//! print it); long runs (`sweep`, `family`, the bound of `--crlb`) show a progress bar on
//! stderr when it is a terminal and nothing otherwise ([`progress`]).
//!
//! Errors are one line on stderr beginning `cloe: error:`. Exit codes ([`CliError::code`]):
//! - 0 success (also `--help` and `--version`);
//! - 2 usage: unknown command or option, missing or malformed argument, number out of range,
//!   `--config` with `--preset`;
//! - 3 invalid scenario (the message names the field);
//! - 4 a file that cannot be read or written.

mod args;
mod progress;

use args::{Cli, Command};
use clap::{CommandFactory, Parser};
use cloe_drone::analysis::crlb::{CramerRaoBound, FisherRun};
use cloe_drone::analysis::report::RunDocument;
use cloe_drone::output::{format_family, format_sweep, format_tables, history_csv};
use cloe_drone::{ConfigError, Report, Scenario, Simulation};
use progress::Bar;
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

/// clap's usage error as one line: its message and hints without the usage block, then
/// where to read the options (`cloe COMMAND --help` when the command is known). clap's own
/// layout spans several lines; one line keeps every error of `cloe` alike.
fn usage_error(e: &clap::Error) -> CliError {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::MissingSubcommand | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        return "missing command (see `cloe help`)".into();
    }
    let mut message = String::new();
    for line in e.render().to_string().lines().map(str::trim) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        // No command takes a positional value, so clap's hint to pass one after `--` misleads.
        if line.is_empty() || line.starts_with("tip: to pass") {
            continue;
        }
        if !message.is_empty() {
            message.push_str(if line.starts_with("tip:") { "; " } else { " " });
        }
        message.push_str(line.strip_prefix("error: ").unwrap_or(line));
    }
    let command = std::env::args()
        .nth(1)
        .filter(|a| Cli::command().find_subcommand(a).is_some())
        .map_or_else(|| "cloe".to_string(), |a| format!("cloe {a}"));
    CliError::Usage(format!("{message} (see `{command} --help`)"))
}

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).expect("reports serialize")
}

/// Worker threads of a sweep or a family: one per core.
fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The scenario of `--config FILE` or `--preset NAME`, if either was given (clap has
/// checked that not both were, and the preset's name).
fn load_scenario(source: &args::Source) -> Result<Option<Scenario>, CliError> {
    if let Some(path) = &source.config {
        let path = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| CliError::Io(format!("cannot read config file `{path}`: {e}")))?;
        return Scenario::from_json(&text)
            .map(Some)
            .map_err(|e| CliError::Config(Some(path), e));
    }
    let Some(name) = &source.preset else {
        return Ok(None);
    };
    Scenario::preset(name).map(Some).ok_or_else(|| {
        CliError::Usage(format!(
            "unknown preset `{name}`; one of {}",
            Scenario::PRESETS.join(", ")
        ))
    })
}

/// Integration steps of the bound's 18 drones between two updates of its progress bar.
const BOUND_CHUNK: u64 = 500;

/// The Cramér–Rao bound of a run of `s`, as [`CramerRaoBound::of`] (bit for bit: the Fisher run's
/// result does not depend on the chunks), with a progress bar.
fn bound(s: &Scenario) -> Result<CramerRaoBound, ConfigError> {
    let mut fisher = FisherRun::new(s)?;
    let bar = Bar::fraction("bound");
    while !fisher.advance(BOUND_CHUNK)? {
        bar.set_fraction(fisher.progress());
    }
    bar.set_fraction(1.0);
    bar.finish();
    Ok(fisher.bound())
}

/// Runs `scenario` to its horizon and prints its report; `paper` adds the paper's figures
/// in brackets to the tables.
fn report_run(scenario: Scenario, opts: &args::Output, paper: bool) -> Result<(), CliError> {
    let t0 = std::time::Instant::now();
    let mut sim = Simulation::new(scenario)?;
    sim.run_to_end();
    let run_s = t0.elapsed().as_secs_f64();
    let mut report = Report::of(&sim);
    let crlb = if opts.crlb {
        Some(bound(sim.scenario())?)
    } else {
        None
    };
    if let Some(b) = &crlb {
        report.add_crlb(b);
    }
    if opts.refine.refine && !report.plant_diverged {
        let t0 = std::time::Instant::now();
        let meas = cloe_drone::analysis::refine::Measurements::fly(sim.scenario())?;
        report.add_refined(&meas, crlb.as_ref(), &opts.refine.settings());
        let refine_s = t0.elapsed().as_secs_f64();
        eprintln!(
            "refine: {refine_s:.2} s (the run: {run_s:.2} s, ×{:.2})",
            refine_s / run_s
        );
    }
    if let Some(path) = &opts.csv {
        std::fs::write(path, history_csv(&sim)).map_err(|e| {
            CliError::Io(format!("cannot write CSV file `{}`: {e}", path.display()))
        })?;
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
        print!("{}", cloe_drone::output::format_refined(&report));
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

/// `cloe paper`: the paper's scenario, with its figures beside the tables.
fn paper(a: &args::Paper) -> Result<(), CliError> {
    if a.config.is_some() {
        return Err("`cloe paper` takes no --config; use `cloe run --config FILE`".into());
    }
    report_run(Scenario::paper(), &a.output, true)
}

/// `cloe run`: a file's or a preset's scenario; the paper's figures are shown when it is the
/// paper's scenario.
fn run(a: &args::Run) -> Result<(), CliError> {
    let scenario =
        load_scenario(&a.source)?.ok_or("`cloe run` needs --config FILE or --preset NAME")?;
    let paper = scenario == Scenario::paper();
    report_run(scenario, &a.output, paper)
}

/// `cloe defaults`: the scenario as JSON, every field written out.
fn defaults(a: &args::Defaults) -> Result<(), CliError> {
    let s = load_scenario(&a.source)?.unwrap_or_default();
    println!("{}", s.to_json());
    Ok(())
}

/// `cloe presets`: the preset names, one a line.
fn presets() -> Result<(), CliError> {
    for p in Scenario::PRESETS {
        println!("{p}");
    }
    Ok(())
}

/// `cloe cases`: the registered cases as JSON.
fn cases() -> Result<(), CliError> {
    println!("{}", json(&cloe_drone::estimator::case_infos()));
    Ok(())
}

/// `cloe schema`: the scenario's JSON Schema, or the scenario reference generated from it.
fn schema(a: &args::Schema) -> Result<(), CliError> {
    let schema = cloe_drone::scenario::schema::json_schema();
    if a.markdown {
        print!("{}", cloe_drone::output::scenario_reference(&schema));
    } else {
        println!("{}", json(&schema));
    }
    Ok(())
}

/// `cloe sweep`: the scenario (the paper's by default) over consecutive noise seeds.
fn sweep(a: &args::Sweep) -> Result<(), CliError> {
    let scenario = load_scenario(&a.source)?.unwrap_or_else(Scenario::paper);
    let seeds: Vec<u64> = (a.first..a.first.saturating_add(a.seeds)).collect();
    let bar = Bar::count("sweep", "seeds", seeds.len());
    let progress = |done: usize, total: usize| bar.update(done, total);
    let result = if a.crlb {
        cloe_drone::analysis::sweep::sweep_with_crlb(&scenario, &seeds, threads(), &progress)?
    } else {
        cloe_drone::analysis::sweep::sweep(&scenario, &seeds, threads(), &progress)?
    };
    bar.finish();
    if a.json {
        println!("{}", json(&result));
    } else {
        print!("{}", format_sweep(&result));
    }
    Ok(())
}

/// `cloe family`: the scenario (the paper's by default) adapted to each drawn drone, for
/// one noise seed unless `--seeds` is given.
fn family(a: &args::Family) -> Result<(), CliError> {
    let scenario = load_scenario(&a.source)?.unwrap_or_else(Scenario::paper);
    let n = a.seeds.unwrap_or(1);
    let seeds: Vec<u64> = (a.first..a.first.saturating_add(n)).collect();
    let members = if a.reality {
        if !(0.0..=1.0).contains(&a.reality_delay) {
            return Err(CliError::Usage(format!(
                "--reality-delay: {} is outside [0, 1] s",
                a.reality_delay
            )));
        }
        cloe_drone::analysis::family::draw_reality(a.drones, a.seed, a.reality_delay)
    } else {
        cloe_drone::analysis::family::draw(a.drones, a.seed)
    };
    // The library counts one bound per drone (with --crlb), then the runs.
    let (unit, bounds) = if a.crlb {
        ("bounds and runs", members.len())
    } else {
        ("runs", 0)
    };
    let bar = Bar::count("family", unit, bounds + members.len() * seeds.len());
    let progress = |done: usize, total: usize| bar.update(done, total);
    if a.refine.refine {
        let (result, refined, t) = cloe_drone::analysis::refine_family::run(
            &scenario,
            &members,
            &seeds,
            threads(),
            a.crlb,
            &a.refine.settings(),
            &progress,
        )?;
        bar.finish();
        eprintln!(
            "refine: {:.1} s of CPU (the runs: {:.1} s, ×{:.2})",
            t.refine_s,
            t.runs_s,
            t.refine_s / t.runs_s
        );
        if a.json {
            let doc = cloe_drone::analysis::refine_family::document(&result, &refined);
            println!("{}", json(&doc));
        } else {
            print!("{}", format_family(&result));
            print!("{}", cloe_drone::output::format_refined_family(&refined));
        }
        return Ok(());
    }
    let result = cloe_drone::analysis::family::run(
        &scenario,
        &members,
        &seeds,
        threads(),
        a.crlb,
        &progress,
    )?;
    bar.finish();
    if a.json {
        println!("{}", json(&result));
    } else {
        print!("{}", format_family(&result));
    }
    Ok(())
}

/// `cloe bench`: step throughput of each configuration, as JSON or a table.
fn bench(a: &args::Bench) -> Result<(), CliError> {
    use cloe_drone::analysis::bench;
    let results = if a.only.is_empty() {
        bench::measure_all(a.reps)
    } else {
        bench::measure_only(&a.only, a.reps).map_err(CliError::Usage)?
    };
    if a.json {
        println!("{}", json(&results));
        return Ok(());
    }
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
    Ok(())
}

/// Runs the parsed command.
fn dispatch(command: Command) -> Result<(), CliError> {
    match command {
        Command::Paper(a) => paper(&a),
        Command::Run(a) => run(&a),
        Command::Defaults(a) => defaults(&a),
        Command::Presets => presets(),
        Command::Cases => cases(),
        Command::Schema(a) => schema(&a),
        Command::Sweep(a) => sweep(&a),
        Command::Family(a) => family(&a),
        Command::Bench(a) => bench(&a),
    }
}

fn main() -> ExitCode {
    let result = match Cli::try_parse() {
        Ok(cli) => dispatch(cli.command),
        // --help, --version and `cloe help`: printed on stdout, success.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => Err(usage_error(&e)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cloe: error: {}", e.to_string().replace('\n', " "));
            ExitCode::from(e.code())
        }
    }
}
