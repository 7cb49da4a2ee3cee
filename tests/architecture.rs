//! The core's module graph is the one ARCHITECTURE.md documents, and it has no cycle.
//!
//! Reads the "Modules (core)" table and every source file under `src/`: each module's `crate::`
//! paths outside comments and unit tests must name exactly the core modules of its row.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Module → the core modules its row in ARCHITECTURE.md names (parenthesised notes dropped).
fn documented() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(repo().join("ARCHITECTURE.md")).unwrap();
    let table = text
        .split("## Modules (core)")
        .nth(1)
        .expect("ARCHITECTURE.md has a \"Modules (core)\" section");
    let rows: Vec<(String, String)> = table
        .lines()
        .take_while(|l| !l.starts_with("## "))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let name = cells.get(1)?.strip_prefix('`')?.strip_suffix('`')?;
            Some((name.to_string(), cells.get(3)?.to_string()))
        })
        .collect();
    let names: BTreeSet<String> = rows.iter().map(|(n, _)| n.clone()).collect();
    rows.into_iter()
        .map(|(name, deps)| {
            let mut plain = String::new();
            let mut depth = 0;
            for ch in deps.chars() {
                match ch {
                    '(' => depth += 1,
                    ')' => depth -= 1,
                    _ if depth == 0 => plain.push(ch),
                    _ => {}
                }
            }
            let deps = plain
                .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .filter(|w| names.contains(*w))
                .map(str::to_string)
                .collect();
            (name, deps)
        })
        .collect()
}

/// The `crate::x` paths of a source text, outside comments and the unit-test module.
fn crate_paths(text: &str) -> BTreeSet<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut found = BTreeSet::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or("");
        for (i, _) in line.match_indices("crate::") {
            let rest = &line[i + "crate::".len()..];
            let word: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            // The crate root re-exports `Plan`, `Frame` and `ObjectFrame` from `frame`, and
            // `Beta`, `Boost`, `Event` from `kinematics`.
            let module = match word.as_str() {
                "Plan" | "Frame" | "ObjectFrame" => "frame".to_string(),
                "Beta" | "Boost" | "Event" => "kinematics".to_string(),
                _ => word,
            };
            if !module.is_empty() {
                found.insert(module);
            }
        }
        // `use crate::{a, b}` groups.
        if let Some(group) = line.trim_start().strip_prefix("use crate::{") {
            for w in group.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                if !w.is_empty() && w.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
                    found.insert(w.to_string());
                }
            }
        }
    }
    found
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Module → the core modules its sources use.
fn actual(modules: &BTreeSet<String>) -> BTreeMap<String, BTreeSet<String>> {
    let src = repo().join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut uses: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        let entry = uses.entry(module.clone()).or_default();
        for m in crate_paths(&text) {
            if m != module && modules.contains(&m) {
                entry.insert(m);
            }
        }
    }
    uses
}

#[test]
fn core_modules_depend_on_what_architecture_md_says() {
    let doc = documented();
    assert!(doc.len() >= 10, "the table lists {} modules", doc.len());
    let names: BTreeSet<String> = doc.keys().cloned().collect();
    let uses = actual(&names);
    let undocumented: Vec<&String> = uses.keys().filter(|m| !doc.contains_key(*m)).collect();
    assert!(
        undocumented.is_empty(),
        "core modules missing from ARCHITECTURE.md: {undocumented:?}"
    );
    let mut wrong = Vec::new();
    for (m, deps) in &doc {
        let used = uses.get(m).cloned().unwrap_or_default();
        if &used != deps {
            wrong.push(format!(
                "{m}: ARCHITECTURE.md says {deps:?}, the sources use {used:?}"
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_documented_module_graph_has_no_cycle() {
    let doc = documented();
    // Kahn's algorithm: repeatedly remove modules whose dependencies are all removed.
    let mut left = doc.clone();
    while !left.is_empty() {
        let ready: Vec<String> = left
            .iter()
            .filter(|(_, deps)| deps.iter().all(|d| !left.contains_key(d)))
            .map(|(m, _)| m.clone())
            .collect();
        assert!(
            !ready.is_empty(),
            "the module graph has a cycle among {:?}",
            left.keys()
        );
        for m in ready {
            left.remove(&m);
        }
    }
}

#[test]
fn the_source_reader_finds_paths_and_skips_comments_and_tests() {
    let text = "use crate::camera::Camera;\nuse crate::{mesh::Mesh, scene};\n\
                // crate::raster in a comment\nfn f() { crate::Plan::try_new; }\n\
                #[cfg(test)]\nmod tests { use crate::trace; }\n";
    let found = crate_paths(text);
    let expected: BTreeSet<String> = ["camera", "mesh", "scene", "frame"]
        .into_iter()
        .map(String::from)
        .collect();
    assert_eq!(found, expected);
}
