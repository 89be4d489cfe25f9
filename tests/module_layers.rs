//! The module layering of `src/`: which top-level module refers to which (`crate::X` in its
//! files, tests included), with no two modules referring to each other, directly or through
//! others, and no module of the planning core referring to one of the service.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Modules that need the `service` feature.
const SERVICE: [&str; 6] = ["app", "auth", "config", "http", "runner", "store"];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Top-level module → the top-level modules its files name as `crate::X`.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let top = top.trim_end_matches(".rs").to_string();
        if top == "lib" || top == "main" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let uses = graph.entry(top.clone()).or_default();
        for (i, _) in text.match_indices("crate::") {
            let name: String = text[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if !name.is_empty() && name != top {
                uses.insert(name);
            }
        }
    }
    graph
}

/// Every module reachable from `from`.
fn reachable(graph: &BTreeMap<String, BTreeSet<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_string()];
    while let Some(m) = stack.pop() {
        for next in graph.get(&m).into_iter().flatten() {
            if seen.insert(next.clone()) {
                stack.push(next.clone());
            }
        }
    }
    seen
}

#[test]
fn no_module_depends_on_itself_through_others() {
    let graph = module_graph();
    let listing: String = graph
        .iter()
        .map(|(m, uses)| {
            format!(
                "{m} -> {}\n",
                uses.iter().cloned().collect::<Vec<_>>().join(" ")
            )
        })
        .collect();
    for module in graph.keys() {
        assert!(
            !reachable(&graph, module).contains(module),
            "{module} reaches itself:\n{listing}"
        );
    }
}

#[test]
fn the_planning_core_refers_to_no_module_of_the_service() {
    let graph = module_graph();
    for (module, uses) in &graph {
        if SERVICE.contains(&module.as_str()) {
            continue;
        }
        let service: Vec<&String> = uses
            .iter()
            .filter(|u| SERVICE.contains(&u.as_str()))
            .collect();
        assert!(service.is_empty(), "{module} refers to {service:?}");
    }
}
