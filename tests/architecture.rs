//! The architecture as tests: the crate's folders form layers, so do the modules inside each
//! folder, there is no import cycle between modules (ARCHITECTURE.md), and the case registry
//! is consistent.

use cloe_drone::estimator::{Cases, MAX_THEORY, case_infos};
use std::collections::BTreeMap;
use std::path::Path;

/// The folders of `src/` (and the top-level `error.rs`) as layers, lowest first: a module may
/// use modules of its own folder or of a lower layer only.
const FOLDERS: &[&str] = &[
    "error",
    "model",
    "inputs",
    "monitor",
    "estimator",
    "scenario",
    "sim",
    "analysis",
    "output",
    "wasm",
];

/// The modules inside each folder as layers, lowest first. `*` stands for every module of the
/// folder not named (the estimator's cases, so that a new case needs no line here). A folder's
/// `mod.rs` declares and re-exports its modules and may use any of them; a module uses its
/// folder's items by their module's path (`super::contract::Build`), except the estimator's
/// `registry`, which implements the `Cases` that the folder's `registry!` call generates.
const MODULES: &[(&str, &[&[&str]])] = &[
    ("error", &[&["error"]]),
    (
        "model",
        &[
            &["quadcopter", "jet", "integrator"],
            &["paper", "controller"],
            &["ad"],
        ],
    ),
    (
        "inputs",
        &[&["reference", "excitation", "noise", "schedule"], &["step"]],
    ),
    ("monitor", &[&["theory", "metrics", "alarm"]]),
    (
        "estimator",
        &[
            &["decay", "gauss_newton"],
            &["update_law"],
            &["gain", "law_validation"],
            &["contract"],
            &["sensitivity", "registry"],
            &["filter", "kalman"],
            &["*"],
        ],
    ),
    (
        "scenario",
        &[
            &["plant", "forecast"],
            &["config"],
            &["prior", "validate"],
            &["presets"],
        ],
    ),
    ("sim", &[&["drone"], &["forecast"], &["simulation"]]),
    (
        "analysis",
        &[
            &["crlb", "tracking", "bench"],
            &["report"],
            &["sweep", "family"],
        ],
    ),
    ("output", &[&["text", "csv"], &["tracking"]]),
    ("wasm", &[&["*"]]),
];

fn folder_layer(folder: &str) -> usize {
    FOLDERS
        .iter()
        .position(|f| *f == folder)
        .unwrap_or_else(|| panic!("folder `{folder}` is in no layer of FOLDERS"))
}

/// The layer of `module` inside `folder` (`mod` is above every other).
fn module_layer(folder: &str, module: &str) -> usize {
    let layers = MODULES
        .iter()
        .find(|(f, _)| *f == folder)
        .unwrap_or_else(|| panic!("folder `{folder}` has no entry in MODULES"))
        .1;
    if module == "mod" {
        return layers.len();
    }
    layers
        .iter()
        .position(|l| l.contains(&module))
        .or_else(|| layers.iter().position(|l| l.contains(&"*")))
        .unwrap_or_else(|| panic!("module `{folder}/{module}` is in no layer of MODULES"))
}

/// A module of the crate: its folder and its file's stem (`mod` for a folder's `mod.rs`).
type Module = (String, String);

/// The modules of `src/`, each with the modules its code uses (`crate::folder::module::…`,
/// `super::module::…`; a use of a folder's re-export `crate::folder::Item` counts as a use
/// of the folder's `mod`), outside comments and unit tests.
fn module_graph() -> BTreeMap<Module, Vec<Module>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files: Vec<Module> = Vec::new();
    for entry in std::fs::read_dir(&src).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_stem().unwrap().to_str().unwrap().to_string();
        if p.is_dir() && name != "bin" {
            for f in std::fs::read_dir(&p).unwrap() {
                let f = f.unwrap().path();
                assert!(f.is_file(), "{f:?}: one folder level only");
                files.push((
                    name.clone(),
                    f.file_stem().unwrap().to_str().unwrap().into(),
                ));
            }
        } else if name != "lib" && name != "bin" {
            files.push((name.clone(), name));
        }
    }
    let is_module = |folder: &str, m: &str| files.iter().any(|(f, n)| f == folder && n == m);
    let mut graph = BTreeMap::new();
    for (folder, name) in &files {
        let path = if folder == name {
            src.join(format!("{name}.rs"))
        } else {
            src.join(folder).join(format!("{name}.rs"))
        };
        let mut deps = Vec::new();
        let text = std::fs::read_to_string(&path).unwrap();
        // Unit tests (`#[cfg(test)] mod tests`, at a file's end) are not part of the layers.
        let code_part = text.split("#[cfg(test)]").next().unwrap();
        for line in code_part.lines() {
            let code = line.split("//").next().unwrap();
            let word = |s: &str| -> String {
                s.chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect()
            };
            for part in code.split("crate::").skip(1) {
                let f = word(part);
                assert!(
                    !f.is_empty(),
                    "write `crate::folder::module::Item`, not `crate::{{…}}`, so the layers can be read: {line}"
                );
                let rest = part[f.len()..].strip_prefix("::").unwrap_or("");
                let m = word(rest);
                if is_module(&f, &m) {
                    deps.push((f, m));
                } else if is_module(&f, &f) {
                    deps.push((f.clone(), f));
                } else {
                    deps.push((f, "mod".to_string()));
                }
            }
            for part in code.split("super::").skip(1) {
                let m = word(part);
                let target = if is_module(folder, &m) {
                    m
                } else {
                    "mod".into()
                };
                deps.push((folder.clone(), target));
            }
        }
        deps.retain(|d| d != &(folder.clone(), name.clone()));
        deps.sort();
        deps.dedup();
        graph.insert((folder.clone(), name.clone()), deps);
    }
    graph
}

#[test]
fn folders_and_modules_use_only_their_own_or_lower_layers() {
    let graph = module_graph();
    assert!(graph.len() >= 40, "{graph:?}");
    let mut upward = Vec::new();
    for ((folder, m), deps) in &graph {
        for (df, dm) in deps {
            let registry =
                (folder.as_str(), m.as_str(), dm.as_str()) == ("estimator", "registry", "mod");
            if folder_layer(df) > folder_layer(folder)
                || (df == folder && module_layer(df, dm) > module_layer(folder, m) && !registry)
            {
                upward.push(format!("`{folder}/{m}` uses `{df}/{dm}`"));
            }
        }
    }
    assert!(
        upward.is_empty(),
        "upward imports (a module of its folder's `mod` uses `super::module::Item`):\n{}",
        upward.join("\n")
    );
}

#[test]
fn src_has_at_most_twelve_top_level_entries() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let entries: Vec<_> = std::fs::read_dir(src)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(entries.len() <= 12, "{entries:?}");
}

#[test]
fn there_is_no_import_cycle() {
    let graph = module_graph();
    // Depth-first search with colours: 1 = on the stack, 2 = done. Uses of a folder's `mod`
    // (its re-exports) are not followed: `mod` declares every module of its folder.
    fn visit(
        m: &Module,
        g: &BTreeMap<Module, Vec<Module>>,
        colour: &mut BTreeMap<Module, u8>,
        path: &mut Vec<String>,
    ) {
        match colour.get(m) {
            Some(2) => return,
            Some(1) => panic!("import cycle: {} → {}/{}", path.join(" → "), m.0, m.1),
            _ => {}
        }
        colour.insert(m.clone(), 1);
        path.push(format!("{}/{}", m.0, m.1));
        for d in g.get(m).into_iter().flatten().filter(|d| d.1 != "mod") {
            visit(d, g, colour, path);
        }
        path.pop();
        colour.insert(m.clone(), 2);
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
