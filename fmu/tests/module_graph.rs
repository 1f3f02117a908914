//! The crate's modules depend on each other one way: the graph of `crate::` and `super::` paths
//! in `src/**/*.rs` has no cycle.
//!
//! A node is a module at most two levels deep (`fmi::func`, `fmi::instance`, `fmi2::types`,
//! `fmi2`, `description::fmi3`, `variables`, ...); the files below that (`fmi/instance/step.rs`)
//! belong to their node, so a node's own submodules may use each other freely. An edge A -> B is
//! a path in A that names an item of B (`use crate::fmi::func::Func`, `crate::fmi::{func::Func}`,
//! `super::instance::Core`, `$crate::...` in a macro). Comments are not read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Graph = BTreeMap<String, BTreeSet<String>>;

/// The module path of a source file (`fmi/instance/mod.rs` -> `fmi::instance`; `lib.rs` -> ``).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let file = parts.pop().expect("a file");
    let stem = file.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// The node a module belongs to: its first two segments.
fn node_of(module: &[String]) -> String {
    module[..module.len().min(2)].join("::")
}

fn sources(dir: &Path, root: &Path, out: &mut Vec<(Vec<String>, String)>) {
    for entry in std::fs::read_dir(dir).expect("src/ readable") {
        let path = entry.expect("an entry").path();
        if path.is_dir() {
            sources(&path, root, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&path).expect("a source file");
            out.push((module_of(path.strip_prefix(root).expect("under src/")), text));
        }
    }
}

/// The text without `//` comments (doc comments included: an intra-doc link is no dependency).
fn code_of(text: &str) -> String {
    text.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

/// The paths of a `use` tree or expression path starting at `s` (after `crate::` or
/// `super::`): `a::b::C`, `a::{b::C, d}` -> `[a, b, C]`, `[a, d]`.
fn paths(s: &str, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    let mut path = prefix;
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if i < b.len() && b[i] == b'{' {
            i += 1;
            loop {
                i += paths(&s[i..], path.clone(), out);
                while i < b.len() && (b[i].is_ascii_whitespace() || b[i] == b',') {
                    i += 1;
                }
                if i >= b.len() || b[i] == b'}' {
                    return i + 1;
                }
            }
        }
        let start = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'*') {
            i += 1;
        }
        if i > start {
            path.push(s[start..i].to_string());
        }
        if s[i..].starts_with("::") {
            i += 2;
        } else {
            out.push(path);
            return i;
        }
    }
}

/// The graph of the crate at `src`.
fn graph_of(src: &Path) -> Graph {
    let mut files = Vec::new();
    sources(src, src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|(m, _)| m.clone()).collect();
    let mut graph = Graph::new();
    for (module, text) in &files {
        if module.is_empty() {
            continue; // lib.rs declares the modules and re-exports
        }
        let from = node_of(module);
        graph.entry(from.clone()).or_default();
        let code = code_of(text);
        let mut found = Vec::new();
        for (i, _) in code.match_indices("crate::") {
            if i > 0 && (code.as_bytes()[i - 1].is_ascii_alphanumeric() || code.as_bytes()[i - 1] == b'_') {
                continue; // `c3p_crate::`, not ours
            }
            paths(&code[i + "crate::".len()..], Vec::new(), &mut found);
        }
        for (i, _) in code.match_indices("super::") {
            if code[..i].ends_with("super::") {
                continue; // the inner `super::` of `super::super::`, read with the outer one
            }
            let mut rest = &code[i..];
            let mut base = module.clone();
            while let Some(r) = rest.strip_prefix("super::") {
                base.pop();
                rest = r;
            }
            if rest.starts_with('*') {
                continue; // `use super::*` of an inline test module: its own file
            }
            paths(rest, base, &mut found);
        }
        for path in found {
            // the longest prefix that is a module (the rest names an item in it)
            let Some(target) = (1..=path.len()).rev().map(|n| path[..n].to_vec()).find(|p| modules.contains(p)) else {
                continue; // an item of lib.rs (`crate::guid`)
            };
            let to = node_of(&target);
            if to != from {
                graph.get_mut(&from).expect("inserted").insert(to);
            }
        }
    }
    graph
}

/// A cycle of `graph` (`[a, b, a]`), if there is one.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit<'a>(
        n: &'a str,
        g: &'a Graph,
        stack: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(at) = stack.iter().position(|m| *m == n) {
            let mut cycle: Vec<String> = stack[at..].iter().map(|s| s.to_string()).collect();
            cycle.push(n.to_string());
            return Some(cycle);
        }
        if !done.insert(n) {
            return None;
        }
        stack.push(n);
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_modules_of_the_crate_depend_on_each_other_without_a_cycle() {
    let graph = graph_of(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    let listing: String = graph
        .iter()
        .map(|(n, to)| format!("  {n} -> {}\n", to.iter().cloned().collect::<Vec<_>>().join(", ")))
        .collect();
    assert!(graph.contains_key("fmi::func") && graph.contains_key("fmi::instance"), "the graph is read:\n{listing}");
    if let Some(cycle) = find_cycle(&graph) {
        panic!("an import cycle: {}\nthe module graph:\n{listing}", cycle.join(" -> "));
    }
}

#[test]
fn the_check_finds_a_planted_cycle() {
    let dir = std::env::temp_dir().join(format!("c3p-module-graph-{}", std::process::id()));
    let file = |rel: &str, text: &str| {
        let path = dir.join(rel);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    file("lib.rs", "pub mod fmi;\npub mod variables;\n");
    file("fmi/mod.rs", "pub mod func;\npub mod instance;\n");
    file("fmi/func.rs", "use crate::fmi::{instance::Phase, func::X};\n");
    file("fmi/instance/mod.rs", "mod step;\n// use crate::fmi::func::Func; (a comment is no edge)\n");
    file("fmi/instance/step.rs", "use super::super::func::Func;\nuse crate::variables::Field;\n");
    file("variables/mod.rs", "fn f() -> crate::fmi::func::Version { todo!() }\n");
    let graph = graph_of(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    let edges = |n: &str| graph[n].iter().cloned().collect::<Vec<_>>();
    assert_eq!(edges("fmi::func"), ["fmi::instance"]);
    assert_eq!(edges("fmi::instance"), ["fmi::func", "variables"], "from its submodule step.rs");
    assert_eq!(edges("variables"), ["fmi::func"]);
    let cycle = find_cycle(&graph).expect("func <-> instance");
    assert!(cycle.contains(&"fmi::func".to_string()) && cycle.contains(&"fmi::instance".to_string()), "{cycle:?}");
}
