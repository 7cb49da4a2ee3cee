//! The output contract: exporters/OUTPUT_FORMAT.md, the writer and both renderer-side readers
//! agree on the format name and version, and the document describes every field and attribute
//! the writer emits.

use crate::common::*;
use relexport_exporters::export::{export, load_scene, ExportOptions};
use relexport_exporters::manifest;
use std::collections::BTreeSet;

fn document() -> String {
    std::fs::read_to_string(repo().join("exporters/OUTPUT_FORMAT.md")).unwrap()
}

/// The names written in backticks in the document.
fn documented_names(doc: &str) -> BTreeSet<String> {
    doc.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// Every key of a JSON value, at any depth.
fn keys(v: &serde_json::Value, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, v) in m {
                out.insert(k.clone());
                keys(v, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|v| keys(v, out)),
        _ => {}
    }
}

#[test]
fn document_writer_and_readers_name_the_same_format_and_version() {
    let doc = document();
    let heading = format!(
        "**Format `{}`, version {}.**",
        manifest::FORMAT,
        manifest::VERSION
    );
    assert!(doc.contains(&heading), "OUTPUT_FORMAT.md lacks {heading:?}");
    for reader in [
        "exporters/blender/relexport_blender/importer.py",
        "exporters/pyvista/relexport_pyvista.py",
    ] {
        let text = std::fs::read_to_string(repo().join(reader)).unwrap();
        for line in [
            format!("FORMAT = \"{}\"", manifest::FORMAT),
            format!("VERSION = {}", manifest::VERSION),
        ] {
            assert!(
                text.lines().any(|l| l == line),
                "{reader} does not declare {line:?}"
            );
        }
    }
}

#[test]
fn document_describes_every_field_and_attribute_written() {
    let documented = documented_names(&document());
    let out = scratch("contract");
    let loaded = load_scene(&repo().join("examples/rocket.toml")).unwrap();
    let options = ExportOptions {
        bundle: true,
        ..ExportOptions::DEFAULT
    };
    export(&loaded, &out, (0, 1), options, &|| {}).unwrap();

    let text = std::fs::read_to_string(out.join(manifest::FILE_NAME)).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut fields = BTreeSet::new();
    keys(&json, &mut fields);
    // Keys of the tolerance object ("px"/"arcmin") are documented inside its example values.
    let missing: Vec<&String> = fields
        .iter()
        .filter(|k| {
            !documented.contains(*k) && !documented.iter().any(|d| d.contains(&format!("\"{k}\"")))
        })
        .collect();
    assert!(
        missing.is_empty(),
        "sequence.json fields not in OUTPUT_FORMAT.md: {missing:?}"
    );

    let glb = gltf::Gltf::open(out.join("frame_00001.glb")).unwrap();
    let mut attributes = BTreeSet::new();
    for mesh in glb.meshes() {
        for p in mesh.primitives() {
            for (semantic, _) in p.attributes() {
                attributes.insert(semantic.to_string());
            }
        }
    }
    assert!(attributes.contains("_RELATIVITY"), "{attributes:?}");
    let missing: Vec<&String> = attributes
        .iter()
        .filter(|a| !documented.contains(*a))
        .collect();
    assert!(
        missing.is_empty(),
        "frame attributes not in OUTPUT_FORMAT.md: {missing:?}"
    );
}
