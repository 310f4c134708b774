//! The book's generated references are current: the scenario reference
//! (`docs/src/reference-scenario.md`, `cloe schema --markdown`) and the command-line
//! reference (`docs/src/reference-cli.md`, every command's `cloe help`). Each test regenerates
//! its chapter and fails if the committed one differs; `CLOE_BLESS=1 cargo test --test
//! reference` writes them.
// The binary exists natively with the `cli` feature only (the wasm tests build without it).
#![cfg(all(feature = "cli", not(target_arch = "wasm32")))]

use std::path::PathBuf;
use std::process::Command;

/// The command that rewrites both chapters.
const REGENERATE: &str = "CLOE_BLESS=1 cargo test --test reference";

/// What `cloe ARGS` prints on stdout (it must succeed).
fn cloe(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_cloe"))
        .args(args)
        .output()
        .expect("cloe runs");
    assert!(
        out.status.success(),
        "cloe {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// Compares the chapter `name` under docs/src with `generated`, or writes it under
/// `CLOE_BLESS`.
fn check_chapter(name: &str, generated: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("docs/src")
        .join(name);
    if std::env::var_os("CLOE_BLESS").is_some() {
        std::fs::write(&path, generated).expect("chapter written");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(generated.lines().count()));
        panic!(
            "docs/src/{name} is not what its generator prints now (first difference at line {}); \
             regenerate it with `{REGENERATE}`",
            line + 1
        );
    }
}

#[test]
fn scenario_reference_is_current() {
    check_chapter("reference-scenario.md", &cloe(&["schema", "--markdown"]));
}

/// The command names of `cloe help`'s "Commands:" list, without `help` itself.
fn commands(top: &str) -> Vec<String> {
    top.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// The command-line reference: `cloe help`, then `cloe help <command>` for each command.
fn cli_reference() -> String {
    let top = cloe(&["help"]);
    let mut out = format!(
        "<!-- Generated from `cloe help` and `cloe help <command>` by tests/reference.rs: do \
         not edit. Regenerate with `{REGENERATE}`. -->\n\n\
         # Command-line reference\n\n\
         Every command's help as `cloe help <command>` prints it (the same text as `cloe \
         <command> --help`). [The command line](cli.md) describes what the commands print.\n\n\
         ## cloe\n\n```text\n{top}```\n"
    );
    for c in commands(&top) {
        let help = cloe(&["help", &c]);
        out.push_str(&format!("\n## cloe {c}\n\n```text\n{help}```\n"));
    }
    out
}

#[test]
fn cli_reference_is_current() {
    let text = cli_reference();
    for c in [
        "paper", "run", "defaults", "schema", "sweep", "family", "bench",
    ] {
        assert!(text.contains(&format!("\n## cloe {c}\n")), "{c}");
    }
    check_chapter("reference-cli.md", &text);
}
