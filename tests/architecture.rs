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
            &["adjoint"],
        ],
    ),
    (
        "inputs",
        &[
            &["reference", "excitation", "noise", "schedule", "wind"],
            &["step"],
            &["latency"],
        ],
    ),
    ("monitor", &[&["theory", "metrics", "alarm", "diagnostics"]]),
    (
        "estimator",
        &[
            &[
                "decay",
                "gauss_newton",
                "stability",
                "information",
                "output_delay",
            ],
            &["update_law"],
            &["gain", "law_validation"],
            &["contract"],
            &["sensitivity", "registry", "kalman_step"],
            &["kalman", "nuisance"],
            &["nuisance_model", "observer"],
            &["nuisance_state"],
            &["filter"],
            &["*"],
        ],
    ),
    (
        "scenario",
        &[
            &["plant", "forecast"],
            &["config"],
            &["prior", "validate", "schema"],
            &["presets"],
        ],
    ),
    (
        "sim",
        &[
            &["world", "history"],
            &["drone"],
            &["forecast", "tape"],
            &["case_run"],
            &["simulation"],
        ],
    ),
    (
        "analysis",
        &[
            &["crlb", "tracking", "bench", "reality", "refine_model"],
            &["refine"],
            &["report"],
            &["sweep", "family_stats"],
            &["family"],
            &["refine_family"],
        ],
    ),
    (
        "output",
        &[
            &["numbers", "csv", "reference"],
            &["tables", "sweep", "family", "tracking", "refine"],
        ],
    ),
    ("wasm", &[&["convert"], &["*"]]),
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
    // Every case builds and its estimator reports the same case, in registry order.
    let mut s = cloe_drone::Scenario::paper();
    s.horizon = 0.01;
    for case in s.cases.all_mut() {
        case.set_enabled(true);
    }
    let sim = cloe_drone::Simulation::new(s).unwrap();
    assert_eq!(sim.cases().len(), infos.len());
    for (run, info) in sim.cases().iter().zip(infos) {
        assert_eq!(run.estimator.info(), info);
    }
}

/// Longest source file allowed (lines), in `src/` and `www/`.
const MAX_FILE_LINES: usize = 600;
/// Longest function allowed (lines from its first to its closing line, nested functions
/// included), in `src/` and `www/`.
const MAX_FUNCTION_LINES: usize = 80;

/// The spans (first line number, length) of the functions of a source text, read by
/// indentation (the formatters, rustfmt and the page's style, close a block at its opening
/// line's indentation): a Rust `fn` with a body; a JS `function`, a method, or an arrow
/// function whose body opens at the end of its line.
fn function_spans(text: &str, js: bool) -> Vec<(usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let indent = |l: &str| l.len() - l.trim_start().len();
    let opens = |l: &str| -> bool {
        let t = l.trim();
        let code = t.split(" //").next().unwrap().trim_end();
        if js {
            let keyword = [
                "if ", "if(", "for ", "for(", "while ", "switch ", "catch", "else", "do ", "try",
                "} ",
            ]
            .iter()
            .any(|k| code.starts_with(k));
            code.ends_with('{')
                && !keyword
                && (code.contains("function")
                    || code.contains("=> {")
                    || (code.ends_with(") {")
                        && !code.contains('=')
                        && !code.starts_with("return")))
        } else {
            let words: Vec<&str> = code.split_whitespace().collect();
            words.iter().position(|w| *w == "fn").is_some_and(|i| {
                words[..i].iter().all(|w| {
                    w.starts_with("pub")
                        || ["const", "async", "unsafe", "extern", "\"C\""].contains(w)
                })
            })
        }
    };
    let mut spans = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if !opens(l) {
            continue;
        }
        let ind = indent(l);
        // A Rust signature may span lines; a declaration without a body ends with `;`.
        let body = lines[i..].iter().position(|s| {
            let s = s.trim_end();
            s.ends_with('{') || s.ends_with(';')
        });
        let Some(b) = body.filter(|b| lines[i + b].trim_end().ends_with('{')) else {
            continue;
        };
        if let Some(end) = lines[i + b + 1..]
            .iter()
            .position(|s| indent(s) == ind && s.trim_start().starts_with('}'))
        {
            spans.push((i + 1, b + end + 2));
        }
    }
    spans
}

/// Every `.rs` file under `src/` and `.js` file of `www/` (not the built `pkg/`, `vendor/`).
fn source_files() -> Vec<std::path::PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    fn walk(p: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(p).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    walk(&root.join("src"), &mut files);
    for e in std::fs::read_dir(root.join("www")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "js") {
            files.push(p);
        }
    }
    files
}

#[test]
fn the_function_span_reader_finds_functions() {
    let rust = "pub fn a(\n    x: u8,\n) -> u8 {\n    x\n}\n\ntrait T {\n    fn b(&self);\n}\n";
    assert_eq!(function_spans(rust, false), vec![(1, 5)]);
    let js = "export function f(a) {\n  if (a) {\n    return 1;\n  }\n  const g = () => {\n    return 2;\n  };\n}\nclass C {\n  m(x) {\n    return x;\n  }\n}\n";
    assert_eq!(function_spans(js, true), vec![(1, 8), (5, 3), (10, 3)]);
}

#[test]
fn no_source_file_over_600_lines_and_no_function_over_80() {
    let mut long = Vec::new();
    let files = source_files();
    assert!(files.len() > 60, "{}", files.len());
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path
            .strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .unwrap()
            .display()
            .to_string();
        let n = text.lines().count();
        if n > MAX_FILE_LINES {
            long.push(format!("{name}: {n} lines"));
        }
        let js = path.extension().is_some_and(|x| x == "js");
        for (line, len) in function_spans(&text, js) {
            if len > MAX_FUNCTION_LINES {
                long.push(format!("{name}:{line}: a function of {len} lines"));
            }
        }
    }
    assert!(long.is_empty(), "too long:\n{}", long.join("\n"));
}
