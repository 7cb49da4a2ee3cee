//! Bad input: every case gets a clear error naming what is wrong, exit status 1 (never a panic),
//! and no output folder.

use crate::common::*;
use std::path::Path;

const GOOD_OBJECT: &str = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\n";

struct Outcome {
    code: Option<i32>,
    stderr: String,
    output_exists: bool,
}

fn run_scene(name: &str, text: &str, files: &[(&str, &[u8])]) -> Outcome {
    let (o, out) = export_text(name, text, files);
    Outcome {
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        output_exists: Path::new(&out).exists(),
    }
}

fn expect_error(name: &str, text: &str, files: &[(&str, &[u8])], needles: &[&str]) {
    let o = run_scene(name, text, files);
    assert_eq!(
        o.code,
        Some(1),
        "{name}: exit status, stderr:\n{}",
        o.stderr
    );
    assert!(
        !o.stderr.contains("panicked"),
        "{name}: panicked:\n{}",
        o.stderr
    );
    for n in needles {
        assert!(
            o.stderr.contains(n),
            "{name}: stderr lacks {n:?}:\n{}",
            o.stderr
        );
    }
    assert!(!o.output_exists, "{name}: output folder was created");
}

#[test]
fn faster_than_light_object_is_named_with_its_speed() {
    let text =
        "[[object]]\nname = \"rocket\"\nmesh = \"builtin:sphere\"\nvelocity = [0.6, 0.8, 0.0]\n";
    expect_error(
        "ftl",
        text,
        &[],
        &[
            "scene.toml:4:",
            "object \"rocket\"",
            "|β| = 1",
            "below the speed of light",
        ],
    );
    let text =
        "[[object]]\nname = \"rocket\"\nmesh = \"builtin:sphere\"\nvelocity = [1.5, 0.0, 0.0]\n";
    expect_error("ftl2", text, &[], &["object \"rocket\"", "|β| = 1.5"]);
}

#[test]
fn faster_than_light_observer() {
    let text = format!("[observer]\nvelocity = [0.0, 0.0, -1.0]\n{GOOD_OBJECT}");
    expect_error(
        "ftl-observer",
        &text,
        &[],
        &["scene.toml:2:", "observer", "|β| = 1"],
    );
}

#[test]
fn non_finite_numbers_anywhere() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "c = inf\n",
            "scene.toml:1:",
            "c (the speed of light) must be a finite number",
        ),
        ("[time]\nstart = nan\n", "scene.toml:2:", "time.start"),
        ("[time]\nend = inf\n", "scene.toml:2:", "time.end"),
        (
            "[observer]\nposition = [0.0, nan, 0.0]\n",
            "scene.toml:2:",
            "observer.position",
        ),
        (
            "[observer]\nfov_deg = nan\n",
            "scene.toml:2:",
            "observer.fov_deg",
        ),
        (
            "[observer]\nlook = [0.0, 0.0, -inf]\n",
            "scene.toml:2:",
            "observer.look",
        ),
    ];
    for (i, (head, loc, what)) in cases.iter().enumerate() {
        let text = format!("{head}{GOOD_OBJECT}");
        expect_error(&format!("nonfinite{i}"), &text, &[], &[loc, what, "finite"]);
    }
    let text = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\nposition = [1.0, nan, 0.0]\n";
    expect_error(
        "nonfinite-obj",
        text,
        &[],
        &["scene.toml:4:", "object \"ship\": position", "finite"],
    );
    let text = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\nvelocity = [nan, 0.0, 0.0]\n";
    expect_error(
        "nonfinite-vel",
        text,
        &[],
        &["scene.toml:4:", "object \"ship\": velocity", "finite"],
    );
    let text = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\nscale = inf\n";
    expect_error("nonfinite-scale", text, &[], &["scene.toml:4:", "scale"]);
}

#[test]
fn unknown_keys_name_the_key_line_and_column() {
    let text = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\n  colour = [1.0, 0.0, 0.0]\n";
    expect_error(
        "unknown",
        text,
        &[],
        &["scene.toml:4:3", "unknown field `colour`"],
    );
    let text = format!("[observer]\nfov = 60.0\n{GOOD_OBJECT}");
    expect_error(
        "unknown2",
        &text,
        &[],
        &["scene.toml:2:1", "unknown field `fov`"],
    );
    let text = format!("[effect]\ndoppler = false\n{GOOD_OBJECT}");
    expect_error(
        "unknown3",
        &text,
        &[],
        &["scene.toml:1:", "unknown field `effect`"],
    );
}

#[test]
fn malformed_toml_gives_line_and_column() {
    let text = format!("name = \"x\"\n[time]\nframes = \n{GOOD_OBJECT}");
    expect_error("malformed", &text, &[], &["scene.toml:3:"]);
    let text = format!("[observer]\nposition = [0.0, 0.0\n{GOOD_OBJECT}");
    expect_error(
        "malformed2",
        &text,
        &[],
        &["scene.toml:3:1", "missing comma"],
    );
    let text = format!("[time]\nframes = \"many\"\n{GOOD_OBJECT}");
    expect_error(
        "wrongtype",
        &text,
        &[],
        &["scene.toml:2:10", "invalid type: string \"many\""],
    );
}

#[test]
fn missing_and_unreadable_mesh_files_name_the_path() {
    let text = "[[object]]\nname = \"ship\"\nmesh = \"nowhere/ship.obj\"\n";
    expect_error(
        "missing",
        text,
        &[],
        &["object \"ship\"", "nowhere/ship.obj", "cannot read"],
    );
    let text = "[[object]]\nname = \"ship\"\nmesh = \"broken.glb\"\n";
    expect_error(
        "broken-glb",
        text,
        &[("broken.glb", b"glTF\x02\x00\x00\x00garbage")],
        &["broken.glb", "not a valid glTF"],
    );
    let text = "[[object]]\nname = \"ship\"\nmesh = \"ship.stl\"\n";
    expect_error("stl", text, &[], &["scene.toml:3:", "ship.stl", ".obj"]);
    let text = "[[object]]\nname = \"ship\"\nmesh = \"builtin:teapot\"\n";
    expect_error(
        "teapot",
        text,
        &[],
        &["scene.toml:3:", "builtin:teapot", "sphere"],
    );
}

#[test]
fn empty_and_non_finite_meshes() {
    let text = "[[object]]\nname = \"ghost\"\nmesh = \"empty.obj\"\n";
    expect_error(
        "empty",
        text,
        &[("empty.obj", b"v 0 0 0\nv 1 0 0\n")],
        &["object \"ghost\"", "empty.obj", "empty"],
    );
    let text = "[[object]]\nname = \"nan\"\nmesh = \"nan.obj\"\n";
    expect_error(
        "nan-obj",
        text,
        &[("nan.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")],
        &["object \"nan\"", "nan.obj", "vertex 1", "non-finite"],
    );
    let text = "[[object]]\nname = \"flat\"\nmesh = \"flat.obj\"\n";
    expect_error(
        "all-degenerate",
        text,
        &[("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")],
        &["object \"flat\"", "empty"],
    );
}

#[test]
fn degenerate_triangles_are_dropped_with_a_warning_count() {
    let text = "[[object]]\nname = \"tri\"\nmesh = \"tri.obj\"\n";
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n";
    let o = run_scene("degenerate", text, &[("tri.obj", obj)]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(
        o.stderr.contains("dropped 2 degenerate triangle(s)"),
        "{}",
        o.stderr
    );
    assert!(o.output_exists);
}

#[test]
fn duplicate_names_and_bad_ranges() {
    let text = format!("{GOOD_OBJECT}{GOOD_OBJECT}");
    expect_error(
        "duplicate",
        &text,
        &[],
        &["scene.toml:5:", "duplicate object name \"ship\""],
    );
    let cases: &[(&str, &str)] = &[
        ("[time]\nframes = 0\n", "time.frames"),
        ("[time]\nframes = -3\n", "time.frames"),
        (
            "[time]\nstart = 5.0\nend = 1.0\n",
            "time.end = 1 is before time.start = 5",
        ),
        ("[observer]\nfov_deg = 0.0\n", "(0, 180)"),
        ("[observer]\nfov_deg = 180.0\n", "(0, 180)"),
        ("[observer]\nresolution = [0, 720]\n", "observer.resolution"),
        (
            "[observer]\nresolution = [1280, 0]\n",
            "observer.resolution",
        ),
        ("c = 0.0\n", "c (the speed of light) must be positive"),
        ("[observer]\nlook = [0.0, 0.0, 0.0]\n", "observer.look"),
        ("[observer]\nup = [0.0, 0.0, -2.0]\n", "not parallel"),
        ("[time]\nfps = 0.0\n", "time.fps"),
        (
            "[accuracy]\ndoppler_tolerance = -0.1\n",
            "accuracy.doppler_tolerance must be in 0..=10",
        ),
    ];
    for (i, (head, needle)) in cases.iter().enumerate() {
        let text = format!("{head}{GOOD_OBJECT}");
        expect_error(&format!("range{i}"), &text, &[], &["scene.toml:", needle]);
    }
    expect_error(
        "no-objects",
        "name = \"nothing\"\n",
        &[],
        &["no [[object]]"],
    );
    let text = "[[object]]\nname = \"s\"\nmesh = \"builtin:sphere\"\nsegments = 2\n";
    expect_error(
        "segments",
        text,
        &[],
        &["scene.toml:4:", "segments in 3..=4096"],
    );
    let text = "[[object]]\nname = \"s\"\nmesh = \"builtin:cube\"\nalbedo = [0.5, -0.1, 0.2]\n";
    expect_error(
        "albedo",
        text,
        &[],
        &["scene.toml:4:", "albedo must not be negative"],
    );
}

#[test]
fn bad_clock_patterns_are_named() {
    let cases: &[(&str, &str)] = &[
        (
            "length = 0.0\nwidth = 0.1\nperiod = 1.0\n",
            "pattern.length must be positive",
        ),
        (
            "length = 1.0\nwidth = -0.1\nperiod = 1.0\n",
            "pattern.width must be positive",
        ),
        (
            "length = 1.0\nwidth = 0.1\nperiod = 0.0\n",
            "pattern.period must be finite and non-zero",
        ),
        (
            "length = 1.0\nwidth = 0.1\nperiod = 1.0\naxis = [0.0, 0.0, 0.0]\n",
            "pattern.axis must not be zero",
        ),
        (
            "kind = \"spiral\"\nlength = 1.0\nwidth = 0.1\nperiod = 1.0\n",
            "pattern kind \"spiral\" is not \"hand\"",
        ),
        (
            "length = 1.0\nwidth = 0.1\nperiod = 1.0\nemission = { blackbody_k = 0.5 }\n",
            "pattern.emission.blackbody_k",
        ),
    ];
    for (i, (body, needle)) in cases.iter().enumerate() {
        let emission = if body.contains("emission") {
            ""
        } else {
            "emission = { blackbody_k = 3000 }\n"
        };
        let text = format!("{GOOD_OBJECT}[[object.pattern]]\n{body}{emission}");
        expect_error(
            &format!("pattern{i}"),
            &text,
            &[],
            &["scene.toml:", "object \"ship\"", needle],
        );
    }
}

#[test]
fn bad_command_line_arguments() {
    let dir = scratch("args");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, format!("[time]\nframes = 5\n{GOOD_OBJECT}")).unwrap();
    let out = dir.join("out");
    for args in [
        vec!["--frames", "3..9"],
        vec!["--frames", "4..2"],
        vec!["--frames", "x"],
        vec!["--jobs", "0"],
    ] {
        let o = relexport()
            .arg("export")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(args[0]), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}");
    }
    let o = relexport()
        .arg("export")
        .arg(dir.join("absent.toml"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("absent.toml"));
}

/// A scene built in code equals the same scene read from TOML (apart from the file location).
#[test]
fn scene_built_in_code_equals_the_same_scene_read_from_toml() {
    use glam::DVec3;
    use relexport::mesh::Builtin;
    use relexport::scene::{self, LightSpec, Lighting, MeshSource, ObjectSpec, SceneDescription};
    let text = "[time]\nend = 4.0\nframes = 5\n[observer]\nlook = [0.0, 0.0, -2.0]\n\
                up = [0.0, 1.0, 1.0]\n[[light]]\ndirection = [0.0, 2.0, 0.0]\n\
                [[object]]\nname = \" ball \"\nmesh = \"builtin:sphere\"\n\
                position = [-4.0, 0.0, -10.0]\nvelocity = [0.9, 0.0, 0.0]\nalbedo = [0.2, 0.4, 0.6]\n";
    let mut read = scene::parse(text, "s.toml").unwrap();
    assert!(read.objects[0].location.is_some());
    read.objects[0].location = None;

    let mut ball = ObjectSpec::new(" ball ", MeshSource::builtin(Builtin::Sphere)).moving(
        DVec3::new(-4.0, 0.0, -10.0),
        relexport::Beta::new(DVec3::new(0.9, 0.0, 0.0)).unwrap(),
    );
    ball.albedo = Some(DVec3::new(0.2, 0.4, 0.6));
    let mut built = SceneDescription::new(vec![ball]);
    built.time = scene::TimeSpec::new(0.0, 4.0, 5);
    built.observer.look = DVec3::new(0.0, 0.0, -2.0);
    built.observer.up = DVec3::new(0.0, 1.0, 1.0);
    built.lighting = Lighting::new(vec![LightSpec {
        kind: scene::LightKind::Distant {
            direction: DVec3::new(0.0, 2.0, 0.0),
        },
        ..LightSpec::DEFAULT
    }]);
    assert_eq!(built.clone().checked().unwrap(), read);
}

/// The programmatic checks and the TOML reader apply the same rules with the same messages.
#[test]
fn scene_built_in_code_is_refused_with_the_readers_message() {
    use glam::DVec3;
    use relexport::scene::{self, SceneDescription, ToleranceSpec};
    type Edit = fn(&mut SceneDescription);
    let cases: [(&str, Edit); 10] = [
        ("c = 0.0\n", |s| s.c = 0.0),
        ("[time]\nstart = 2.0\nend = 1.0\n", |s| {
            s.time.start = 2.0;
            s.time.end = 1.0
        }),
        ("[time]\nfps = -1.0\n", |s| s.time.fps = -1.0),
        ("[observer]\nfov_deg = 200.0\n", |s| {
            s.observer.fov_deg = 200.0
        }),
        ("[observer]\nup = [0.0, 0.0, -1.0]\n", |s| {
            s.observer.up = DVec3::NEG_Z
        }),
        ("[observer]\nresolution = [0, 10]\n", |s| {
            s.observer.resolution = [0, 10]
        }),
        ("[ambient]\nintensity = -1.0\n", |s| {
            s.lighting.ambient = -1.0
        }),
        ("[colour]\nexposure = 0.0\n", |s| s.colour.exposure = 0.0),
        ("[accuracy]\ntolerance_px = -0.5\n", |s| {
            s.accuracy.tolerance = ToleranceSpec::Pixels(-0.5)
        }),
        ("[accuracy]\nmax_depth = 30\n", |s| {
            s.accuracy.max_depth = 30
        }),
    ];
    for (toml, edit) in cases {
        let text = format!("{toml}{GOOD_OBJECT}");
        let read = scene::parse(&text, "s.toml").unwrap_err();
        let mut built = scene::parse(GOOD_OBJECT, "s.toml").unwrap();
        edit(&mut built);
        let checked = built.checked().unwrap_err();
        assert_eq!(checked.message, read.message, "{toml}");
        assert_eq!(checked.kind, read.kind, "{toml}");
        assert!(
            checked.location.is_none() && read.location.is_some(),
            "{toml}"
        );
    }
    // Object rules: scale, albedo, duplicate names.
    let two = format!("{GOOD_OBJECT}{GOOD_OBJECT}");
    let read = scene::parse(&two, "s.toml").unwrap_err();
    let mut built = scene::parse(GOOD_OBJECT, "s.toml").unwrap();
    built.objects.push(built.objects[0].clone());
    assert_eq!(built.clone().checked().unwrap_err().message, read.message);
    built.objects.pop();
    built.objects[0].scale = DVec3::new(1.0, 0.0, 1.0);
    let read = scene::parse(&format!("{GOOD_OBJECT}scale = [1.0, 0.0, 1.0]\n"), "s.toml");
    assert_eq!(
        built.checked().unwrap_err().message,
        read.unwrap_err().message
    );
}
