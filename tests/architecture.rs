//! The architecture as tests: the crate's top-level modules form layers without import
//! cycles (ARCHITECTURE.md), and the case registry is consistent.

use cloe_drone::estimator::{Cases, MAX_THEORY, case_infos};
use std::collections::BTreeMap;
use std::path::Path;

/// The layers of ARCHITECTURE.md, lowest first: a module may use modules of its own or a
/// lower layer only.
const LAYERS: &[&[&str]] = &[
    &["error", "quadcopter", "paper", "jet", "integrator", "noise"],
    &["reference", "excitation", "controller", "ad", "schedule"],
    &["monitor", "metrics", "alarm"],
    &["estimator"],
    &["scenario"],
    &["plant"],
    &["simulation", "crlb", "forecast"],
    &["report", "sweep", "family", "tracking"],
    &["output", "bench"],
    &["wasm"],
];

fn layer_of(module: &str) -> usize {
    LAYERS
        .iter()
        .position(|l| l.contains(&module))
        .unwrap_or_else(|| panic!("module `{module}` is in no layer of LAYERS"))
}

/// Top-level modules a source text uses through `crate::…`, outside comments.
fn uses_in(text: &str, out: &mut Vec<String>) {
    for line in text.lines() {
        let code = line.split("//").next().unwrap();
        for part in code.split("crate::").skip(1) {
            let name: String = part
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            assert!(
                !name.is_empty(),
                "write `crate::module::Item`, not `crate::{{…}}`, so the layers can be read: {line}"
            );
            out.push(name);
        }
    }
}

/// [`uses_in`] over every file of `path` (a file or a directory, recursively).
fn uses(path: &Path, out: &mut Vec<String>) {
    if path.is_dir() {
        for entry in std::fs::read_dir(path).unwrap() {
            uses(&entry.unwrap().path(), out);
        }
    } else {
        uses_in(&std::fs::read_to_string(path).unwrap(), out);
    }
}

fn module_graph() -> BTreeMap<String, Vec<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut graph = BTreeMap::new();
    for entry in std::fs::read_dir(&src).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_stem().unwrap().to_str().unwrap().to_string();
        if name == "lib" || name == "bin" {
            continue;
        }
        let mut deps = Vec::new();
        uses(&p, &mut deps);
        deps.retain(|d| *d != name);
        deps.sort();
        deps.dedup();
        graph.insert(name, deps);
    }
    graph
}

#[test]
fn modules_use_only_their_own_or_lower_layers() {
    let graph = module_graph();
    assert!(graph.len() >= 15, "{graph:?}");
    for (m, deps) in &graph {
        for d in deps {
            assert!(
                layer_of(d) <= layer_of(m),
                "`{m}` (layer {}) uses `{d}` (layer {}): an upward import",
                layer_of(m),
                layer_of(d)
            );
        }
    }
}

#[test]
fn there_is_no_import_cycle() {
    let graph = module_graph();
    // Depth-first search with colours: 1 = on the stack, 2 = done.
    fn visit(
        m: &str,
        g: &BTreeMap<String, Vec<String>>,
        colour: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) {
        match colour.get(m) {
            Some(2) => return,
            Some(1) => panic!("import cycle: {} → {m}", path.join(" → ")),
            _ => {}
        }
        colour.insert(m.to_string(), 1);
        path.push(m.to_string());
        for d in g.get(m).into_iter().flatten() {
            visit(d, g, colour, path);
        }
        path.pop();
        colour.insert(m.to_string(), 2);
    }
    let mut colour = BTreeMap::new();
    for m in graph.keys() {
        visit(m, &graph, &mut colour, &mut Vec::new());
    }
}

#[test]
fn the_registry_is_consistent() {
    let infos = case_infos();
    assert_eq!(infos.len(), Cases::COUNT);
    let cases = Cases::default();
    for (i, info) in infos.iter().enumerate() {
        assert_eq!(info.key, Cases::KEYS[i], "JSON key of case {}", info.number);
        assert_eq!(cases.all()[i].info(), *info);
        if i > 0 {
            assert!(info.number > infos[i - 1].number, "case numbers ascend");
        }
        assert!(infos[..i].iter().all(|o| o.label != info.label));
        assert_eq!(info.theory.first(), Some(&"lyapunov"));
        assert!(info.theory.len() <= MAX_THEORY);
        assert!(info.cost > 0);
    }
    // Every default case builds and its estimator reports the same case.
    let mut s = cloe_drone::Scenario::paper();
    s.horizon = 0.01;
    let sim = cloe_drone::Simulation::new(s).unwrap();
    for (run, info) in sim.cases().iter().zip(infos) {
        assert_eq!(run.estimator.info(), info);
    }
}
