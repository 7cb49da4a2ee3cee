//! Shards: exports of parts of one scene into one folder — at the same time, killed midway,
//! from another scene — end with a manifest that lists every complete frame and nothing else.

use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const FRAMES: u32 = 48;

/// A small moving scene of `FRAMES` frames.
fn small_scene(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "name = \"{name}\"\n[time]\nend = 4.0\nframes = {FRAMES}\n[[object]]\nname = \"a\"\n\
             mesh = \"builtin:sphere\"\nsegments = 16\nposition = [-2.0, 0.0, -8.0]\n\
             velocity = [0.8, 0.0, 0.0]\n"
        ),
    )
    .unwrap();
    path
}

fn export_cmd(scene: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = relexport();
    c.arg("export")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .args(["--quiet", "--jobs", "1"])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Every frame file the manifest lists exists and is a complete .glb; every frame file in the
/// folder parses; returns the listed indices.
fn check_complete(out: &Path) -> Vec<u32> {
    let m = manifest(out);
    for f in &m.frames {
        let path = out.join(&f.file);
        let doc = gltf::Gltf::open(&path)
            .unwrap_or_else(|e| panic!("{} is listed but not complete: {e}", path.display()));
        assert!(doc.meshes().count() > 0);
    }
    for e in std::fs::read_dir(out).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("frame_") && name.ends_with(".glb") {
            gltf::Gltf::open(e.path()).unwrap_or_else(|err| panic!("{name}: {err}"));
        }
    }
    m.frames.iter().map(|f| f.index).collect()
}

#[test]
fn eight_concurrent_shards_never_lose_a_frame() {
    let dir = scratch("shards-concurrent");
    let scene = small_scene(&dir, "ships");
    let per = FRAMES / 8;
    for round in 0..20 {
        let out = dir.join(format!("out{round}"));
        let children: Vec<_> = (0..8)
            .map(|s| {
                let range = format!("{}..{}", s * per, s * per + per - 1);
                export_cmd(&scene, &out, &["--frames", &range])
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let listed = check_complete(&out);
        assert_eq!(
            listed,
            (0..FRAMES).collect::<Vec<_>>(),
            "round {round}: the manifest lost frames"
        );
    }
}

#[test]
fn a_killed_shard_leaves_only_complete_frames_and_a_rerun_completes_the_folder() {
    let dir = scratch("shards-kill");
    // Heavy enough per frame that the kill lands midway.
    let scene = heavy_scene(&dir, 400, 256);
    let out = dir.join("out");
    let mut child = export_cmd(&scene, &out, &["--frames", "0..399"])
        .spawn()
        .unwrap();
    // Wait (bounded) until the manifest lists a few frames, then kill without warning.
    let started = std::time::Instant::now();
    loop {
        let listed = std::fs::read(out.join("sequence.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .and_then(|v| v["frames"].as_array().map(Vec::len))
            .unwrap_or(0);
        if listed >= 3 {
            break;
        }
        assert!(
            started.elapsed().as_secs() < 120,
            "no frame listed after 120 s"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let listed = check_complete(&out);
    assert!(listed.len() >= 3 && listed.len() < 400, "{}", listed.len());
    // Listed frames are exactly the first ones (one worker, in order).
    assert_eq!(listed, (0..listed.len() as u32).collect::<Vec<_>>());

    let o = export_cmd(&scene, &out, &["--frames", "0..399"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(check_complete(&out), (0..400).collect::<Vec<_>>());
    let leftovers: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "stale temporaries: {leftovers:?}");
}

#[test]
fn a_bundle_export_killed_midway_leaves_parts_that_the_next_export_removes() {
    let dir = scratch("bundle-kill");
    let scene = heavy_scene(&dir, 400, 256);
    let out = dir.join("out");
    let args = ["--frames", "0..399", "--bundle", "--bundle-max-mb", "8"];
    let mut child = export_cmd(&scene, &out, &args).spawn().unwrap();
    let names = |out: &Path| -> Vec<String> {
        std::fs::read_dir(out)
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default()
    };
    // Wait (bounded) until two bundle parts wait for their final names, then SIGKILL.
    let started = std::time::Instant::now();
    while names(&out).iter().filter(|n| n.ends_with(".part")).count() < 2 {
        assert!(
            started.elapsed().as_secs() < 120,
            "no bundle part after 120 s"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let parts: Vec<String> = names(&out)
        .into_iter()
        .filter(|n| n.starts_with(".sequence_part_") && n.ends_with(".part"))
        .collect();
    assert!(parts.len() >= 2, "{parts:?}");
    // The next export into the folder (here a short one) removes them, and the temporaries.
    let o = export_cmd(&scene, &out, &["--frames", "0..1", "--bundle"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let left: Vec<String> = names(&out)
        .into_iter()
        .filter(|n| n.ends_with(".part") || n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
}

#[test]
fn a_shard_of_another_scene_is_refused_naming_both_and_replace_starts_anew() {
    let dir = scratch("shards-mismatch");
    let (a, b) = (small_scene(&dir, "alpha"), small_scene(&dir, "beta"));
    let out = dir.join("out");
    assert!(export_cmd(&a, &out, &["--frames", "0..3"])
        .status()
        .unwrap()
        .success());
    let before = std::fs::read(out.join("sequence.json")).unwrap();
    let o = export_cmd(&b, &out, &["--frames", "4..7"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("scene \"alpha\"")
            && err.contains("scene \"beta\"")
            && err.contains("--replace"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("sequence.json")).unwrap(), before);
    assert!(
        !out.join("frame_00004.glb").exists(),
        "a refused shard wrote a frame"
    );

    // The same scene with other settings is another source too.
    let text = std::fs::read_to_string(&a).unwrap();
    std::fs::write(&a, text.replace("end = 4.0", "end = 5.0")).unwrap();
    let o = export_cmd(&a, &out, &["--frames", "4..7"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "changed settings were merged");

    let o = export_cmd(&b, &out, &["--frames", "4..7", "--replace"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = manifest(&out);
    assert_eq!(m.scene, "beta");
    assert_eq!(check_complete(&out), vec![4, 5, 6, 7]);
    assert!(
        !out.join("frame_00000.glb").exists(),
        "alpha's frames were left behind"
    );
}

#[test]
fn a_foreign_sequence_json_is_refused_and_kept() {
    let dir = scratch("shards-foreign");
    let scene = small_scene(&dir, "ships");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for foreign in [
        &b"{\"hello\": 1}\n"[..],
        b"not json",
        b"{\"format\": \"relexport-sequence\", \"version\": 7}",
    ] {
        std::fs::write(out.join("sequence.json"), foreign).unwrap();
        for replace in [false, true] {
            let extra: &[&str] = if replace { &["--replace"] } else { &[] };
            let o = export_cmd(&scene, &out, extra).output().unwrap();
            assert_eq!(o.status.code(), Some(1));
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains("sequence.json") && err.contains("refusing"),
                "{err}"
            );
            assert_eq!(std::fs::read(out.join("sequence.json")).unwrap(), foreign);
            assert!(!out.join("frame_00000.glb").exists());
        }
    }
}

#[test]
fn sharded_bundles_keep_their_own_files_and_merge_in_the_manifest() {
    let dir = scratch("shards-bundle");
    let scene = small_scene(&dir, "ships");
    let out = dir.join("out");
    for range in ["0..23", "24..47"] {
        let o = export_cmd(&scene, &out, &["--frames", range, "--bundle"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let m = manifest(&out);
    let files: Vec<(String, [u32; 2])> = m
        .bundle
        .iter()
        .map(|b| (b.file.clone(), b.frames))
        .collect();
    assert_eq!(
        files,
        vec![
            ("sequence_00000-00023.glb".to_string(), [0, 23]),
            ("sequence_00024-00047.glb".to_string(), [24, 47]),
        ]
    );
    // The whole scene re-exported as one bundle replaces both shards' bundles.
    let o = export_cmd(&scene, &out, &["--bundle"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = manifest(&out);
    assert_eq!(m.bundle.len(), 1);
    assert_eq!(m.bundle[0].file, "sequence.glb");
    assert!(!out.join("sequence_00000-00023.glb").exists());
    assert!(!out.join("sequence_00024-00047.glb").exists());
    assert_eq!(check_complete(&out), (0..FRAMES).collect::<Vec<_>>());
}

#[test]
fn shards_prints_balanced_ranges_that_cover_the_scene() {
    let dir = scratch("shards-ranges");
    let scene = small_scene(&dir, "ships");
    let run = |args: &[&str]| {
        let o = relexport()
            .arg("shards")
            .arg(&scene)
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    // 48 frames in 5 shards: 10, 10, 10, 9, 9.
    let (code, out, _) = run(&["--count", "5"]);
    assert_eq!(code, Some(0));
    assert_eq!(out, "0..9\n10..19\n20..29\n30..38\n39..47\n");
    assert_eq!(run(&["--count", "5", "--index", "3"]).1, "30..38\n");
    assert_eq!(run(&["--count", "48"]).1.lines().count(), 48);
    for bad in [
        &["--count", "0"][..],
        &["--count", "49"],
        &["--count", "5", "--index", "5"],
    ] {
        let (code, _, err) = run(bad);
        assert_eq!(code, Some(1), "{bad:?}");
        assert!(err.contains(bad[bad.len() - 2]), "{bad:?}: {err}");
    }
}

#[test]
fn verify_reports_missing_frames_and_incomplete_files() {
    let dir = scratch("shards-verify");
    let scene = small_scene(&dir, "ships");
    let out = dir.join("out");
    let verify = |extra: &[&str]| {
        let o = relexport()
            .arg("verify")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
        )
    };
    assert_eq!(verify(&[]).0, Some(1), "no folder yet");
    assert!(export_cmd(&scene, &out, &["--frames", "0..9"])
        .status()
        .unwrap()
        .success());
    assert!(export_cmd(&scene, &out, &["--frames", "20..47"])
        .status()
        .unwrap()
        .success());
    let (code, text) = verify(&[]);
    assert_eq!(code, Some(1));
    assert!(
        text.contains("10 of 48 frame(s) not listed: 10..19"),
        "{text}"
    );
    let (code, text) = verify(&["--partial"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(export_cmd(&scene, &out, &["--frames", "10..19"])
        .status()
        .unwrap()
        .success());
    let (code, text) = verify(&[]);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("48 of 48 frame(s) listed and complete"),
        "{text}"
    );
    // A frame cut short after the fact is named.
    let f = out.join("frame_00007.glb");
    let bytes = std::fs::read(&f).unwrap();
    std::fs::write(&f, &bytes[..bytes.len() / 2]).unwrap();
    let (code, text) = verify(&["--partial"]);
    assert_eq!(code, Some(1));
    assert!(text.contains("frame_00007.glb: is incomplete"), "{text}");
}

#[test]
fn an_export_that_cannot_fit_in_memory_is_refused_before_it_starts() {
    let dir = scratch("memory");
    let scene = dir.join("big.toml");
    // 523,266 vertices: about 84 MB + 523k × (160 + 80 per worker) bytes: 0.21 GB with one
    // worker, 0.25 GB with two.
    std::fs::write(
        &scene,
        "[accuracy]\nsubdivide = false\n[[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\n\
         segments = 1024\nposition = [0.0, 0.0, -20.0]\nvelocity = [0.9, 0.0, 0.0]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let run = |bytes: &str, jobs: &str| {
        let o = relexport()
            .args(["export", "--quiet", "--jobs", jobs])
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .env("RELEXPORT_MEMORY_BYTES", bytes)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = run("100000000", "2");
    assert_eq!(code, Some(1));
    assert!(
        err.contains("needs about 0.25 GB") && err.contains("even one worker"),
        "{err}"
    );
    assert!(!out.exists(), "a refused export created its folder");
    let (code, err) = run("230000000", "2");
    assert_eq!(code, Some(1));
    assert!(err.contains("use --jobs 1"), "{err}");
    let (code, err) = run("230000000", "1");
    assert_eq!(code, Some(0), "{err}");
    // check states the estimate.
    let o = relexport()
        .arg("check")
        .arg(&scene)
        .env("RELEXPORT_MEMORY_BYTES", "24000000000")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("memory: about") && text.contains("523266 vertices"),
        "{text}"
    );
    assert!(text.contains("24.0 GB available"), "{text}");
}
