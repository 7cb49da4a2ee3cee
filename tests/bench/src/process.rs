//! The bench sections that time what a user waits for: whole processes.
//!
//! * `process`: `relexport export` of a moving UV sphere (523,266 vertices, 20 frames) as whole
//!   commands, subdivision off, with nothing able to split (`max_depth = 0`) and at the default
//!   0.5 px, next to writing the same bytes to the same file system and to the numpy peer doing
//!   the same job (`scripts/peer_numpy.py --export`, checked to write the same vertices); the
//!   two-thread speed-up next to the machine's own capacity (two one-thread processes side by
//!   side); peak memory; and the `--timings` breakdown of each run.
//! * `preview`: `relexport preview` of a one-million-triangle frame in view against pyvista's
//!   whole process and its re-render of the same .glb, after checking that both images show the
//!   object (coverage share and agreement of the two masks).
//!
//! Whole processes run in a RAM-backed folder (`/dev/shm`) where there is one, so that the disk
//! is not what is measured.

use crate::sections::{
    export_peak, interleaved_rounds, median, round_ratio, write_csv, BenchOptions,
};
use anyhow::Context;
use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Segments of the bench sphere: 1024 around, 512 rings, 523,266 welded vertices.
const SEGMENTS: u32 = 1024;
/// Frames of the whole-process export.
const FRAMES: u32 = 20;

/// A scratch folder on a RAM-backed file system when there is one, else under the output.
fn scratch(o: &BenchOptions, name: &str) -> anyhow::Result<PathBuf> {
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.join(format!("relexport-bench-{}", std::process::id()))
    } else {
        o.out.join("scratch")
    };
    let dir = base.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(dir)
}

fn sphere_scene(accuracy: &str) -> String {
    format!(
        "name = \"bench sphere\"\n[time]\nstart = 0.0\nend = 2.0\nframes = {FRAMES}\n\
         [observer]\nfov_deg = 60.0\nresolution = [1280, 720]\n\
         [effects]\ndoppler = false\nsearchlight = false\nillumination_aberration = false\n\
         [accuracy]\n{accuracy}\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = {SEGMENTS}\nscale = 3.0\n\
         position = [-2.0, 0.0, -20.0]\nvelocity = [0.9, 0.0, 0.1]\n"
    )
}

/// What a finished command printed.
struct Printed {
    stdout: String,
    stderr: String,
}

/// Runs a command to completion: its wall time and what it printed.
fn timed(cmd: &mut Command) -> anyhow::Result<(f64, Printed)> {
    let started = Instant::now();
    let out = cmd
        .output()
        .with_context(|| format!("cannot run {cmd:?}"))?;
    let secs = started.elapsed().as_secs_f64();
    let printed = Printed {
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    anyhow::ensure!(out.status.success(), "{cmd:?} failed:\n{}", printed.stderr);
    Ok((secs, printed))
}

/// The last line a peer printed, as JSON.
fn json_line(printed: &Printed, who: &str) -> anyhow::Result<serde_json::Value> {
    serde_json::from_str(printed.stdout.trim().lines().last().unwrap_or(""))
        .with_context(|| format!("{who} said: {}{}", printed.stdout, printed.stderr))
}

/// Runs a command, keeping the first error in `slot` (for closures timed by [`interleaved`]).
fn run_into(slot: &RefCell<Option<anyhow::Error>>, cmd: anyhow::Result<Command>) {
    let r = cmd.and_then(|mut c| timed(&mut c).map(|_| ()));
    if let Err(e) = r {
        slot.borrow_mut().get_or_insert(e);
    }
}

fn relexport() -> anyhow::Result<Command> {
    Ok(Command::new(crate::relexport_binary()?))
}

fn export_cmd(scene: &Path, out: &Path, jobs: usize) -> anyhow::Result<Command> {
    let _ = std::fs::remove_dir_all(out);
    let mut c = relexport()?;
    c.args(["export", "--quiet", "--jobs", &jobs.to_string()])
        .arg(scene)
        .arg("-o")
        .arg(out);
    Ok(c)
}

/// The `process` section.
pub fn process(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let dir = scratch(o, "process")?;
    let variants = [
        ("subdivision off", "subdivide = false"),
        ("max_depth = 0", "max_depth = 0"),
        ("default (0.5 px)", "tolerance_px = 0.5"),
    ];
    let scenes: Vec<PathBuf> = variants
        .iter()
        .enumerate()
        .map(|(i, (_, acc))| {
            let p = dir.join(format!("sphere_{i}.toml"));
            std::fs::write(&p, sphere_scene(acc)).map(|_| p)
        })
        .collect::<Result<_, _>>()?;
    let threads = rayon::current_num_threads();
    let frames_dir = dir.join("frames");
    // The frames as written, to time writing the same bytes again.
    timed(&mut export_cmd(&scenes[0], &frames_dir, threads)?)?;
    let mut written: Vec<(String, Vec<u8>)> = Vec::new();
    for entry in std::fs::read_dir(&frames_dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".glb") {
            written.push((name, std::fs::read(entry.path())?));
        }
    }
    written.sort();
    let bytes_per_frame = written.first().map_or(0, |w| w.1.len());
    anyhow::ensure!(written.len() == FRAMES as usize, "expected {FRAMES} frames");
    let vertices = u64::from(SEGMENTS) * u64::from(SEGMENTS / 2 - 1) + 2;
    // The numpy peer must do the same work: the same vertices, the same vertex bytes.
    let peer_dir = dir.join("numpy");
    let peer = match &o.python {
        Some(py) => {
            let script = crate::repo().join("scripts/peer_numpy.py");
            let (_, printed) = timed(
                Command::new(py)
                    .arg(&script)
                    .args(["--export", &SEGMENTS.to_string(), &FRAMES.to_string()])
                    .arg(&peer_dir),
            )?;
            let v = json_line(&printed, "the numpy peer")?;
            anyhow::ensure!(
                v["vertices"].as_u64() == Some(vertices),
                "the numpy peer wrote {} vertices, relexport {vertices}: not the same work",
                v["vertices"]
            );
            let peer_bytes = v["bytes_per_frame"].as_u64().unwrap_or(0) as usize;
            anyhow::ensure!(
                peer_bytes <= bytes_per_frame && peer_bytes * 1000 >= bytes_per_frame * 999,
                "the numpy peer wrote {peer_bytes} bytes per frame, relexport {bytes_per_frame} \
                 (vertex data plus the glTF header): not the same work"
            );
            Some((py.clone(), script))
        }
        None => None,
    };
    let failure = RefCell::new(None);
    let out_dirs: Vec<PathBuf> = (0..variants.len())
        .map(|i| dir.join(format!("out_{i}")))
        .collect();
    let copy_dir = dir.join("copy");
    let mut runs: Vec<Box<dyn FnMut() + '_>> = Vec::new();
    for (scene, out) in scenes.iter().zip(&out_dirs) {
        let failure = &failure;
        runs.push(Box::new(move || {
            run_into(failure, export_cmd(scene, out, threads))
        }));
    }
    {
        let (failure, written, copy_dir) = (&failure, &written, &copy_dir);
        runs.push(Box::new(move || {
            let _ = std::fs::remove_dir_all(copy_dir);
            let r = std::fs::create_dir_all(copy_dir).and_then(|_| {
                written
                    .iter()
                    .try_for_each(|(name, bytes)| std::fs::write(copy_dir.join(name), bytes))
            });
            if let Err(e) = r {
                failure.borrow_mut().get_or_insert(e.into());
            }
        }));
    }
    if let Some((py, script)) = &peer {
        let (failure, peer_dir) = (&failure, &peer_dir);
        runs.push(Box::new(move || {
            let _ = std::fs::remove_dir_all(peer_dir);
            let mut c = Command::new(py);
            c.arg(script)
                .args(["--export", &SEGMENTS.to_string(), &FRAMES.to_string()])
                .arg(peer_dir);
            run_into(failure, Ok(c));
        }));
    }
    let mut refs: Vec<&mut dyn FnMut()> = runs
        .iter_mut()
        .map(|b| &mut **b as &mut dyn FnMut())
        .collect();
    let rounds = interleaved_rounds(o.repeats.max(7), &mut refs);
    drop(refs);
    drop(runs);
    if let Some(e) = failure.into_inner() {
        return Err(e);
    }
    let write_row = variants.len();
    // Per row: its median, and the medians of its per-round ratios to the first row and to
    // writing the bytes (each against the other run of the same round).
    let results: Vec<(f64, f64, f64)> = (0..rounds.len())
        .map(|i| {
            (
                median(rounds[i].clone()),
                round_ratio(&rounds, i, 0),
                round_ratio(&rounds, i, write_row),
            )
        })
        .collect();
    let vertex_frames = vertices as f64 * f64::from(FRAMES);
    let _ = writeln!(
        report,
        "\n## Whole process: export of a moving sphere, {vertices} vertices × {FRAMES} frames, {threads} threads\n"
    );
    let _ = writeln!(
        report,
        "Each row is a whole command (start to exit, scene to {FRAMES} .glb files of {:.1} MB in a \
         RAM-backed folder), all rows interleaved round by round, {} rounds; ratios are medians \
         of the per-round ratios against the first row and against writing the bytes.\n",
        bytes_per_frame as f64 / 1e6,
        rounds[0].len()
    );
    let _ = writeln!(
        report,
        "| run | whole process | M vertex-frames/s | vs subdivision off | vs writing the bytes |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|");
    let mut rows = Vec::new();
    let mut names: Vec<String> = variants
        .iter()
        .map(|(n, _)| format!("relexport export, {n}"))
        .collect();
    names.push("writing the same bytes (std::fs::write, same folder)".into());
    if peer.is_some() {
        names.push("numpy peer (scripts/peer_numpy.py --export), same vertices and bytes".into());
    }
    for (name, (t, ratio, to_write)) in names.iter().zip(&results) {
        let _ = writeln!(
            report,
            "| {name} | {t:.3} s | {:.2} | {ratio:.2}× | {to_write:.2}× |",
            vertex_frames / t / 1e6,
        );
        rows.push(format!("\"{name}\",{t:.6},{ratio:.4},{to_write:.4}"));
    }
    // Threads: the speed-up next to the machine's capacity, measured in the same rounds.
    let default_scene = &scenes[2];
    let pair_dirs = [dir.join("pair_a"), dir.join("pair_b")];
    let failure = RefCell::new(None);
    let (mut t1, mut t2, mut tp) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..o.repeats.min(5) {
        for (jobs, times) in [(1, &mut t1), (2, &mut t2)] {
            let s = Instant::now();
            run_into(&failure, export_cmd(default_scene, &out_dirs[2], jobs));
            times.push(s.elapsed().as_secs_f64());
        }
        let s = Instant::now();
        let children: Vec<_> = pair_dirs
            .iter()
            .map(|d| export_cmd(default_scene, d, 1).and_then(|mut c| Ok(c.spawn()?)))
            .collect::<anyhow::Result<_>>()?;
        for mut c in children {
            anyhow::ensure!(c.wait()?.success(), "a side-by-side export failed");
        }
        tp.push(s.elapsed().as_secs_f64());
    }
    if let Some(e) = failure.into_inner() {
        return Err(e);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (t1, t2, tp) = (median(t1), median(t2), median(tp));
    let _ = writeln!(
        report,
        "\nThreads (default accuracy): one thread {t1:.3} s, two threads {t2:.3} s — a speed-up of \
         {:.2}×; two independent one-thread processes side by side took {tp:.3} s for twice the \
         work, so this machine's two cores give {:.2}× one core's throughput. The speed-up is \
         {:.0} % of what the machine can give.",
        t1 / t2,
        2.0 * t1 / tp,
        100.0 * (t1 / t2) / (2.0 * t1 / tp)
    );
    let (secs, peak) = export_peak(&scenes[0], &dir.join("peak"))?;
    let _ = writeln!(
        report,
        "\nPeak memory, subdivision off, one worker: {:.1} MiB, {:.0} B per vertex ({secs:.2} s).",
        peak as f64 / (1 << 20) as f64,
        peak as f64 / vertices as f64
    );
    let _ = writeln!(
        report,
        "\nWhere the time goes (`relexport export --timings`, one run each):\n"
    );
    for ((name, _), scene) in variants.iter().zip(&scenes) {
        let mut c = export_cmd(scene, &out_dirs[0], threads)?;
        c.arg("--timings");
        let (_, printed) = timed(&mut c)?;
        let _ = writeln!(report, "{name}:\n\n```text\n{}```\n", printed.stderr);
    }
    let _ = std::fs::remove_dir_all(&dir);
    write_csv(
        &o.out,
        "process.csv",
        "run,median_s,ratio_to_first,ratio_to_write",
        &rows,
    )
}

/// The `preview` section.
pub fn preview(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let Some(py) = &o.python else {
        let _ = writeln!(
            report,
            "\n(preview against pyvista not measured: pass --python.)"
        );
        return Ok(());
    };
    let dir = scratch(o, "preview")?;
    // A sphere of 998,000 triangles coming almost straight at the observer: in view, and
    // colourful (D > 1); shadows off (they have their own section), so both renderers draw the
    // frame the earlier recorded runs drew.
    let scene = dir.join("sphere.toml");
    std::fs::write(
        &scene,
        "name = \"preview sphere\"\n[time]\nframes = 1\n[observer]\nfov_deg = 60.0\nresolution = [1280, 720]\n\
         [effects]\nshadows = false\n[[light]]\ndirection = [0.3, 1.0, 0.5]\nspectrum = { blackbody_k = 5800 }\n[ambient]\nintensity = 0.2\n\
         [accuracy]\nsubdivide = false\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 1000\nscale = 5.0\n\
         position = [0.0, 0.0, -8.0]\nvelocity = [0.0, 0.0, 0.6]\nalbedo = [0.7, 0.4, 0.2]\n",
    )?;
    let frames = dir.join("frames");
    timed(&mut export_cmd(
        &scene,
        &frames,
        rayon::current_num_threads(),
    )?)?;
    let glb = frames.join("frame_00000.glb");
    let (ours_png, ours_mask, peer_mask) = (
        dir.join("ours.png"),
        dir.join("ours_mask.png"),
        dir.join("peer_mask.png"),
    );
    let script = crate::repo().join("scripts/peer_pyvista.py");
    let repeats = o.repeats.min(5);
    let mut ours = Vec::new();
    let mut peer_whole = Vec::new();
    let mut peer_rerender = 0.0;
    for round in 0..=repeats {
        let mut c = relexport()?;
        c.args(["preview", "--quiet", "--frame", "0"])
            .arg(&scene)
            .arg("-o")
            .arg(&ours_png)
            .arg("--coverage")
            .arg(&ours_mask);
        let (t, _) = timed(&mut c)?;
        let mut p = Command::new(py);
        p.arg(&script)
            .arg(&glb)
            .args(["1280", "720", "60", &repeats.to_string()])
            .arg(&peer_mask);
        let (tp, printed) = timed(&mut p)?;
        let v = json_line(&printed, "the pyvista peer")?;
        if round > 0 {
            ours.push(t);
            peer_whole.push(tp);
            peer_rerender = v["median_s"].as_f64().context("no re-render time")?;
        }
    }
    // Both must show the object, and the same object.
    let load = |p: &Path| -> anyhow::Result<image::GrayImage> {
        Ok(image::open(p)
            .with_context(|| format!("cannot read {}", p.display()))?
            .to_luma8())
    };
    let (a, b) = (load(&ours_mask)?, load(&peer_mask)?);
    anyhow::ensure!(
        a.dimensions() == b.dimensions(),
        "the two images differ in size"
    );
    let (mut ia, mut ib, mut both) = (0u64, 0u64, 0u64);
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        let (x, y) = (pa[0] > 127, pb[0] > 127);
        ia += u64::from(x);
        ib += u64::from(y);
        both += u64::from(x && y);
    }
    let total = u64::from(a.width()) * u64::from(a.height());
    let (share_a, share_b) = (ia as f64 / total as f64, ib as f64 / total as f64);
    let iou = both as f64 / (ia + ib - both).max(1) as f64;
    anyhow::ensure!(
        share_a >= 0.05 && share_b >= 0.05 && iou >= 0.95,
        "the preview bench's images do not show the same object: relexport covers {:.1} %, \
         pyvista {:.1} % of the pixels, agreement (IoU) {iou:.3}; no ratio is reported",
        100.0 * share_a,
        100.0 * share_b
    );
    // The rasterizer alone, in process, on the same frame, re-rendered with its buffers kept
    // (as VTK's re-render keeps its own).
    let loaded = relexport_exporters::export::load_scene(&scene)?;
    let frame = loaded.plan.frame(0);
    let mut raster = relexport::raster::Rasterizer::default();
    let t_raster = crate::sections::median_secs(repeats, || {
        std::hint::black_box(relexport_exporters::preview::render_frame_into(
            &mut raster,
            &loaded.plan,
            &frame,
            Some([1280, 720]),
        ));
    });
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (ours, peer_whole) = (median(ours), median(peer_whole));
    let tris = frame.triangle_count(&loaded.plan);
    let _ = writeln!(
        report,
        "\n## Preview in time-to-image: {tris} triangles in view, 1280×720\n\n\
         Both images show the sphere: relexport covers {:.1} % of the pixels, pyvista {:.1} %, and \
         the two coverage masks agree to IoU {iou:.3}.\n\n\
         | | relexport | pyvista (VTK, off-screen) | ratio |\n|---|---|---|---|\n\
         | whole process (start, read, render, write the image) | {:.3} s | {:.3} s | {:.1}× |\n\
         | render alone | {:.1} ms | {:.1} ms (re-render + screenshot) | {:.1}× |",
        100.0 * share_a,
        100.0 * share_b,
        ours,
        peer_whole,
        peer_whole / ours,
        t_raster * 1e3,
        peer_rerender * 1e3,
        peer_rerender / t_raster
    );
    let _ = std::fs::remove_dir_all(&dir);
    write_csv(
        &o.out,
        "preview.csv",
        "triangles,relexport_whole_s,pyvista_whole_s,relexport_raster_s,pyvista_rerender_s,iou",
        &[format!(
            "{tris},{ours:.6},{peer_whole:.6},{t_raster:.6},{peer_rerender:.6},{iou:.4}"
        )],
    )
}
