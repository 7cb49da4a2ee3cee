//! The scene format's one definition: `relexport schema` (derived from the reader's types) and
//! `relexport check --json` (the normalized form) against the reader itself — every range of the
//! schema is where the reader's rule refuses, every default the schema states is the value the
//! reader uses, and a normalized scene reads back as the same scene.

use crate::common::*;
use relexport::scene::{self, SceneDescription};
use serde_json::Value;
use std::path::PathBuf;

fn schema() -> Value {
    serde_json::to_value(scene::schema()).unwrap()
}

/// The parsed scene without its file locations (they move when a file is rewritten).
fn unplaced(mut s: SceneDescription) -> SceneDescription {
    for o in &mut s.objects {
        o.location = None;
    }
    s
}

/// The definition of each table of the format, by name, and the properties of one.
fn properties<'a>(schema: &'a Value, def: &str) -> &'a serde_json::Map<String, Value> {
    let table = if def == "root" {
        schema
    } else {
        &schema["$defs"][def]
    };
    table["properties"]
        .as_object()
        .unwrap_or_else(|| panic!("{def} has no properties"))
}

#[test]
fn every_table_and_key_of_the_schema_is_described_and_closed() {
    let schema = schema();
    assert_eq!(
        schema["$schema"],
        "https://json-schema.org/draft/2020-12/schema"
    );
    let mut tables = vec!["root".to_string()];
    tables.extend(
        schema["$defs"]
            .as_object()
            .unwrap()
            .iter()
            .filter(|(_, d)| d.get("properties").is_some())
            .map(|(k, _)| k.clone()),
    );
    assert!(tables.len() >= 12, "{tables:?}");
    for t in &tables {
        let def = if t == "root" {
            &schema
        } else {
            &schema["$defs"][t]
        };
        assert_eq!(
            def["additionalProperties"], false,
            "{t} accepts unknown keys"
        );
        for (key, p) in properties(&schema, t) {
            let text = p["description"].as_str().unwrap_or("");
            assert!(text.len() > 10, "{t}.{key} has no description");
            assert!(
                p.get("type").is_none_or(|t| t != "null"),
                "{t}.{key} is nullable"
            );
        }
    }
    // A few keys a reader of the schema relies on.
    let acc = properties(&schema, "RawAccuracy");
    assert_eq!(acc["max_depth"]["maximum"], 24);
    assert_eq!(acc["tolerance_px"]["default"], 0.5);
    assert_eq!(properties(&schema, "root")["object"]["minItems"], 1);
}

/// A scene accepted with every table a range applies to: the base the range test edits.
const BASE: &str = r#"
[time]
end = 1.0
frames = 2
[observer]
[accuracy]
[colour]
[ambient]
intensity = 0.5
[[light]]
direction = [0.0, 1.0, 0.0]
spectrum = { blackbody_k = 5000.0 }
[[object]]
name = "ball"
mesh = "builtin:sphere"
emission = { blackbody_k = 3000.0 }
[[object.pattern]]
length = 1.0
width = 0.1
period = 2.0
emission = { blackbody_k = 3000.0 }
"#;

/// Where each table of the schema sits in [`BASE`].
fn table_in<'a>(root: &'a mut toml::Table, def: &str) -> &'a mut toml::Table {
    let first = |root: &'a mut toml::Table, key: &str| -> &'a mut toml::Table {
        root[key].as_array_mut().unwrap()[0].as_table_mut().unwrap()
    };
    match def {
        "root" => root,
        "RawTime" => root["time"].as_table_mut().unwrap(),
        "RawObserver" => root["observer"].as_table_mut().unwrap(),
        "RawAccuracy" => root["accuracy"].as_table_mut().unwrap(),
        "RawColour" => root["colour"].as_table_mut().unwrap(),
        "RawAmbient" => root["ambient"].as_table_mut().unwrap(),
        "RawLight" => first(root, "light"),
        "RawBlackbody" => first(root, "light")["spectrum"].as_table_mut().unwrap(),
        "RawObject" => first(root, "object"),
        "RawEmission" => first(root, "object")["emission"].as_table_mut().unwrap(),
        "RawPattern" => first(first(root, "object"), "pattern"),
        other => panic!("the range test does not know where {other} sits in a scene"),
    }
}

/// The base scene with `def.key` (every item of it, for an array) set to `x`, read.
fn with_value(def: &str, key: &str, x: f64, integer: bool, items: Option<usize>) -> bool {
    let mut root: toml::Table = toml::from_str(BASE).unwrap();
    let one = if integer {
        toml::Value::Integer(x as i64)
    } else {
        toml::Value::Float(x)
    };
    let value = match items {
        Some(n) => toml::Value::Array(vec![one; n]),
        None => one,
    };
    table_in(&mut root, def).insert(key.to_string(), value);
    scene::parse(&toml::to_string(&root).unwrap(), "range.toml").is_ok()
}

#[test]
fn every_range_in_the_schema_is_where_the_reader_refuses() {
    assert!(
        scene::parse(BASE, "base.toml").is_ok(),
        "the base scene is refused"
    );
    let schema = schema();
    let mut checked = Vec::new();
    let mut defs: Vec<String> = vec!["root".into()];
    defs.extend(schema["$defs"].as_object().unwrap().keys().cloned());
    for def in &defs {
        if def != "root" && schema["$defs"][def].get("properties").is_none() {
            continue;
        }
        for (key, p) in properties(&schema, def) {
            // A bounded number, or an array of bounded numbers (its length fixed by the type).
            let (bounds, items) = match p.get("items") {
                Some(i) if i.get("minimum").is_some() || i.get("maximum").is_some() => {
                    let n = p["minItems"].as_u64().map(|n| n as usize).unwrap_or(3);
                    (i, Some(n))
                }
                _ => (p, None),
            };
            let integer = bounds["type"] == "integer";
            let step = |x: f64| {
                if integer {
                    1.0
                } else {
                    (x.abs() * 1e-6).max(1e-9)
                }
            };
            let check = |x: f64, accepted: bool, what: &str| {
                assert_eq!(
                    with_value(def, key, x, integer, items),
                    accepted,
                    "{def}.{key} = {x} ({what}): the schema and the reader disagree"
                );
            };
            if let Some(m) = bounds["minimum"].as_f64() {
                check(m, true, "the schema's minimum");
                check(m - step(m), false, "below the schema's minimum");
            }
            if let Some(m) = bounds["maximum"].as_f64() {
                check(m, true, "the schema's maximum");
                check(m + step(m), false, "above the schema's maximum");
            }
            if let Some(m) = bounds["exclusiveMinimum"].as_f64() {
                check(m, false, "the schema's exclusive minimum");
                check(m + step(m), true, "just above the exclusive minimum");
            }
            if let Some(m) = bounds["exclusiveMaximum"].as_f64() {
                check(m, false, "the schema's exclusive maximum");
                check(m - step(m), true, "just below the exclusive maximum");
            }
            if ["minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"]
                .iter()
                .any(|b| bounds.get(*b).is_some())
            {
                checked.push(format!("{def}.{key}"));
            }
        }
    }
    // Every bounded key of the format was tried (a bound the test skipped would pass unseen).
    assert!(checked.len() >= 21, "{checked:?}");
}

/// Scenes that reach the keys whose defaults depend on others.
const CASES: &[&str] = &[
    r#"[[object]]
name = "a"
mesh = "builtin:cube""#,
    r#"[accuracy]
tolerance_arcmin = 2.0
[observer]
motion = { kind = "accelerated", acceleration = [0.1, 0.0, 0.0] }
[[light]]
kind = "point"
motion = { kind = "keyframes", keys = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.0]] }
[[light]]
kind = "point"
attached_to = "a"
[[object]]
name = "a"
mesh = "builtin:cube"
[[object]]
name = "c"
mesh = "builtin:cylinder"
spin = { axis = [0.0, 1.0, 0.0], period = 3.0 }
[[object]]
name = "b"
mesh = "builtin:plane"
scale = 2.0
motion = { kind = "keyframes", keys = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.0]] }"#,
];

/// Compares `filled` with the schema's default for `def.key`.
fn default_matches(schema: &Value, def: &str, key: &str, filled: &Value) {
    let p = &properties(schema, def)[key];
    if let Some(d) = p.get("default") {
        let same = match (d.as_f64(), filled.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => d == filled,
        };
        assert!(
            same,
            "{def}.{key}: normalized {filled}, the schema's default {d}"
        );
    }
}

/// The keys `normalized` added to `original`, table by table, checked against the schema.
fn added_keys_match_schema(schema: &Value, def: &str, original: &Value, normal: &Value) -> usize {
    let mut n = 0;
    let empty = serde_json::Map::new();
    let before = original.as_object().unwrap_or(&empty);
    for (key, value) in normal.as_object().unwrap() {
        let props = properties(schema, def);
        assert!(
            props.contains_key(key),
            "normalized {def} has {key}, not in the schema"
        );
        if !before.contains_key(key) {
            default_matches(schema, def, key, value);
            n += 1;
        }
        // Descend into the tables and arrays of tables the format has.
        let inner = props[key]
            .get("$ref")
            .or_else(|| props[key].get("items").and_then(|i| i.get("$ref")))
            .and_then(|r| r.as_str())
            .map(|r| r.trim_start_matches("#/$defs/").to_string());
        let Some(inner) = inner else { continue };
        if schema["$defs"][&inner].get("properties").is_none() {
            continue;
        }
        match value {
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    let was = before
                        .get(key)
                        .and_then(|v| v.get(i))
                        .unwrap_or(&Value::Null);
                    n += added_keys_match_schema(schema, &inner, was, item);
                }
            }
            Value::Object(_) => {
                let was = before.get(key).unwrap_or(&Value::Null);
                n += added_keys_match_schema(schema, &inner, was, value);
            }
            _ => {}
        }
    }
    n
}

#[test]
fn normalized_scenes_read_back_as_the_same_scene_with_the_schemas_defaults() {
    let schema = schema();
    let mut texts: Vec<(String, String)> = CASES
        .iter()
        .enumerate()
        .map(|(i, t)| (format!("case {i}"), t.to_string()))
        .collect();
    for entry in std::fs::read_dir(repo().join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            texts.push((
                path.display().to_string(),
                std::fs::read_to_string(&path).unwrap(),
            ));
        }
    }
    assert!(texts.len() > 20);
    let mut added = 0;
    for (name, text) in &texts {
        let original = scene::parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let normal = scene::normalized(text, name).unwrap();
        let again = toml::to_string(&normal).unwrap();
        let read = scene::parse(&again, name).unwrap_or_else(|e| panic!("{name} normalized: {e}"));
        assert_eq!(
            unplaced(read),
            unplaced(original),
            "{name}: normalized differs"
        );
        // Normalizing is idempotent: nothing is left to fill.
        assert_eq!(scene::normalized(&again, name).unwrap(), normal, "{name}");
        let before: Value =
            serde_json::to_value(toml::from_str::<toml::Table>(text).unwrap()).unwrap();
        added += added_keys_match_schema(
            &schema,
            "root",
            &before,
            &serde_json::to_value(&normal).unwrap(),
        );
    }
    assert!(added > 200, "only {added} defaults filled in");
    // The minimal scene gets every table with its defaults.
    let minimal = serde_json::to_value(scene::normalized(CASES[0], "minimal").unwrap()).unwrap();
    for (table, key) in [
        ("time", "fps"),
        ("observer", "resolution"),
        ("observer", "velocity"),
        ("effects", "shadows"),
        ("accuracy", "tolerance_px"),
        ("colour", "white_balance"),
        ("ambient", "intensity"),
    ] {
        assert!(
            minimal[table].get(key).is_some(),
            "minimal scene lacks {table}.{key}"
        );
    }
    assert!(minimal["object"][0]["segments"].is_i64());
    assert_eq!(minimal["ambient"]["intensity"], 1.0);
}

#[test]
fn the_command_prints_the_schema_and_the_normalized_form() {
    let out = relexport().arg("schema").output().unwrap();
    assert!(out.status.success());
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed, schema());
    let scene = repo().join("examples/clock_flyby.toml");
    let out = relexport()
        .args(["check", "--json"])
        .arg(&scene)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed["accuracy"]["max_depth"], 12);
    assert_eq!(printed["object"][0]["name"], "clock");
    // A refused scene prints its error, not a half normalized form.
    let dir = scratch("schema_refused");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n[accuracy]\nmax_depth = 25\n",
    )
    .unwrap();
    let out = relexport()
        .args(["check", "--json"])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:5") && err.contains("max_depth"),
        "{err}"
    );
}

#[test]
fn the_blender_add_on_ships_the_schema_relexport_prints() {
    // The panel's limits, defaults and descriptions come from this file: a Rust rule that moves
    // changes `relexport schema`, and this test fails until the add-on's copy follows
    // (`relexport schema > exporters/blender/relexport_blender/scene.schema.json`).
    let shipped = std::fs::read_to_string(
        repo().join("exporters/blender/relexport_blender/scene.schema.json"),
    )
    .unwrap();
    let printed = relexport().arg("schema").output().unwrap();
    assert!(
        shipped == String::from_utf8_lossy(&printed.stdout),
        "exporters/blender/relexport_blender/scene.schema.json is not `relexport schema`'s output: \
         regenerate it"
    );
}

#[test]
fn taplo_checks_scene_files_against_the_schema() {
    // What an editor does with a `#:schema` first line (taplo, Even Better TOML): every bundled
    // example passes, and a wrong key or an out-of-range value is reported at its line.
    let taplo = installed("RELEXPORT_TAPLO", "taplo/node_modules/.bin/taplo", "taplo");
    let dir = scratch("taplo");
    let schema = relexport().arg("schema").output().unwrap();
    std::fs::write(dir.join("scene.schema.json"), &schema.stdout).unwrap();
    let mut files = Vec::new();
    for entry in std::fs::read_dir(repo().join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            let file = dir.join(path.file_name().unwrap());
            std::fs::write(&file, format!("#:schema ./scene.schema.json\n{text}")).unwrap();
            files.push(file);
        }
    }
    let check = |files: &[PathBuf]| {
        std::process::Command::new(&taplo)
            .arg("check")
            .args(files)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = check(&files);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "#:schema ./scene.schema.json\n[accuracy]\nmax_depth = 25\ntolerence_px = 1.0\n\
         [[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n",
    )
    .unwrap();
    let out = check(std::slice::from_ref(&bad));
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{text}");
    assert!(text.contains("bad.toml:3") && text.contains("25"), "{text}");
    assert!(text.contains("tolerence_px"), "{text}");
}
