//! Fuzzing that stays: generated scenes and byte-mutated scene and mesh files go through the
//! real loader and exporter, and each must either export frames whose every float is finite or
//! be refused with a one-line message — never a panic, never a hang (each case must end within
//! [`CASE_LIMIT`]).
//!
//! The test command runs a small fixed budget with fixed seeds; `scripts/fuzz.sh` runs as many
//! cases as asked from a new seed. A failing input is written to `target/fuzz-failures/`; keep it
//! under `tests/fuzz/regressions/` (as `NAME.toml`, or a mesh file with a `NAME.toml` naming it),
//! where every case runs on each test.

use crate::common::*;
use relexport_exporters::export::{export, load_scene, ExportOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The longest a single case may take (load, plan, export of at most 3 frames).
const CASE_LIMIT: Duration = Duration::from_secs(20);

/// Cases per kind: `RELEXPORT_FUZZ_CASES`, default 150.
fn budget() -> u64 {
    std::env::var("RELEXPORT_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(150)
}

/// Base seed: `RELEXPORT_FUZZ_SEED`, default fixed.
fn seed() -> u64 {
    std::env::var("RELEXPORT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5EED)
}

/// What went wrong with a case, if anything, and whether it exported frames.
fn violation(scene: &Path) -> (Option<String>, bool) {
    let out = scene.with_extension("out");
    let started = Instant::now();
    let result = std::panic::catch_unwind(|| {
        let loaded = load_scene(scene)?;
        let last = loaded.plan.scene.time.frames.min(3) - 1;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| export(&loaded, &out, (0, last), ExportOptions::DEFAULT, &|| {}))
    });
    let elapsed = started.elapsed();
    let exported = matches!(result, Ok(Ok(_)));
    let verdict = match result {
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Some(format!("panicked: {msg}"))
        }
        Ok(Err(e)) => {
            let text = e.to_string();
            if std::env::var_os("RELEXPORT_FUZZ_SHOW").is_some() {
                eprintln!("refused: {text}");
            }
            (text.contains('\n') || text.is_empty() || text.len() > 2000)
                .then(|| format!("error message is not one short line: {text:?}"))
        }
        Ok(Ok(summary)) => summary.manifest.frames.iter().find_map(|f| {
            let doc = gltf::Gltf::open(out.join(&f.file)).ok()?;
            for mesh in doc.meshes() {
                for prim in mesh.primitives() {
                    for (semantic, accessor) in prim.attributes() {
                        let bad = read_vec3(&doc, &accessor)
                            .iter()
                            .flatten()
                            .any(|x| !x.is_finite());
                        if bad {
                            return Some(format!(
                                "{}: {semantic:?} has a non-finite value",
                                f.file
                            ));
                        }
                    }
                }
            }
            None
        }),
    };
    let _ = std::fs::remove_dir_all(&out);
    if elapsed > CASE_LIMIT {
        return (
            Some(format!("took {:.1} s", elapsed.as_secs_f64())),
            exported,
        );
    }
    (verdict, exported)
}

/// Keeps a failing case's files in target/fuzz-failures/ and returns where.
fn keep(dir: &Path, name: &str) -> PathBuf {
    let keep = repo().join("target/fuzz-failures").join(name);
    let _ = std::fs::create_dir_all(&keep);
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        if e.path().is_file() {
            let _ = std::fs::copy(e.path(), keep.join(e.file_name()));
        }
    }
    keep
}

/// Numbers a hostile user tries.
const NASTY: [&str; 16] = [
    "0.0",
    "-0.0",
    "1e-320",
    "5e-324",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "nan",
    "inf",
    "-inf",
    "1e12",
    "1e-12",
    "0.999999999999",
    "-1.0",
    "3e38",
    "1e15",
];

/// A number in [lo, hi), or one time in 25 one from [`NASTY`].
fn value(r: &mut Rng, lo: f64, hi: f64) -> String {
    if r.next_u64().is_multiple_of(25) {
        NASTY[(r.next_u64() % NASTY.len() as u64) as usize].to_string()
    } else {
        format!("{:.4}", r.uniform(lo, hi))
    }
}

fn vec3(r: &mut Rng, lo: f64, hi: f64) -> String {
    format!(
        "[{}, {}, {}]",
        value(r, lo, hi),
        value(r, lo, hi),
        value(r, lo, hi)
    )
}

/// Appends `line` half of the time.
fn maybe(r: &mut Rng, s: &mut String, line: impl FnOnce(&mut Rng) -> String) {
    if r.next_u64().is_multiple_of(2) {
        let l = line(r);
        s.push_str(&l);
    }
}

/// A random scene: every table the format has, each key present or not, values mostly in range
/// and now and then extreme.
fn generated_scene(r: &mut Rng) -> String {
    let mut s = String::new();
    maybe(r, &mut s, |r| format!("c = {}\n", value(r, 0.5, 3.0)));
    let start = r.uniform(-3.0, 1.0);
    s += &format!(
        "[time]\nstart = {start}\nend = {}\nframes = {}\n",
        start + r.uniform(0.0, 3.0),
        1 + r.next_u64() % 3
    );
    s += "[observer]\nresolution = [64, 36]\n";
    maybe(r, &mut s, |r| {
        format!("position = {}\n", vec3(r, -2.0, 2.0))
    });
    maybe(r, &mut s, |r| {
        format!("velocity = [{}, 0.0, 0.0]\n", value(r, -0.9, 0.9))
    });
    maybe(r, &mut s, |r| {
        format!(
            "look = [{}, {}, -1.0]\n",
            value(r, -0.5, 0.5),
            value(r, -0.5, 0.5)
        )
    });
    maybe(r, &mut s, |r| {
        format!("fov_deg = {}\n", value(r, 10.0, 120.0))
    });
    s += "[accuracy]\n";
    maybe(r, &mut s, |r| {
        format!("tolerance_px = {}\n", value(r, 0.3, 4.0))
    });
    maybe(r, &mut s, |r| {
        format!("max_triangles = {}\n", 1 + r.next_u64() % 200_000)
    });
    maybe(r, &mut s, |r| {
        format!("doppler_tolerance = {}\n", value(r, 0.0, 0.5))
    });
    s += "[colour]\n";
    maybe(r, &mut s, |r| {
        format!("exposure = {}\n", value(r, 0.1, 4.0))
    });
    maybe(r, &mut s, |r| {
        format!(
            "[[light]]\ndirection = {}\nintensity = {}\n",
            vec3(r, -1.0, 1.0),
            value(r, 0.0, 3.0)
        )
    });
    for i in 0..1 + r.next_u64() % 3 {
        let shapes = [
            "sphere", "cube", "cylinder", "plane", "sphere", "cube", "cylinder", "torus",
        ];
        let shape = shapes[(r.next_u64() % shapes.len() as u64) as usize];
        s += &format!(
            "[[object]]\nname = \"o{i}\"\nmesh = \"builtin:{shape}\"\nsegments = {}\n",
            4 + r.next_u64() % 12
        );
        let kind = r.next_u64() % 4;
        if kind != 2 {
            s += &format!(
                "position = [{}, {}, {}]\n",
                value(r, -4.0, 4.0),
                value(r, -2.0, 2.0),
                value(r, -12.0, -3.0)
            );
        }
        maybe(r, &mut s, |r| format!("scale = {}\n", value(r, 0.2, 3.0)));
        maybe(r, &mut s, |r| {
            format!("rotation_deg = {}\n", vec3(r, -180.0, 180.0))
        });
        maybe(r, &mut s, |r| format!("albedo = {}\n", vec3(r, 0.0, 1.0)));
        match kind {
            0 => s += &format!("velocity = [{}, {}, 0.0]\n", value(r, -0.7, 0.7), value(r, -0.7, 0.7)),
            1 => {
                s += &format!(
                    "motion = {{ kind = \"accelerated\", acceleration = [{}, 0.0, 0.0], start_velocity = [{}, 0.0, 0.0] }}\n",
                    value(r, -0.5, 0.5),
                    value(r, -0.9, 0.9)
                )
            }
            2 => {
                s += &format!(
                    "motion = {{ kind = \"keyframes\", keys = [[-10.0, {}, 0.0, -8.0], [10.0, {}, 0.0, -8.0]] }}\n",
                    value(r, -5.0, 5.0),
                    value(r, -5.0, 5.0)
                )
            }
            _ => {}
        }
        // Turning bodies: a spin (some too fast, some on accelerated bodies: refused) or keys.
        match r.next_u64() % 6 {
            0 => {
                s += &format!(
                    "spin = {{ axis = {}, period = {}, phase_deg = {} }}\n",
                    vec3(r, -1.0, 1.0),
                    value(r, -40.0, 40.0),
                    value(r, -180.0, 180.0)
                )
            }
            1 => {
                let t0 = r.uniform(-20.0, 10.0);
                s += &format!(
                    "rotation_keys = [[{t0:.4}, 0.0, 1.0, 0.0, 0.0], [{:.4}, {}, {}, {}, {}]]\n",
                    t0 + r.uniform(0.1, 30.0),
                    value(r, -1.0, 1.0),
                    value(r, -1.0, 1.0),
                    value(r, -1.0, 1.0),
                    value(r, -179.0, 179.0)
                )
            }
            _ => {}
        }
        maybe(r, &mut s, |r| {
            format!(
                "emission = {{ blackbody_k = {}, radiance = {} }}\n",
                value(r, 1000.0, 20000.0),
                value(r, 0.0, 2.0)
            )
        });
    }
    s
}

/// Byte-level mutations: flips, deletions, insertions, repeated chunks, numbers swapped for
/// extreme ones.
fn mutate(bytes: &[u8], r: &mut Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for _ in 0..1 + r.next_u64() % 4 {
        if b.is_empty() {
            b.push(b'0');
        }
        let at = (r.next_u64() % b.len() as u64) as usize;
        match r.next_u64() % 5 {
            0 => b[at] ^= 1 << (r.next_u64() % 8),
            1 => {
                let end = (at + 1 + (r.next_u64() % 16) as usize).min(b.len());
                b.drain(at..end);
            }
            2 => b.insert(at, (r.next_u64() % 256) as u8),
            3 => {
                let end = (at + 1 + (r.next_u64() % 64) as usize).min(b.len());
                let chunk = b[at..end].to_vec();
                b.splice(at..at, chunk);
            }
            _ => {
                let nasty = NASTY[(r.next_u64() % NASTY.len() as u64) as usize].as_bytes();
                let end = (at + 1 + (r.next_u64() % 4) as usize).min(b.len());
                b.splice(at..end, nasty.iter().copied());
            }
        }
    }
    b
}

/// Runs the budget of cases; at least `min_exported` of them (a share) must get through to
/// written frames, so that the cases reach the exporter and not only the parser.
fn run_cases(kind: &str, min_exported: f64, mut make: impl FnMut(&mut Rng, &Path) -> PathBuf) {
    let mut failures = Vec::new();
    let mut exported = 0;
    for case in 0..budget() {
        let mut r = Rng(seed() ^ (case.wrapping_mul(0x9E37_79B9) + kind.len() as u64));
        let dir = scratch(&format!("fuzz-{kind}"));
        let scene = make(&mut r, &dir);
        let (v, ok) = violation(&scene);
        exported += usize::from(ok);
        if let Some(v) = v {
            let kept = keep(&dir, &format!("{kind}-{:x}-{case}", seed()));
            failures.push(format!(
                "{kind} case {case}: {v} (kept in {})",
                kept.display()
            ));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let share = exported as f64 / budget() as f64;
    assert!(
        share >= min_exported,
        "{kind}: only {exported} of {} cases exported frames",
        budget()
    );
}

#[test]
fn generated_scenes_export_finite_frames_or_are_refused_in_one_line() {
    run_cases("scene", 0.1, |r, dir| {
        let p = dir.join("scene.toml");
        std::fs::write(&p, generated_scene(r)).unwrap();
        p
    });
}

#[test]
fn mutated_scene_files_export_finite_frames_or_are_refused_in_one_line() {
    let seeds: Vec<Vec<u8>> = std::fs::read_dir(repo().join("examples"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "toml"))
        .map(|e| std::fs::read(e.path()).unwrap())
        .collect();
    run_cases("toml", 0.05, |r, dir| {
        let base = &seeds[(r.next_u64() % seeds.len() as u64) as usize];
        // Keep the scenes small: a cheap scene header for the frames and sizes, then the text.
        let text = mutate(base, r);
        let p = dir.join("scene.toml");
        std::fs::write(&p, &text).unwrap();
        std::fs::create_dir_all(dir.join("meshes")).unwrap();
        std::fs::copy(
            repo().join("examples/meshes/ship.obj"),
            dir.join("meshes/ship.obj"),
        )
        .unwrap();
        p
    });
}

#[test]
fn mutated_mesh_files_are_read_or_refused_in_one_line() {
    let obj = std::fs::read(repo().join("examples/meshes/ship.obj")).unwrap();
    // A small .glb of relexport's own, and the same as .gltf JSON with a data URI.
    let frame_dir = scratch("fuzz-seed-glb");
    let o = relexport()
        .args(["export", "--quiet", "--frames", "0"])
        .arg(repo().join("examples/terrell_cube.toml"))
        .arg("-o")
        .arg(&frame_dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let glb = std::fs::read(frame_dir.join("frame_00000.glb")).unwrap();
    run_cases("mesh", 0.05, |r, dir| {
        let (name, base) = match r.next_u64() % 2 {
            0 => ("m.obj", &obj),
            _ => ("m.glb", &glb),
        };
        std::fs::write(dir.join(name), mutate(base, r)).unwrap();
        let p = dir.join("scene.toml");
        std::fs::write(
            &p,
            format!(
                "[time]\nend = 1.0\nframes = 2\n[observer]\nresolution = [64, 36]\n[[object]]\n\
                 name = \"m\"\nmesh = \"{name}\"\nposition = [0.0, 0.0, -20.0]\nvelocity = [0.5, 0.0, 0.0]\n"
            ),
        )
        .unwrap();
        p
    });
}

#[test]
fn every_kept_regression_input_still_passes() {
    let dir = repo().join("tests/fuzz/regressions");
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 10, "{} regression cases", scenes.len());
    let work = scratch("fuzz-regressions");
    let mut failures = Vec::new();
    for scene in &scenes {
        // Copy the case (and the mesh files beside it) so nothing is written under tests/.
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            std::fs::copy(e.path(), work.join(e.file_name())).unwrap();
        }
        let copy = work.join(scene.file_name().unwrap());
        if let (Some(v), _) = violation(&copy) {
            failures.push(format!("{}: {v}", scene.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
