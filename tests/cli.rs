//! The `cloe` command line: outputs, the JSON contract, one-line errors.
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
