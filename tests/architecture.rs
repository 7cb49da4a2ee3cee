//! Both crates' module graphs are the ones ARCHITECTURE.md documents, and neither has a cycle;
//! the files and the test modules are the ones it lists.
//!
//! Reads the "Modules (core)" and "Modules (exporters)" tables and every source file under
//! `src/` and `exporters/src/`: each module's `crate::` paths outside comments and unit tests
//! must name exactly the modules of its row. The file tables of the frame stage and subdivision
//! must list exactly their files, every source file must open with a `//!` line saying its job,
//! no core file may pass 900 lines, and the test-module table must list every module of
//! `tests/main.rs`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn architecture_md() -> String {
    std::fs::read_to_string(repo().join("ARCHITECTURE.md")).unwrap()
}

/// The first cells (between backticks) and third cells of the table rows under `heading`.
fn table_rows(heading: &str) -> Vec<(String, String)> {
    let text = architecture_md();
    let table = text
        .split(heading)
        .nth(1)
        .unwrap_or_else(|| panic!("ARCHITECTURE.md has a \"{heading}\" section"));
    table
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let name = cells.get(1)?.strip_prefix('`')?.strip_suffix('`')?;
            Some((name.to_string(), cells.get(3).unwrap_or(&"").to_string()))
        })
        .collect()
}

/// Module → the modules its row in the table under `heading` names (parenthesised notes
/// dropped).
fn documented(heading: &str) -> BTreeMap<String, BTreeSet<String>> {
    let text = architecture_md();
    let table = text
        .split(heading)
        .nth(1)
        .unwrap_or_else(|| panic!("ARCHITECTURE.md has a \"{heading}\" section"));
    let rows: Vec<(String, String)> = table
        .lines()
        .take_while(|l| !l.starts_with('#'))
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

/// What the crate roots re-export: the core's `Plan`, `Frame`, `FrameOutputs` and `ObjectFrame`
/// from `frame` and `Beta`, `Boost`, `Event` from `kinematics`; the exporters' `ExportError` from
/// `error`, and `ImportError` too.
fn root_item_module(word: &str) -> Option<&'static str> {
    match word {
        "Plan" | "Frame" | "FrameOutputs" | "ObjectFrame" => Some("frame"),
        "Beta" | "Boost" | "Event" => Some("kinematics"),
        "ExportError" | "ImportError" => Some("error"),
        _ => None,
    }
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
            let module = root_item_module(&word).map_or(word, str::to_string);
            if !module.is_empty() {
                found.insert(module);
            }
        }
        // `use crate::{a, b}` groups.
        if let Some(group) = line.trim_start().strip_prefix("use crate::{") {
            for w in group.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                if !w.is_empty() && w.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
                    found.insert(w.to_string());
                } else if let Some(m) = root_item_module(w) {
                    found.insert(m.to_string());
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

/// Module → the modules of the crate in `src` its sources use (the crate root and the binary
/// skipped).
fn actual(src: &str, modules: &BTreeSet<String>) -> BTreeMap<String, BTreeSet<String>> {
    let src = repo().join(src);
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
        // The crate roots, the binary and unit-test files (declared under `#[cfg(test)]`).
        let unit_tests = f.file_name().is_some_and(|n| n == "tests.rs");
        if module == "lib" || module == "main" || unit_tests {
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

/// The modules of the crate in `src` depend on what the table under `heading` says.
fn check_graph(heading: &str, src: &str, at_least: usize) {
    let doc = documented(heading);
    assert!(
        doc.len() >= at_least,
        "the table lists {} modules",
        doc.len()
    );
    let names: BTreeSet<String> = doc.keys().cloned().collect();
    let uses = actual(src, &names);
    let undocumented: Vec<&String> = uses.keys().filter(|m| !doc.contains_key(*m)).collect();
    assert!(
        undocumented.is_empty(),
        "modules of {src} missing from ARCHITECTURE.md: {undocumented:?}"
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

/// The graph of the table under `heading` has no cycle (Kahn's algorithm: repeatedly remove
/// modules whose dependencies are all removed).
fn check_acyclic(heading: &str) {
    let mut left = documented(heading);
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
fn core_modules_depend_on_what_architecture_md_says() {
    check_graph("## Modules (core)", "src", 10);
}

#[test]
fn exporters_modules_depend_on_what_architecture_md_says() {
    check_graph("## Modules (exporters)", "exporters/src", 8);
}

#[test]
fn the_documented_module_graphs_have_no_cycle() {
    check_acyclic("## Modules (core)");
    check_acyclic("## Modules (exporters)");
}

#[test]
fn the_file_tables_list_exactly_the_files_of_frame_and_subdivision() {
    let listed: BTreeSet<String> = table_rows("### Files of the frame stage and of subdivision")
        .into_iter()
        .map(|(name, _)| name)
        .collect();
    let mut present = BTreeSet::new();
    for dir in ["frame", "subdivision"] {
        for e in std::fs::read_dir(repo().join("src").join(dir)).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".rs") {
                present.insert(format!("{dir}/{name}"));
            }
        }
    }
    assert_eq!(listed, present);
}

#[test]
fn every_source_file_opens_with_its_job_and_core_files_stay_short() {
    let mut files = Vec::new();
    sources(&repo().join("src"), &mut files);
    let core = files.len();
    sources(&repo().join("exporters/src"), &mut files);
    let mut problems = Vec::new();
    for (i, f) in files.iter().enumerate() {
        let text = std::fs::read_to_string(f).unwrap();
        if !text.starts_with("//! ") {
            problems.push(format!("{}: no opening //! comment", f.display()));
        }
        let lines = text.lines().count();
        if i < core && lines > 900 {
            problems.push(format!("{}: {lines} lines (at most 900)", f.display()));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_test_module_table_lists_every_test_module() {
    let main = std::fs::read_to_string(repo().join("tests/main.rs")).unwrap();
    let declared: BTreeSet<String> = main
        .lines()
        .filter_map(|l| l.strip_prefix("mod ")?.strip_suffix(';'))
        .map(str::to_string)
        .collect();
    let text = architecture_md();
    let listed: BTreeSet<String> = text
        .lines()
        .skip_while(|l| !l.starts_with("| test module |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| {
            let cell = l.split('|').nth(1)?.trim();
            Some(cell.strip_prefix('`')?.strip_suffix('`')?.to_string())
        })
        .collect();
    assert!(declared.len() >= 20, "{declared:?}");
    assert_eq!(listed, declared);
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
