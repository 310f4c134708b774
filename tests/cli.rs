//! The `cloe` command line: outputs, the JSON contract, one-line errors.
// The binary exists natively with the `cli` feature only (the wasm tests build without it).
#![cfg(all(feature = "cli", not(target_arch = "wasm32")))]
#![allow(clippy::needless_range_loop)]

use std::process::Command;

fn cloe(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cloe"))
        .args(args)
        .output()
        .expect("cloe runs")
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("cloe-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn defaults_print_the_default_scenario() {
    let out = cloe(&["defaults"]);
    assert!(out.status.success());
    let s = cloe_drone::Scenario::from_json(&String::from_utf8(out.stdout).unwrap()).unwrap();
    assert_eq!(s, cloe_drone::Scenario::default());
}

#[test]
fn schema_prints_the_scenario_json_schema() {
    let out = cloe(&["schema"]);
    assert!(out.status.success());
    let schema: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(schema, cloe_drone::scenario::schema::json_schema());
    assert_eq!(
        schema["$schema"],
        "https://json-schema.org/draft/2020-12/schema"
    );
    assert_eq!(schema["title"], "Scenario");
    let out = cloe(&["schema", "--markdown"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("\n# Scenario reference\n"), "{text}");
}

#[test]
fn run_json_has_the_documented_fields_and_csv_is_written() {
    let cfg = temp_file("short.json", r#"{"horizon": 2, "seed": 3}"#);
    let csv = cfg.with_extension("csv");
    let out = cloe(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for (i, c) in cases.iter().enumerate() {
        assert_eq!(c["case"].as_u64().unwrap(), i as u64 + 1);
        for (key, len) in [
            ("theta_true", 9),
            ("theta_hat", 9),
            ("theta_err_pct", 9),
            ("mean_abs_error", 6),
            ("rms_error_vs_truth", 6),
        ] {
            let a = c[key].as_array().unwrap_or_else(|| panic!("{key}"));
            assert_eq!(a.len(), len, "{key}");
            assert!(a.iter().all(|v| v.as_f64().unwrap().is_finite()), "{key}");
        }
        assert_eq!(c["diverged"], serde_json::Value::Bool(false));
    }
    assert_eq!(doc["scenario"]["seed"].as_u64(), Some(3));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // Units in the names, the angles as roll/pitch/yaw (no clash with the parameters θ_k),
    // times with the decimals of dt.
    assert!(lines[0].starts_with("t_s,x_true_m,"), "{}", lines[0]);
    assert!(lines[0].contains(",pitch_true_rad,") && lines[0].contains(",case1_theta1,"));
    assert!(!lines[0].contains("theta_true"));
    assert!(
        lines
            .iter()
            .skip(1)
            .all(|l| l.split(',').next().unwrap().len() <= 8),
        "{}",
        lines[40]
    );
    // 2 s at dt = 1 ms, one row every 20 steps, plus the header and the final sample.
    assert_eq!(lines.len(), 1 + 101);
    assert_eq!(lines[1].split(',').count(), lines[0].split(',').count());
}

#[test]
fn paper_prints_both_tables_beside_the_paper() {
    let out = cloe(&["paper"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Table II"));
    assert!(text.contains("Table III"));
    // The paper's Case 1 θ̂1 and Case 3 e1 appear in brackets.
    assert!(text.contains("[      1.7884]"));
    assert!(text.contains("[  0.1340]"));
}

#[test]
fn errors_are_one_line_with_their_exit_code() {
    let bad = temp_file(
        "bad.json",
        r#"{"cases": {"admittance": {"lambda2": [20, 2, 2, 2, 2, 2]}}}"#,
    );
    let missing = std::env::temp_dir().join("cloe-no-such-file.json");
    // Exit codes: 2 usage, 3 invalid scenario, 4 unreadable file.
    let cases: Vec<(Vec<&str>, i32)> = vec![
        (vec!["run", "--config", bad.to_str().unwrap()], 3),
        (vec!["run", "--config", missing.to_str().unwrap()], 4),
        (vec!["run"], 2),
        (vec!["run", "--config"], 2),
        (vec!["frobnicate"], 2),
        (vec![], 2),
        (vec!["paper", "--bogus"], 2),
    ];
    for (args, code) in cases {
        let out = cloe(&args);
        assert_eq!(out.status.code(), Some(code), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("cloe: error: "), "{err}");
        assert!(out.stdout.is_empty());
    }
    let out = cloe(&["run", "--config", bad.to_str().unwrap()]);
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("cases.admittance.lambda2[0]")
    );
}

#[test]
fn presets_are_listed_and_runnable() {
    let out = cloe(&["presets"]);
    assert!(out.status.success());
    let names: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(
        names,
        cloe_drone::Scenario::PRESETS.map(String::from).to_vec()
    );
    let out = cloe(&["run", "--preset", "case2", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["cases"].as_array().unwrap().len(), 1);
    assert_eq!(doc["cases"][0]["case"].as_u64(), Some(2));
    assert!(
        doc["cases"][0]["excitation"]["excited"]
            .as_array()
            .is_some()
    );
    assert!(doc["peaks"]["input"][0].as_f64().unwrap() > 5.0);
    let out = cloe(&["defaults", "--preset", "nine"]);
    let s = cloe_drone::Scenario::from_json(&String::from_utf8(out.stdout).unwrap()).unwrap();
    assert_eq!(s, cloe_drone::Scenario::all_nine());
    for args in [
        vec!["run", "--preset", "bogus"],
        vec!["run", "--preset", "case1", "--config", "x.json"],
    ] {
        let out = cloe(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(
            String::from_utf8(out.stderr)
                .unwrap()
                .trim_end()
                .lines()
                .count(),
            1
        );
    }
}

#[test]
fn crlb_adds_the_bound_and_the_efficiency() {
    let cfg = temp_file("crlb.json", r#"{"horizon": 10, "seed": 2}"#);
    let out = cloe(&["run", "--config", cfg.to_str().unwrap(), "--json", "--crlb"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for c in doc["cases"].as_array().unwrap() {
        let b = c["crlb_pct"].as_array().expect("crlb_pct");
        let e = c["efficiency"].as_array().expect("efficiency");
        assert_eq!((b.len(), e.len()), (9, 9));
        // ψ ≡ 0: θ5…θ7 are not identifiable; θ1 is, with a positive bound.
        for k in 4..7 {
            assert!(b[k].is_null() && e[k].is_null(), "θ{}: {}", k + 1, b[k]);
        }
        assert!(b[0].as_f64().unwrap() > 0.0 && e[0].as_f64().unwrap() >= 0.0);
    }
    // Without --crlb the fields are absent.
    let out = cloe(&["run", "--config", cfg.to_str().unwrap(), "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(doc["cases"][0].get("crlb_pct").is_none());
    let text = cloe(&["run", "--config", cfg.to_str().unwrap(), "--crlb"]);
    assert!(
        String::from_utf8(text.stdout)
            .unwrap()
            .contains("Cramér–Rao bound")
    );
}

/// `--refine` adds each Gauss–Newton case's refined estimate (with its σ, convergence and J,
/// and with `--crlb` its efficiency) to `--json` and the "Refined" table to the text.
#[test]
fn refine_adds_the_refined_estimates() {
    let cfg = temp_file("refine.json", r#"{"horizon": 3, "seed": 2}"#);
    let scenario = cloe_drone::Scenario::robust();
    let mut s: serde_json::Value = serde_json::to_value(&scenario).unwrap();
    s["horizon"] = 3.0.into();
    std::fs::write(&cfg, s.to_string()).unwrap();
    let args = [
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--refine",
        "--crlb",
    ];
    let out = cloe(&[&args[..], &["--json"]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for c in doc["cases"].as_array().unwrap() {
        let r = &c["refined"];
        for key in ["theta_hat", "sd", "theta_err_pct", "efficiency"] {
            assert_eq!(r[key].as_array().map(Vec::len), Some(9), "{key}: {r}");
        }
        assert!(
            r["iterations"].is_u64() && r["converged"].is_boolean(),
            "{r}"
        );
        let (before, after) = (r["cost_before"].as_f64(), r["cost_after"].as_f64());
        assert!(after.unwrap() <= before.unwrap(), "{r}");
    }
    let text = String::from_utf8(cloe(&args).stdout).unwrap();
    assert!(text.contains("Refined:"), "{text}");
    // Without --refine the field is absent.
    let cfg2 = temp_file("norefine.json", r#"{"horizon": 1}"#);
    let out = cloe(&["run", "--config", cfg2.to_str().unwrap(), "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(doc["cases"][0].get("refined").is_none());
}

/// Each command's options, as its `--help` must list them (and no other command's).
const OPTIONS: [(&str, &[&str]); 9] = [
    ("paper", &["--json", "--csv", "--crlb", "--refine"]),
    (
        "run",
        &[
            "--config", "--preset", "--json", "--csv", "--crlb", "--refine",
        ],
    ),
    ("defaults", &["--config", "--preset"]),
    ("presets", &[]),
    ("cases", &[]),
    ("schema", &["--markdown"]),
    (
        "sweep",
        &[
            "--config", "--preset", "--seeds", "--first", "--crlb", "--json",
        ],
    ),
    (
        "family",
        &[
            "--config",
            "--preset",
            "--drones",
            "--seed",
            "--seeds",
            "--first",
            "--crlb",
            "--refine",
            "--reality",
            "--reality-delay",
            "--json",
        ],
    ),
    ("bench", &["--json", "--reps", "--only"]),
];

/// The `--long` options of a help text's option lines (those that begin with `-`).
fn listed_options(help: &str) -> Vec<String> {
    let mut found: Vec<String> = help
        .lines()
        .map(str::trim_start)
        .filter(|l| l.starts_with('-'))
        .filter_map(|l| l.split([' ', ',']).find(|w| w.starts_with("--")))
        .map(str::to_string)
        .filter(|o| o != "--help" && o != "--version")
        .collect();
    found.dedup();
    found
}

#[test]
fn each_command_help_lists_its_options_and_exits_0() {
    for (command, options) in OPTIONS {
        let out = cloe(&[command, "--help"]);
        assert_eq!(out.status.code(), Some(0), "{command}");
        let help = String::from_utf8(out.stdout).unwrap();
        assert!(help.contains(&format!("Usage: cloe {command}")), "{help}");
        assert_eq!(listed_options(&help), options.to_vec(), "{command}: {help}");
        // Every option's line says what it does.
        for line in help.lines().filter(|l| l.trim_start().starts_with("--")) {
            assert!(
                line.split("  ").filter(|w| !w.is_empty()).count() >= 2,
                "{line}"
            );
        }
        // `cloe help COMMAND` prints the same text.
        let again = cloe(&["help", command]);
        assert_eq!(again.status.code(), Some(0), "help {command}");
        assert_eq!(String::from_utf8(again.stdout).unwrap(), help);
    }
    let help = cloe(&["sweep", "--help"]).stdout;
    let help = String::from_utf8(help).unwrap();
    assert!(
        help.contains("1–10000") && help.contains("[default: 10]"),
        "{help}"
    );
}

#[test]
fn top_level_help_and_version_exit_0() {
    for args in [vec!["--help"], vec!["help"], vec!["-h"]] {
        let out = cloe(&args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        let help = String::from_utf8(out.stdout).unwrap();
        for (command, _) in OPTIONS {
            assert!(help.contains(&format!("  {command} ")), "{command}: {help}");
        }
        assert!(help.contains("Exit codes: 0 success, 2 usage"), "{help}");
        assert!(out.stderr.is_empty());
    }
    let out = cloe(&["--version"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8(out.stdout).unwrap().starts_with("cloe "));
}

#[test]
fn help_does_not_depend_on_the_terminal_width() {
    let help = |columns: &str| {
        Command::new(env!("CARGO_BIN_EXE_cloe"))
            .args(["help", "family"])
            .env("COLUMNS", columns)
            .output()
            .expect("cloe runs")
            .stdout
    };
    let wide = help("250");
    assert_eq!(help("40"), wide);
    assert!(
        String::from_utf8(wide)
            .unwrap()
            .lines()
            .all(|l| l.chars().count() <= 100)
    );
}

/// Runs `cloe args`, expecting a usage error: exit 2, nothing on stdout, one line on stderr
/// beginning `cloe: error:`; returns that line.
fn usage_error(args: &[&str]) -> String {
    let out = cloe(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    assert!(out.stdout.is_empty(), "{args:?}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.starts_with("cloe: error: "), "{err}");
    err
}

#[test]
fn an_unknown_option_exits_2_naming_it() {
    for args in [
        vec!["paper", "--bogus"],
        vec!["sweep", "--bogus"],
        vec!["family", "--bogus", "3"],
        vec!["presets", "--bogus"],
        vec!["bench", "--json", "--bogus"],
    ] {
        let err = usage_error(&args);
        assert!(err.contains("'--bogus'"), "{err}");
    }
    // An option of another command is unknown here.
    assert!(usage_error(&["paper", "--preset", "robust"]).contains("'--preset'"));
    assert!(usage_error(&["bench", "--seeds", "2"]).contains("'--seeds'"));
    assert!(usage_error(&["frobnicate"]).contains("'frobnicate'"));
}

#[test]
fn out_of_range_and_malformed_numbers_exit_2_naming_the_range() {
    for (args, range) in [
        (vec!["bench", "--reps", "0"], "1..=1000"),
        (vec!["bench", "--reps", "1001"], "1..=1000"),
        (vec!["sweep", "--seeds", "0"], "1..=10000"),
        (vec!["family", "--seeds", "10001"], "1..=10000"),
        (vec!["family", "--drones", "0"], "1..=1000"),
    ] {
        let err = usage_error(&args);
        assert!(err.contains(range) && err.contains(args[1]), "{err}");
    }
    // The message names the option, or the value taken for an option (`-1`).
    for (args, named) in [
        (vec!["bench", "--reps", "x"], "'--reps <N>'"),
        (vec!["family", "--seed", "-1"], "'-1'"),
        (vec!["sweep", "--first", "1.5"], "'--first <S>'"),
        (vec!["sweep", "--seeds"], "'--seeds <N>'"),
    ] {
        let err = usage_error(&args);
        assert!(err.contains(named), "{err}");
    }
}

#[test]
fn config_with_preset_exits_2() {
    let cfg = temp_file("either.json", r#"{"horizon": 1}"#);
    let cfg = cfg.to_str().unwrap();
    for command in ["run", "defaults", "sweep", "family"] {
        let err = usage_error(&[command, "--config", cfg, "--preset", "paper"]);
        assert!(
            err.contains("--config") && err.contains("--preset"),
            "{err}"
        );
    }
    assert!(usage_error(&["paper", "--config", cfg]).contains("takes no --config"));
}

#[test]
fn progress_is_silent_when_stderr_is_a_file() {
    let cfg = temp_file("quiet.json", r#"{"horizon": 1}"#);
    let cfg = cfg.to_str().unwrap();
    for (name, args) in [
        ("sweep", vec!["sweep", "--config", cfg, "--seeds", "3"]),
        ("family", vec!["family", "--config", cfg, "--drones", "2"]),
        ("crlb", vec!["run", "--config", cfg, "--crlb"]),
    ] {
        let path =
            std::env::temp_dir().join(format!("cloe-cli-{}-{name}.stderr", std::process::id()));
        let file = std::fs::File::create(&path).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_cloe"))
            .args(&args)
            .stderr(file)
            .output()
            .expect("cloe runs");
        assert!(out.status.success(), "{args:?}");
        assert!(!out.stdout.is_empty(), "{args:?}");
        let err = std::fs::read_to_string(&path).unwrap();
        assert!(!err.contains('\r'), "{args:?}: {err:?}");
        assert!(err.is_empty(), "{args:?}: {err:?}");
        std::fs::remove_file(&path).unwrap();
    }
}

/// `cloe family --reality`: the drones fly in drawn worlds, stated in the text and given per
/// drone in the JSON; the same drones as without it.
#[test]
fn a_reality_family_says_so_and_gives_each_drones_world() {
    let args = ["family", "--drones", "1", "--config"];
    let cfg = temp_file("reality-short.json", r#"{"horizon": 5}"#);
    let cfg = cfg.to_str().unwrap();
    let text = cloe(&[&args[..], &[cfg, "--reality"]].concat());
    assert_eq!(text.status.code(), Some(0));
    assert!(
        String::from_utf8(text.stdout)
            .unwrap()
            .contains("in a world that is not the model")
    );
    let json = |extra: &[&str]| {
        let out = cloe(&[&args[..], &[cfg, "--json"], extra].concat());
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (real, plain) = (json(&["--reality"]), json(&[]));
    let member = &real["members"][0];
    assert_eq!(member["reality"]["feedback"], "measured");
    assert!(member["reality"]["wind"]["mean"].is_array());
    assert_eq!(member["drone"], plain["members"][0]["drone"]);
    assert!(plain["members"][0].get("reality").is_none());
    assert!(
        member["reality"].get("delay").is_none(),
        "no latency unless asked"
    );
    // With a latency range, each drone's drawn latency, the other deviations as they were.
    let late = json(&["--reality", "--reality-delay", "0.005"]);
    let delay = late["members"][0]["reality"]["delay"].as_f64().unwrap();
    assert!(delay > 0.0 && delay <= 0.005, "{delay}");
    assert_eq!(
        late["members"][0]["reality"]["wind"],
        member["reality"]["wind"]
    );
    let bad = cloe(&[&args[..], &[cfg, "--reality", "--reality-delay", "2"]].concat());
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8(bad.stderr)
            .unwrap()
            .contains("--reality-delay")
    );
}
