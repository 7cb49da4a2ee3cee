//! The scene file's JSON Schema, derived from the reader's own types (`schemars`), and the
//! normalized form of a scene: its file with every default written out.
//!
//! The reader's `Raw*` mirrors are the one definition of the format: their fields are its keys,
//! their doc comments the descriptions, and each range and default in the schema is the
//! constant the rules and the model use ([`super::rules`], the `DEFAULT` constants of
//! [`super::spec`]). Editors read the schema through a `#:schema PATH` first line (taplo, Even
//! Better TOML); the Blender add-on takes its panel's limits and defaults from it.
//!
//! Two keywords of the schema's own: `x-default-unless` on a key whose default applies only
//! when none of the listed sibling keys is given (a velocity beside a motion, `tolerance_px`
//! beside `tolerance_arcmin`), and `x-default-note` where the default depends on something the
//! schema cannot state (a mesh's own colours, a builtin's segments).

use serde::Deserialize;
use std::ops::Deref;

/// A value as written, with its place in the file (toml's `Spanned`); described in the schema
/// as the value itself.
pub(super) struct Spanned<T>(toml::Spanned<T>);

impl<T> Deref for Spanned<T> {
    type Target = toml::Spanned<T>;
    fn deref(&self) -> &toml::Spanned<T> {
        &self.0
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Spanned<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        toml::Spanned::<T>::deserialize(d).map(Spanned)
    }
}

impl<T: schemars::JsonSchema> schemars::JsonSchema for Spanned<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> std::borrow::Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> std::borrow::Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        T::json_schema(generator)
    }
}

/// The identifier the schema gives itself.
pub const SCHEMA_ID: &str = "https://relexport.invalid/scene.schema.json";

/// The JSON Schema (draft 2020-12) of a scene file, from the reader's types: every key with its
/// description, type, range and default. Optional keys are not nullable (TOML has no null).
pub fn schema() -> schemars::Schema {
    let generator = schemars::generate::SchemaSettings::draft2020_12()
        .for_deserialize()
        .with_transform(schemars::transform::RecursiveTransform(not_nullable))
        .into_generator();
    let mut schema = generator.into_root_schema_for::<super::reader::RawScene>();
    schema.insert("$id".into(), SCHEMA_ID.into());
    schema.insert("title".into(), "relexport scene".into());
    schema
}

/// Drops `null` from a schema's types and alternatives: an optional key of a scene file is left
/// out, never null.
fn not_nullable(schema: &mut schemars::Schema) {
    let Some(object) = schema.as_object_mut() else {
        return;
    };
    if let Some(serde_json::Value::Array(types)) = object.get_mut("type") {
        types.retain(|t| t != "null");
        if let [only] = types.as_slice() {
            let only = only.clone();
            object.insert("type".into(), only);
        }
    }
    let null = serde_json::json!({ "type": "null" });
    if let Some(serde_json::Value::Array(alternatives)) = object.get_mut("anyOf") {
        alternatives.retain(|a| *a != null);
        if let [only] = alternatives.as_slice() {
            let only = only.clone();
            object.remove("anyOf");
            if let serde_json::Value::Object(fields) = only {
                object.extend(fields);
            }
        }
    }
}

/// The normalized form of a scene file: the file's own tables with every key that has a default
/// written out (`relexport check --json`). Reading it back gives the same scene. A key whose
/// default applies only in some cases is written only there (a velocity not beside an
/// accelerated or keyframed motion, `tolerance_px` unless `tolerance_arcmin` is given, a point
/// lamp's position unless it rides an object); `albedo` (a mesh's own colours) has no default to
/// write.
pub fn normalized(text: &str, file: &str) -> Result<toml::Table, super::SceneError> {
    let scene = super::parse(text, file)?;
    let mut root: toml::Table =
        toml::from_str(text).expect("a scene the reader accepted is a TOML table");
    fill(&mut root, &scene);
    Ok(root)
}

type Table = toml::Table;

/// `key = value` unless `table` has the key.
fn put(table: &mut Table, key: &str, value: impl Into<toml::Value>) {
    table.entry(key).or_insert_with(|| value.into());
}

/// The sub-table `key` of `table`, made empty if absent.
fn sub<'a>(table: &'a mut Table, key: &str) -> &'a mut Table {
    let entry = table
        .entry(key)
        .or_insert_with(|| toml::Value::Table(Table::new()));
    entry
        .as_table_mut()
        .expect("the reader accepted this key as a table")
}

fn vector(v: glam::DVec3) -> toml::Value {
    toml::Value::Array(v.to_array().iter().map(|&x| x.into()).collect())
}

/// The array of tables `key` of `table` (empty if absent).
fn tables<'a>(table: &'a mut Table, key: &str) -> Vec<&'a mut Table> {
    match table.get_mut(key) {
        Some(toml::Value::Array(items)) => {
            items.iter_mut().filter_map(|i| i.as_table_mut()).collect()
        }
        _ => Vec::new(),
    }
}

/// A world line's defaults: `position` unless keyframed, `velocity` unless the motion is
/// accelerated or keyframed, an accelerated motion's `start_velocity`.
fn fill_world_line(table: &mut Table) {
    let kind = table
        .get("motion")
        .and_then(|m| m.get("kind"))
        .and_then(|k| k.as_str())
        .map(|k| k.trim().to_string());
    let kind = kind.as_deref().unwrap_or("inertial");
    if kind != "keyframes" {
        put(table, "position", vector(glam::DVec3::ZERO));
    }
    if kind == "inertial" {
        put(table, "velocity", vector(glam::DVec3::ZERO));
    }
    if kind == "accelerated" {
        put(
            sub(table, "motion"),
            "start_velocity",
            vector(glam::DVec3::ZERO),
        );
    }
}

fn fill_emission(table: &mut Table) {
    if let Some(toml::Value::Table(e)) = table.get_mut("emission") {
        put(e, "radiance", super::EmissionSpec::DEFAULT_RADIANCE);
    }
}

fn fill(root: &mut Table, scene: &super::SceneDescription) {
    use super::{ColourModel, ToleranceSpec, Topology};
    put(root, "name", scene.name.clone());
    put(root, "c", scene.c);

    let t = sub(root, "time");
    put(t, "start", scene.time.start);
    put(t, "end", scene.time.end);
    put(t, "frames", i64::from(scene.time.frames));
    put(t, "fps", scene.time.fps);

    let o = sub(root, "observer");
    fill_world_line(o);
    put(o, "look", vector(scene.observer.look));
    put(o, "up", vector(super::ObserverSpec::DEFAULT.up));
    put(o, "fov_deg", scene.observer.fov_deg);
    let [w, h] = scene.observer.resolution;
    put(o, "resolution", vec![i64::from(w), i64::from(h)]);

    let e = sub(root, "effects");
    let effects = scene.effects;
    for (key, on) in [
        ("contraction", effects.contraction),
        ("light_delay", effects.light_delay),
        ("doppler", effects.doppler),
        ("searchlight", effects.searchlight),
        ("illumination_aberration", effects.illumination_aberration),
        ("shadows", effects.shadows),
    ] {
        put(e, key, on);
    }

    let a = sub(root, "accuracy");
    let acc = &scene.accuracy;
    put(a, "subdivide", acc.subdivide);
    if let ToleranceSpec::Pixels(px) = acc.tolerance {
        put(a, "tolerance_px", px);
    }
    put(a, "max_depth", i64::from(acc.max_depth));
    put(a, "max_triangles", acc.max_triangles as i64);
    put(a, "doppler_tolerance", acc.doppler_tolerance);
    let topology = match acc.topology {
        Topology::Adaptive => "adaptive",
        Topology::Fixed => "fixed",
    };
    put(a, "topology", topology);

    let c = sub(root, "colour");
    let col = &scene.colour;
    let model = match col.model {
        ColourModel::Spectral => "spectral",
        ColourModel::Bands => "bands",
    };
    put(c, "model", model);
    put(c, "exposure", col.exposure);
    put(c, "shift_compress", col.shift_compress);
    put(
        c,
        "white_balance",
        if col.white_balance { "lights" } else { "none" },
    );

    put(sub(root, "ambient"), "intensity", scene.lighting.ambient);

    for light in tables(root, "light") {
        put(light, "kind", "distant");
        put(light, "spectrum", "rayleigh-jeans");
        put(light, "intensity", super::LightSpec::DEFAULT.intensity);
        let point = light.get("kind").and_then(|k| k.as_str()).map(str::trim) == Some("point");
        if point && light.contains_key("attached_to") {
            put(light, "offset", vector(glam::DVec3::ZERO));
        } else if point {
            fill_world_line(light);
        }
    }

    for (table, spec) in tables(root, "object").into_iter().zip(&scene.objects) {
        if let super::MeshSource::Builtin { segments, .. } = spec.mesh {
            put(table, "segments", i64::from(segments));
        }
        put(table, "scale", vector(glam::DVec3::ONE));
        put(table, "rotation_deg", vector(glam::DVec3::ZERO));
        fill_world_line(table);
        fill_emission(table);
        if let Some(toml::Value::Table(spin)) = table.get_mut("spin") {
            put(spin, "phase_deg", 0.0);
        }
        for hand in tables(table, "pattern") {
            put(hand, "kind", "hand");
            put(hand, "phase_deg", 0.0);
            put(hand, "axis", vector(super::PatternSpec::DEFAULT_AXIS));
            fill_emission(hand);
        }
    }
}
