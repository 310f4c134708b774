//! The command line's grammar: one struct per subcommand, whose field doc comments are the
//! lines of its `--help`.

use clap::builder::PossibleValuesParser;
use clap::{Args, Parser, Subcommand};
use cloe_drone::Scenario;
use std::path::PathBuf;

/// Help is wrapped at this width whatever the terminal, so that `cloe help <command>` prints
/// the same text on every machine.
const HELP_WIDTH: usize = 100;

/// Flies the paper's quadcopter and identifies its parameters (the cloe-drone core).
#[derive(Debug, Parser)]
#[command(
    name = "cloe",
    version,
    subcommand_required = true,
    term_width = HELP_WIDTH,
    after_help = "Exit codes: 0 success, 2 usage, 3 invalid scenario, \
                  4 unreadable or unwritable file."
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, in the order `cloe --help` lists them.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The paper's scenario: its three cases, Tables II and III beside the paper's figures.
    #[command(
        after_help = "The paper's figures stand in brackets beside each estimate. \
                      `cloe run --config FILE` runs another scenario."
    )]
    Paper(Paper),
    /// Runs a scenario (a JSON file or a preset) and prints its report.
    // The only command that needs a scenario source: one of --config, --preset.
    #[command(
        mut_group("Source", |g| g.required(true)),
        after_help = "A scenario equal to the paper's also gets the paper's figures in brackets."
    )]
    Run(Run),
    /// Prints a scenario as JSON: the default one, a preset's or a file's with its defaults.
    #[command(after_help = "Without --config or --preset: the default (the paper's) scenario.")]
    Defaults(Defaults),
    /// Lists the preset names, one a line.
    Presets,
    /// Lists the registered cases as JSON (name, what it measures, the paper's figures).
    Cases,
    /// Prints the scenario's JSON Schema: every field's type, default, range and meaning.
    #[command(
        after_help = "The schema states the shape and the simple ranges; `cloe run` also \
                      checks the relations between fields (dt against the stiffest pole, \
                      lower ≤ upper, …)."
    )]
    Schema(Schema),
    /// Runs a scenario for several noise seeds: mean, spread and worst seed of every figure.
    #[command(
        after_help = "Without --config or --preset: the paper's scenario. The seeds run \
                      in parallel, one thread per core; the progress is shown on stderr \
                      when it is a terminal."
    )]
    Sweep(Sweep),
    /// Flies a scenario on drones nobody tuned it for, drawn around the paper's.
    #[command(
        after_help = "Without --config or --preset: the paper's scenario, adapted to each \
                      drone (its prior as the initial estimate). The runs go in parallel, \
                      one thread per core; the progress is shown on stderr when it is a \
                      terminal."
    )]
    Family(Family),
    /// Measures step throughput of the default scenario, each case alone and all together.
    Bench(Bench),
}

/// Where a scenario comes from: a JSON file or a preset, not both.
#[derive(Debug, Args)]
#[group(id = "Source", multiple = false)]
pub struct Source {
    /// Scenario JSON file (missing fields default as in `cloe defaults`).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Named scenario (as listed by `cloe presets`).
    #[arg(long, value_name = "NAME", value_parser = PossibleValuesParser::new(Scenario::PRESETS))]
    pub preset: Option<String>,
}

/// How a run's report is printed and what it adds.
#[derive(Debug, Args)]
pub struct Output {
    /// Print the report as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write the run's decimated time series to FILE as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Add the Cramér–Rao bound (1 σ, %) and each estimate's error in units of it.
    #[arg(long)]
    pub crlb: bool,
    #[command(flatten)]
    pub refine: Refine,
}

/// The batch refine (`--refine`) and its settings (hidden: for measuring them).
#[derive(Debug, Args)]
pub struct Refine {
    /// Refine each Gauss–Newton case's final estimate by a batch output-error fit over the
    /// whole run at full weight (`refined` per case in --json).
    #[arg(long)]
    pub refine: bool,
    /// The refine's window (s) of the initial state's sensitivity (0: the start held).
    #[arg(long, value_name = "S", hide = true)]
    pub refine_window: Option<f64>,
    /// The refine's convergence threshold (step length in the data's metric).
    #[arg(long, value_name = "L", hide = true)]
    pub refine_tol: Option<f64>,
    /// The refine's largest number of trial steps.
    #[arg(long, value_name = "N", hide = true)]
    pub refine_iterations: Option<usize>,
    /// The refine's skipped start (s).
    #[arg(long, value_name = "S", hide = true)]
    pub refine_skip: Option<f64>,
}

impl Refine {
    /// The refine's settings: the defaults, with those given replaced.
    pub fn settings(&self) -> cloe_drone::analysis::refine::RefineSettings {
        let d = cloe_drone::analysis::refine::RefineSettings::default();
        cloe_drone::analysis::refine::RefineSettings {
            max_iterations: self.refine_iterations.unwrap_or(d.max_iterations),
            step_tol: self.refine_tol.unwrap_or(d.step_tol),
            skip: self.refine_skip.unwrap_or(d.skip),
            initial_state_window: self.refine_window.unwrap_or(d.initial_state_window),
        }
    }
}

/// `cloe paper`.
#[derive(Debug, Args)]
pub struct Paper {
    #[command(flatten)]
    pub output: Output,
    /// Not taken: the paper's scenario is fixed (`cloe run --config FILE` runs a file).
    #[arg(long, value_name = "FILE", hide = true)]
    pub config: Option<PathBuf>,
}

/// `cloe run`.
#[derive(Debug, Args)]
pub struct Run {
    #[command(flatten)]
    pub source: Source,
    #[command(flatten)]
    pub output: Output,
}

/// `cloe defaults`.
#[derive(Debug, Args)]
pub struct Defaults {
    #[command(flatten)]
    pub source: Source,
}

/// `cloe schema`.
#[derive(Debug, Args)]
pub struct Schema {
    /// Print the book's scenario reference (Markdown, one table per object) instead.
    #[arg(long)]
    pub markdown: bool,
}

/// `cloe sweep`.
#[derive(Debug, Args)]
pub struct Sweep {
    #[command(flatten)]
    pub source: Source,
    /// Number of noise seeds, 1–10000.
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub seeds: u64,
    /// First noise seed (the seeds are S, S+1, …).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub first: u64,
    /// Add the Cramér–Rao bound and each seed's error in units of it.
    #[arg(long)]
    pub crlb: bool,
    /// Print the statistics as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// `cloe family`.
#[derive(Debug, Args)]
pub struct Family {
    #[command(flatten)]
    pub source: Source,
    /// Number of drones drawn, 1–1000.
    #[arg(long, value_name = "N", default_value_t = 8,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub drones: usize,
    /// Seed of the drones' draw.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Number of noise seeds per drone, 1–10000 [default: 1].
    #[arg(long, value_name = "K",
          value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub seeds: Option<u64>,
    /// First noise seed (the seeds are F, F+1, …).
    #[arg(long, value_name = "F", default_value_t = 1)]
    pub first: u64,
    /// Add each drone's Cramér–Rao bound and each run's error in units of it.
    #[arg(long)]
    pub crlb: bool,
    #[command(flatten)]
    pub refine: Refine,
    /// Fly each drone in a world that is not the model: wind and gusts, quadratic drag, motor
    /// lag, biased sensors, a controller on its measurements (drawn per drone, in the JSON).
    #[arg(long)]
    pub reality: bool,
    /// With --reality: the sensors' latency drawn per drone uniform in [0, S] s (whole steps;
    /// S in [0, 1]; default 0, no latency).
    #[arg(long, value_name = "S", default_value_t = 0.0, requires = "reality")]
    pub reality_delay: f64,
    /// Print the statistics as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// `cloe bench`.
#[derive(Debug, Args)]
pub struct Bench {
    /// Print the measurements as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Timed full runs per configuration (the median is reported), 1–1000.
    #[arg(long, value_name = "N", default_value_t = 5,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub reps: usize,
    /// Only these configurations, comma-separated (e.g. `case1,gn`; `cloe bench` without it
    /// lists them all).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub only: Vec<String>,
}
