//! The in-process bench sections: what every stage and knob costs, measured on this machine.
//!
//! Each section prints a table and writes a CSV into the output folder. Times are medians over
//! repeated runs; ratios are between numbers measured side by side in the same run.

use anyhow::Context;
use relexport::scene::{self, MeshSource};
use relexport::Plan;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How much to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Repeats per measurement (the median is reported). Default value: 7.
    pub repeats: usize,
    /// Vertices of the kernel and colour meshes (a UV sphere of about this many). Default
    /// value: 500 000.
    pub vertices: usize,
    /// Output folder for the CSV files.
    pub out: PathBuf,
    /// Python with numpy for the numpy peer, if any.
    pub python: Option<PathBuf>,
    /// Sections to run: "kernel", "colour", "effects".
    pub sections: Vec<String>,
}

/// Median wall time of `f` over `repeats` runs, seconds.
pub fn median_secs(repeats: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    let mut t: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn plan_from(text: &str) -> anyhow::Result<Plan> {
    plan_scene(scene::parse(text, "bench scene")?)
}

/// Plans a scene whose objects are builtins.
fn plan_scene(desc: scene::SceneDescription) -> anyhow::Result<Plan> {
    let meshes = desc
        .objects
        .iter()
        .map(builtin_mesh)
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(Plan::try_new(desc, meshes)?)
}

/// The mesh of a bench object (always a builtin).
fn builtin_mesh(o: &scene::ObjectSpec) -> anyhow::Result<relexport::mesh::Mesh> {
    match &o.mesh {
        MeshSource::Builtin { shape, segments } => Ok(shape.mesh(*segments)?),
        MeshSource::File(f) => anyhow::bail!("bench scenes use builtins, not {f}"),
    }
}

fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start worker threads")
}

/// Segments of a UV sphere with about `vertices` vertices (segments × segments/2).
fn sphere_segments(vertices: usize) -> u32 {
    ((2.0 * vertices as f64).sqrt().round() as u32).clamp(8, 4096)
}

/// The sections' sphere, lit by a distant light, shadows off: these sections measure the solve
/// and the colour (the `lights` section measures shadow rays).
fn sphere_scene(vertices: usize, effects: &str, colour: &str) -> String {
    format!(
        "[time]\nend = 10.0\nframes = 11\n[effects]\nshadows = false\n{effects}\n{colour}\n[[light]]\ndirection = [0.3, 1.0, 0.5]\n\
         spectrum = {{ blackbody_k = 5800 }}\n[ambient]\nintensity = 0.2\n[accuracy]\nsubdivide = false\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = {}\nscale = 2.0\n\
         position = [-8.0, 0.0, -20.0]\nvelocity = [0.8, 0.0, 0.0]\nalbedo = [0.7, 0.4, 0.2]\n",
        sphere_segments(vertices)
    )
}

const NO_COLOUR: &str = "doppler = false\nsearchlight = false";

pub(crate) fn write_csv(
    out: &Path,
    name: &str,
    header: &str,
    rows: &[String],
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut text = String::from(header);
    text.push('\n');
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    let path = out.join(name);
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Saves a bar chart into the output folder.
fn save_bars(
    o: &BenchOptions,
    file: &str,
    title: &str,
    unit: &str,
    items: &[(String, f64)],
) -> anyhow::Result<()> {
    let path = o.out.join(file);
    crate::plot::save_bars(&path, title, unit, items)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Saves log–log panels side by side into the output folder.
fn save_panels(
    o: &BenchOptions,
    file: &str,
    title: &str,
    panels: &[crate::plot::Panel],
) -> anyhow::Result<()> {
    let path = o.out.join(file);
    crate::plot::save_panels(&path, title, panels)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// A panel of `series`: title, x axis and y axis (each with its unit).
fn panel(title: &str, x: &str, y: &str, series: Vec<crate::plot::Series>) -> crate::plot::Panel {
    crate::plot::Panel {
        title: title.into(),
        x: x.into(),
        y: y.into(),
        series,
    }
}

/// Copy bandwidth of this machine (GB/s, one thread, 256 MiB buffers), the memory limit the
/// kernel is compared with.
fn copy_bandwidth(repeats: usize) -> f64 {
    let n = 32 << 20; // f64 → 256 MiB
    let src = vec![1.0f64; n];
    let mut dst = vec![0.0f64; n];
    let t = median_secs(repeats.min(5), || {
        dst.copy_from_slice(&src);
        std::hint::black_box(&mut dst);
    });
    // read + write
    2.0 * (n * 8) as f64 / t / 1e9
}

fn kernel(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let plan = plan_from(&sphere_scene(o.vertices, NO_COLOUR, ""))?;
    let n = plan.objects[0].vertex_count();
    let mut rows = Vec::new();
    let (one, two) = (pool(1)?, pool(2)?);
    let (mut f1, mut f2) = (plan.frame(3), plan.frame(3));
    let results = interleaved(
        o.repeats,
        &mut [
            &mut || one.install(|| plan.frame_into(3, &mut f1)),
            &mut || two.install(|| plan.frame_into(3, &mut f2)),
        ],
    );
    let rate = [n as f64 / results[0].0, n as f64 / results[1].0];
    let speedup = 1.0 / results[1].1;
    for (threads, (t, _)) in [1, 2].into_iter().zip(&results) {
        rows.push(format!(
            "relexport,{threads},{n},{t:.6},{:.0}",
            n as f64 / t
        ));
    }
    // Bytes per vertex moved by the kernel: read offset (24) + clock offset (8); write position
    // (24) + D, clock, light time (24).
    let bytes = 80.0;
    let bandwidth = copy_bandwidth(o.repeats);
    let _ = writeln!(
        report,
        "\n## Light-cone kernel (inertial solve + boost + Doppler + clock), {n} vertices\n"
    );
    let _ = writeln!(
        report,
        "| implementation | threads | median frame | vertices/s | ratio |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|");
    let _ = writeln!(
        report,
        "| relexport | 1 | {:.2} ms | {:.3e} | 1.00 |",
        n as f64 / rate[0] * 1e3,
        rate[0]
    );
    let _ = writeln!(
        report,
        "| relexport | 2 | {:.2} ms | {:.3e} | {speedup:.2} (2 cores / 1, median of paired runs) |",
        n as f64 / rate[1] * 1e3,
        rate[1],
    );
    match &o.python {
        Some(py) => {
            let script = crate::repo().join("scripts/peer_numpy.py");
            let out = std::process::Command::new(py)
                .arg(&script)
                .arg(n.to_string())
                .arg(o.repeats.to_string())
                .env_remove("OPENBLAS_CORETYPE")
                .env_remove("OPENBLAS_L2_SIZE")
                .output()
                .with_context(|| format!("cannot run {}", py.display()))?;
            let text = String::from_utf8_lossy(&out.stdout);
            let v: serde_json::Value = serde_json::from_str(text.trim()).with_context(|| {
                format!(
                    "numpy peer said: {text}{}",
                    String::from_utf8_lossy(&out.stderr)
                )
            })?;
            let peer = v["vertices_per_s"].as_f64().unwrap_or(f64::NAN);
            rows.push(format!(
                "numpy {},1,{n},{:.6},{peer:.0}",
                v["numpy"].as_str().unwrap_or("?"),
                v["median_s"]
            ));
            let _ = writeln!(
                report,
                "| numpy {} (vectorised) | 1 | {:.2} ms | {:.3e} | relexport is {:.2}× numpy per core |",
                v["numpy"].as_str().unwrap_or("?"),
                n as f64 / peer * 1e3,
                peer,
                rate[0] / peer
            );
        }
        None => {
            let _ = writeln!(
                report,
                "| numpy | – | not measured (run scripts/setup.sh --bench) | | |"
            );
        }
    }
    let _ = writeln!(
        report,
        "\nMemory: {bytes} bytes moved per vertex; 1 thread moves {:.2} GB/s, 2 threads {:.2} GB/s, against \
         a single-thread copy bandwidth of {bandwidth:.2} GB/s measured in the same run ({:.0}% and {:.0}%).",
        rate[0] * bytes / 1e9,
        rate[1] * bytes / 1e9,
        100.0 * rate[0] * bytes / 1e9 / bandwidth,
        100.0 * rate[1] * bytes / 1e9 / bandwidth
    );
    let mut items = vec![
        ("relexport, 1 core".to_string(), rate[0]),
        ("relexport, 2 cores".to_string(), rate[1]),
    ];
    if let Some(peer) = rows.iter().find(|r| r.starts_with("numpy")) {
        if let Some(v) = peer.rsplit(',').next().and_then(|v| v.parse::<f64>().ok()) {
            items.push(("numpy, 1 core".to_string(), v));
        }
    }
    save_bars(
        o,
        "kernel.svg",
        "Light-cone kernel: vertices per second",
        "vertices per second",
        &items,
    )?;
    write_csv(
        &o.out,
        "kernel.csv",
        "implementation,threads,vertices,median_s,vertices_per_s",
        &rows,
    )
}

/// Runs every closure once per round, `repeats` rounds (after one warm-up round), and returns
/// each one's median time and the median over rounds of its time divided by the first one's:
/// ratios from runs measured side by side, robust to a machine whose speed drifts.
pub fn interleaved(repeats: usize, fs: &mut [&mut dyn FnMut()]) -> Vec<(f64, f64)> {
    let times = interleaved_rounds(repeats, fs);
    (0..fs.len())
        .map(|i| (median(times[i].clone()), round_ratio(&times, i, 0)))
        .collect()
}

/// The times of [`interleaved`] itself: per closure, one time per measured round.
pub fn interleaved_rounds(repeats: usize, fs: &mut [&mut dyn FnMut()]) -> Vec<Vec<f64>> {
    let mut times = vec![Vec::new(); fs.len()];
    for round in 0..=repeats.max(1) {
        for (i, f) in fs.iter_mut().enumerate() {
            let s = Instant::now();
            f();
            if round > 0 {
                times[i].push(s.elapsed().as_secs_f64());
            }
        }
    }
    times
}

/// The median of a sample.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The median over rounds of closure `i`'s time over closure `j`'s in the same round.
pub fn round_ratio(times: &[Vec<f64>], i: usize, j: usize) -> f64 {
    median(times[i].iter().zip(&times[j]).map(|(a, b)| a / b).collect())
}

fn colour(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let cases = [
        ("geometry only (no colour stage)", NO_COLOUR, ""),
        ("spectral colour (Doppler + searchlight)", "", ""),
        (
            "Betts five bands (Doppler + searchlight)",
            "",
            "[colour]\nmodel = \"bands\"",
        ),
    ];
    let plans = cases
        .iter()
        .map(|(_, e, c)| plan_from(&sphere_scene(o.vertices, e, c)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let n = plans[0].objects[0].vertex_count();
    let mut frames: Vec<_> = plans.iter().map(|p| p.frame(3)).collect();
    let results = pool(1)?.install(|| {
        let mut closures: Vec<Box<dyn FnMut()>> = plans
            .iter()
            .zip(frames.iter_mut())
            .map(|(p, f)| {
                Box::new(move || {
                    p.frame_into(3, f);
                    std::hint::black_box(&*f);
                }) as Box<dyn FnMut()>
            })
            .collect();
        let mut refs: Vec<&mut dyn FnMut()> = closures
            .iter_mut()
            .map(|c| &mut **c as &mut dyn FnMut())
            .collect();
        interleaved(o.repeats, &mut refs)
    });
    let mut rows = Vec::new();
    let _ = writeln!(
        report,
        "\n## Per-vertex colour cost, one core, {n} vertices\n"
    );
    let _ = writeln!(
        report,
        "| colour | median frame | vertices/s | cost vs geometry only (median of paired runs) |"
    );
    let _ = writeln!(report, "|---|---|---|---|");
    let mut items = Vec::new();
    for ((name, _, _), (t, ratio)) in cases.iter().zip(results) {
        items.push((
            name.split(" (").next().unwrap_or(name).to_string(),
            n as f64 / t,
        ));
        rows.push(format!("{name},{n},{t:.6},{:.0},{ratio:.3}", n as f64 / t));
        let _ = writeln!(
            report,
            "| {name} | {:.2} ms | {:.3e} | {ratio:.2}× |",
            t * 1e3,
            n as f64 / t
        );
    }
    save_bars(
        o,
        "colour.svg",
        "Colour cost, one core: vertices per second",
        "vertices per second",
        &items,
    )?;
    write_csv(
        &o.out,
        "colour.csv",
        "colour,vertices,median_s,vertices_per_s,cost_ratio",
        &rows,
    )
}

/// 20 spheres and blocks; `effects` lines go into `[effects]`, except the pseudo-effect
/// `subdivide`, which turns on adaptive subdivision (off otherwise, so that effect costs are
/// compared on the same geometry).
fn board_scene(effects: &str, moving: bool) -> String {
    let subdivide = effects.contains("subdivide");
    let effects = effects.replace("subdivide", "");
    let mut s = format!(
        "[time]\nend = 4.0\nframes = 5\n[observer]\nposition = [0.0, 4.0, 12.0]\nlook = [0.0, -0.3, -1.0]\n\
         [effects]\n{effects}\n[accuracy]\nsubdivide = {subdivide}\n[[light]]\ndirection = [0.3, 1.0, 0.5]\n[ambient]\nintensity = 0.2\n"
    );
    for i in 0..20 {
        let v = if moving {
            let a = i as f64 * 0.7;
            [0.85 * a.cos(), 0.0, 0.85 * a.sin() * 0.5]
        } else {
            [0.0; 3]
        };
        let _ = write!(
            s,
            "[[object]]\nname = \"o{i}\"\nmesh = \"builtin:{}\"\nsegments = {}\nposition = [{}, 1.0, {}]\nvelocity = {:?}\nalbedo = [0.6, 0.5, 0.4]\n",
            if i % 2 == 0 { "sphere" } else { "cube" },
            if i % 2 == 0 { 96 } else { 24 },
            (i % 5) as f64 * 3.0 - 6.0,
            -((i / 5) as f64) * 3.0 - 4.0,
            v
        );
    }
    s
}

fn effects(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let sets = [
        ("none", "contraction = false\nlight_delay = false\ndoppler = false\nsearchlight = false\nillumination_aberration = false\nshadows = false"),
        ("contraction only", "light_delay = false\ndoppler = false\nsearchlight = false\nillumination_aberration = false\nshadows = false"),
        ("+ light delay", "doppler = false\nsearchlight = false\nillumination_aberration = false\nshadows = false"),
        ("+ Doppler colour", "searchlight = false\nillumination_aberration = false\nshadows = false"),
        ("+ searchlight", "illumination_aberration = false\nshadows = false"),
        ("+ illumination aberration", "shadows = false"),
        ("all (+ shadows)", ""),
        ("all + subdivision 0.5 px", "subdivide"),
    ];
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    let mut items = Vec::new();
    let _ = writeln!(
        report,
        "\n## Effect cost: 20 moving spheres and blocks, {threads} threads\n"
    );
    let _ = writeln!(
        report,
        "| effects | median frame | shaded triangles/s | vs Betts 1998 (31,500/s) |"
    );
    let _ = writeln!(report, "|---|---|---|---|");
    for (name, e) in sets {
        let plan = plan_from(&board_scene(e, true))?;
        let tris = plan.frame(2).triangle_count(&plan);
        // Five frames per run, so that a run lasts long enough to time.
        let mut f = plan.frame(0);
        let t = median_secs(o.repeats, || {
            for k in 0..5 {
                plan.frame_into(k, &mut f);
                std::hint::black_box(&f);
            }
        }) / 5.0;
        let rate = tris as f64 / t;
        items.push((name.to_string(), t * 1e3));
        rows.push(format!("{name},{tris},{t:.6},{rate:.0}"));
        let _ = writeln!(
            report,
            "| {name} | {:.2} ms | {rate:.3e} | {:.0}× |",
            t * 1e3,
            rate / 31_500.0
        );
    }
    save_bars(
        o,
        "effects.svg",
        "Effect cost: time per frame",
        "milliseconds per frame",
        &items,
    )?;
    // An all-static scene costs the same as the same scene with every effect off.
    let off = plan_from(&board_scene(sets[0].1, false))?;
    let on = plan_from(&board_scene("shadows = false", false))?;
    let frames = |p: &Plan| {
        let mut f = p.frame(0);
        for _ in 0..20 {
            for k in 0..5 {
                p.frame_into(k, &mut f);
                std::hint::black_box(&f);
            }
        }
    };
    let t_off = median_secs(o.repeats, || frames(&off)) / 100.0;
    let t_on = median_secs(o.repeats, || frames(&on)) / 100.0;
    rows.push(format!("static scene effects off,,{t_off:.6},"));
    rows.push(format!("static scene all effects,,{t_on:.6},"));
    let _ = writeln!(
        report,
        "\nAll-static scene (every object at rest relative to the observer): all effects on but \
         shadows (a lit point is recomputed every frame) {:.3} ms, all off {:.3} ms — ratio {:.3}.",
        t_on * 1e3,
        t_off * 1e3,
        t_on / t_off
    );
    write_csv(
        &o.out,
        "effects.csv",
        "effects,triangles,median_s,triangles_per_s",
        &rows,
    )
}

fn accuracy(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    use relexport::subdivision::{build, decide, max_edge_error, InteriorCheck, Tolerance};
    let root = crate::repo().join("examples");
    let _ = writeln!(
        report,
        "\n## Accuracy and its cost: tolerance sweep, one frame, {} threads\n",
        rayon::current_num_threads()
    );
    let _ = writeln!(
        report,
        "Against the exact answer: each frame rasterized at 480×270 and traced with the \
         reference tracer (one sample per pixel, rest-frame shading interpolated as the mesh \
         pipeline does, exact D); coverage mismatch as a fraction of the traced object pixels, \
         colour as the 99th percentile of the relative luminance error over interior pixels.\n"
    );
    let _ = writeln!(
        report,
        "| scene | tolerance | triangles | median frame | measured max error | coverage mismatch | luminance error p99 |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    let mut curves: Vec<(String, Vec<[f64; 5]>)> = Vec::new();
    let mut trace_costs = Vec::new();
    for (file, k) in [
        ("terrell_cube.toml", 40u32),
        ("plate2_two_ships.toml", 220),
        ("plate4_city.toml", 80),
        ("rolling_wheel.toml", 6),
    ] {
        curves.push((file.trim_end_matches(".toml").replace('_', " "), Vec::new()));
        let base = relexport_exporters::export::load_scene(&root.join(file))?;
        for tol in [f64::INFINITY, 4.0, 2.0, 1.0, 0.5, 0.25] {
            let mut scene = base.plan.scene.clone();
            if tol.is_finite() {
                scene.accuracy.tolerance = relexport::scene::ToleranceSpec::Pixels(tol);
            } else {
                scene.accuracy.subdivide = false;
            }
            let plan = Plan::try_new(scene, base.plan.meshes())?;
            let mut f = plan.frame(k);
            let t = median_secs(o.repeats.min(5), || plan.frame_into(k, &mut f));
            let tris = f.triangle_count(&plan);
            // Measured on the output, in pixels of the observer camera.
            let camera = relexport::camera::Camera::from_observer(&plan.scene.observer);
            let px = Tolerance::Pixels { px: 1.0, camera };
            let tau = plan.scene.time.observer_time(k);
            let mut err: f64 = 0.0;
            for obj in plan.objects.iter().filter(|o| !o.stages.static_relative) {
                let map = plan.mapper(obj, tau);
                let (rest, tri) = (obj.rest_positions(), obj.triangles());
                if let Some(options) = plan.subdivision_options() {
                    let seen: Vec<_> = rest.iter().map(|r| map(*r)).collect();
                    let mesh = obj.rest_mesh();
                    if let Ok(d) = decide(mesh, &seen, None, &map, &options, &mut 10_000_000) {
                        let check = InteriorCheck {
                            map: &map,
                            tolerance: options.tolerance,
                            rounds: 6,
                        };
                        let r = build(mesh, &d, Some(&check));
                        err = err.max(max_edge_error(rest, &r.triangles, &r.vertices, &map, &px));
                    }
                } else {
                    err = err.max(max_edge_error(rest, tri, &[], &map, &px));
                }
            }
            let size = [480, 270];
            let tracer = relexport::trace::Tracer::new(
                &plan,
                &relexport::trace::TraceOptions {
                    samples: 1,
                    size: Some(size),
                    geometry: relexport::trace::Geometry::Mesh,
                    shading: relexport::trace::Shading::Vertex,
                },
            )?;
            let traced = tracer.trace(k, &|| {});
            if !tol.is_finite() {
                let t_trace = median_secs(o.repeats.min(3), || {
                    std::hint::black_box(tracer.trace(k, &|| {}));
                });
                let t_raster = median_secs(o.repeats.min(5), || {
                    std::hint::black_box(relexport_exporters::preview::render_frame(
                        &plan,
                        &f,
                        Some(size),
                    ));
                });
                trace_costs.push((file, t_trace, t_raster));
            }
            let raster = relexport_exporters::preview::render_frame(&plan, &f, Some(size));
            let agree = relexport::trace::agreement(&traced, &raster);
            if tol.is_finite() {
                if let Some(c) = curves.last_mut() {
                    c.1.push([
                        tol,
                        tris as f64,
                        t * 1e3,
                        err,
                        (100.0 * agree.coverage_mismatch).max(1e-3),
                    ]);
                }
            }
            let label = if tol.is_finite() {
                format!("{tol} px")
            } else {
                "off".to_string()
            };
            rows.push(format!(
                "{file},{label},{tris},{t:.6},{err:.4},{:.6},{:.6}",
                agree.coverage_mismatch, agree.luminance_error_p99
            ));
            let _ = writeln!(
                report,
                "| {file} | {label} | {tris} | {:.2} ms | {err:.3} px | {:.3} % | {:.3} % |",
                t * 1e3,
                100.0 * agree.coverage_mismatch,
                100.0 * agree.luminance_error_p99
            );
        }
    }
    write_csv(
        &o.out,
        "accuracy.csv",
        "scene,tolerance,triangles,median_s,max_error_px,coverage_mismatch,luminance_error_p99",
        &rows,
    )?;
    let _ = writeln!(
        report,
        "\nThe cost of exactness: the tracer against the preview rasterizer on the same frame \
         (subdivision off for both, 480×270, one sample per pixel; medians).\n"
    );
    let _ = writeln!(report, "| scene | trace | rasterize | ratio |");
    let _ = writeln!(report, "|---|---|---|---|");
    for (file, tt, tr) in &trace_costs {
        let _ = writeln!(
            report,
            "| {file} | {:.1} ms | {:.2} ms | {:.0}× |",
            tt * 1e3,
            tr * 1e3,
            tt / tr
        );
    }
    let panels: Vec<crate::plot::Panel> = [
        ("triangles", "triangles per frame", 1usize),
        ("frame time", "milliseconds per frame", 2),
        ("measured error", "largest error (px)", 3),
        (
            "coverage against the tracer",
            "pixels covered otherwise (%)",
            4,
        ),
    ]
    .iter()
    .map(|(title, y, col)| {
        let series = curves
            .iter()
            .map(|(name, pts)| crate::plot::Series {
                label: name.clone(),
                points: pts.iter().map(|p| (p[0], p[*col])).collect(),
            })
            .collect();
        panel(title, "tolerance (px)", y, series)
    })
    .collect();
    save_panels(
        o,
        "accuracy.svg",
        "Accuracy and its cost: one frame per scene",
        &panels,
    )?;
    let _ = writeln!(report, "\nPlot: accuracy.svg.");
    Ok(())
}

fn raster(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let _ = writeln!(
        report,
        "\n## Rasterizer and export throughput, 1280×720, {} threads\n",
        rayon::current_num_threads()
    );
    let _ = writeln!(
        report,
        "| frame | triangles | preview raster | triangles/s | export (solve + colour + .glb in memory) | shaded triangles/s |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    let mut curves: [Vec<(f64, f64)>; 2] = Default::default();
    for target in [10_000usize, 100_000, 1_000_000] {
        // A sphere of about `target` triangles passing at 0.8c, subdivision off.
        let text = sphere_scene(target / 2, "", "");
        let plan = plan_from(&text)?;
        let frame = plan.frame(3);
        let tris = frame.triangle_count(&plan);
        let repeats = o.repeats.min(7);
        let t_raster = median_secs(repeats, || {
            std::hint::black_box(relexport_exporters::preview::render_frame(
                &plan,
                &frame,
                Some([1280, 720]),
            ));
        });
        let mut f = plan.frame(3);
        let t_export = median_secs(repeats, || {
            plan.frame_into(3, &mut f);
            std::hint::black_box(
                relexport_exporters::gltf_writer::frame_glb(&plan, &f).expect("finite"),
            );
        });
        curves[0].push((tris as f64, t_raster * 1e3));
        curves[1].push((tris as f64, t_export * 1e3));
        rows.push(format!(
            "{tris},{t_raster:.6},{:.0},{t_export:.6},{:.0}",
            tris as f64 / t_raster,
            tris as f64 / t_export,
        ));
        let _ = writeln!(
            report,
            "| sphere | {tris} | {:.2} ms | {:.3e} | {:.2} ms | {:.3e} |",
            t_raster * 1e3,
            tris as f64 / t_raster,
            t_export * 1e3,
            tris as f64 / t_export
        );
    }
    let [preview, export] = curves;
    let series = vec![
        crate::plot::Series {
            label: "preview raster".into(),
            points: preview,
        },
        crate::plot::Series {
            label: "export with glb".into(),
            points: export,
        },
    ];
    save_panels(
        o,
        "raster.svg",
        "Rasterizer and export at 1280×720",
        &[panel(
            "time per frame",
            "triangles",
            "milliseconds per frame",
            series,
        )],
    )?;
    let _ = writeln!(
        report,
        "\n(This sphere's image is mostly outside the view; the comparison with pyvista is the \
         `preview` section, on a frame both renderers are checked to draw.)"
    );
    write_csv(
        &o.out,
        "raster.csv",
        "triangles,raster_median_s,raster_triangles_per_s,export_median_s,export_triangles_per_s",
        &rows,
    )
}

/// Runs `relexport export` on `scene` into a scratch folder and returns (wall seconds, peak
/// resident memory in bytes), the peak read from the child's VmHWM while it runs.
pub(crate) fn export_peak(scene: &Path, out: &Path) -> anyhow::Result<(f64, u64)> {
    let exe = crate::relexport_binary()?;
    let _ = std::fs::remove_dir_all(out);
    let start = Instant::now();
    let mut child = std::process::Command::new(exe)
        .args(["export", "--quiet", "--jobs", "1"])
        .arg(scene)
        .arg("-o")
        .arg(out)
        .spawn()?;
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak = 0u64;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status_path) {
            if let Some(kb) = text
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
            {
                peak = peak.max(kb * 1024);
            }
        }
        if let Some(st) = child.try_wait()? {
            anyhow::ensure!(st.success(), "export of {} failed", scene.display());
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Ok((start.elapsed().as_secs_f64(), peak))
}

fn scale(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let dir = o.out.join("scale-scenes");
    std::fs::create_dir_all(&dir)?;
    let _ = writeln!(
        report,
        "\n## Scale: export time and peak memory (one worker thread, subdivision off)\n"
    );
    let _ = writeln!(
        report,
        "| vertices | frames | wall time | peak memory | per vertex |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|");
    let mut rows = Vec::new();
    let (mut time_pts, mut mem_pts) = (Vec::new(), Vec::new());
    let cases: Vec<(usize, u32)> = vec![
        (10_000, 4),
        (100_000, 4),
        (1_000_000, 4),
        (4_000_000, 4),
        (10_000_000, 2),
        (100_000, 16),
        (100_000, 64),
    ];
    for (vertices, frames) in cases {
        let text =
            sphere_scene(vertices, "", "").replace("frames = 11", &format!("frames = {frames}"));
        let scene = dir.join(format!("sphere_{vertices}_{frames}.toml"));
        std::fs::write(&scene, text)?;
        let (t, peak) = export_peak(&scene, &dir.join("out"))?;
        let n =
            sphere_segments(vertices) as usize * (sphere_segments(vertices) as usize / 2 - 1) + 2;
        rows.push(format!("{n},{frames},{t:.3},{peak}"));
        if frames <= 4 {
            time_pts.push((n as f64, t));
            mem_pts.push((n as f64, peak as f64 / (1 << 20) as f64));
        }
        let _ = writeln!(
            report,
            "| {n} | {frames} | {t:.2} s | {:.1} MiB | {:.0} B |",
            peak as f64 / (1 << 20) as f64,
            peak as f64 / n as f64
        );
    }
    let _ = std::fs::remove_dir_all(dir.join("out"));
    let series = |label: &str, points: Vec<(f64, f64)>| {
        vec![crate::plot::Series {
            label: label.into(),
            points,
        }]
    };
    save_panels(
        o,
        "scale.svg",
        "Scale: export of 2–4 frames, one thread",
        &[
            panel(
                "whole command",
                "vertices",
                "wall time (s)",
                series("sphere", time_pts),
            ),
            panel(
                "peak resident memory",
                "vertices",
                "peak memory (MiB)",
                series("sphere", mem_pts),
            ),
        ],
    )?;
    let _ = writeln!(
        report,
        "\nFrames stream (one frame in flight per worker), so peak memory depends on the vertex count, not on the frame count."
    );
    write_csv(
        &o.out,
        "scale.csv",
        "vertices,frames,wall_s,peak_bytes",
        &rows,
    )
}

/// The general light-cone solve (accelerated and keyframed objects) against the inertial closed
/// form on the same sphere, one thread, geometry only.
fn motion(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    use relexport::kinematics::{Hyperbolic, Keyframed, Motion};
    let base = scene::parse(&sphere_scene(o.vertices, NO_COLOUR, ""), "bench scene")?;
    let ball = &base.objects[0];
    // The same sphere, the same start: accelerating gently along its velocity, or keyframed
    // through four points.
    let accelerated = Motion::Accelerated(Hyperbolic::new(
        ball.position,
        glam::DVec3::new(0.05, 0.0, 0.0),
        ball.beta,
    )?);
    let keys = [
        (-40.0, glam::DVec3::new(-40.0, 0.0, -20.0)),
        (0.0, glam::DVec3::new(-8.0, 0.0, -20.0)),
        (10.0, glam::DVec3::new(-1.0, 1.0, -20.0)),
        (20.0, glam::DVec3::new(7.0, 0.0, -20.0)),
    ];
    let keyframed = Motion::Keyframes(Keyframed::new(&keys)?);
    let with_motion = |motion: Motion| {
        let mut s = base.clone();
        s.objects[0].motion = motion;
        s
    };
    // Inertial, turning once per 100 time units (the rim at about 0.19c): the helix solve per
    // vertex and its shading with the turned normal.
    let mut spinning = base.clone();
    spinning.objects[0].spin = Some(relexport::scene::SpinSpec {
        axis: glam::DVec3::Y,
        period: 100.0,
        phase: 0.0,
    });
    let kinds = [
        ("inertial (closed form)", base.clone()),
        ("accelerated (bracketed Newton)", with_motion(accelerated)),
        ("keyframes (bracketed Newton)", with_motion(keyframed)),
        ("spinning (helix solve, turned shading)", spinning),
        (
            "shape-animated (one morph target, path solve, bent shading)",
            base.clone(),
        ),
    ];
    let mut plans: Vec<Plan> = kinds[..4]
        .iter()
        .map(|(_, desc)| plan_scene(desc.clone()))
        .collect::<anyhow::Result<_>>()?;
    // The same sphere swelling by a tenth of its radius over 100 time units (a vertex at about
    // 10⁻³ c), keyed at both ends.
    let mut swelling = builtin_mesh(&base.objects[0])?;
    swelling.morph = Some(std::sync::Arc::new(relexport::mesh::MorphTargets {
        displacements: vec![swelling.positions.iter().map(|p| *p * 0.1).collect()],
        times: vec![-50.0, 50.0],
        weights: vec![vec![0.0], vec![1.0]],
    }));
    plans.push(Plan::try_new(base.clone(), vec![swelling])?);
    let n = plans[0].objects[0].vertex_count();
    let one = pool(1)?;
    let mut frames: Vec<relexport::Frame> = plans.iter().map(|p| p.frame(3)).collect();
    let results = {
        let mut fs: Vec<Box<dyn FnMut()>> = plans
            .iter()
            .zip(frames.iter_mut())
            .map(|(p, f)| {
                let one = &one;
                Box::new(move || one.install(|| p.frame_into(3, f))) as Box<dyn FnMut()>
            })
            .collect();
        let mut refs: Vec<&mut dyn FnMut()> = fs
            .iter_mut()
            .map(|f| &mut **f as &mut dyn FnMut())
            .collect();
        interleaved(o.repeats, &mut refs)
    };
    let _ = writeln!(
        report,
        "\n## General world lines: light-cone solve per vertex, {n} vertices, one thread\n"
    );
    let _ = writeln!(
        report,
        "| motion | median frame | vertices/s | time / inertial |"
    );
    let _ = writeln!(report, "|---|---|---|---|");
    let mut rows = Vec::new();
    for ((label, _), (t, ratio)) in kinds.iter().zip(&results) {
        let _ = writeln!(
            report,
            "| {label} | {:.2} ms | {:.3e} | {ratio:.2}× |",
            t * 1e3,
            n as f64 / t,
        );
        rows.push(format!("{label},{n},{t:.6},{:.0}", n as f64 / t));
    }
    let unconverged: usize = frames.iter().map(|f| f.unconverged).sum();
    let _ = writeln!(report, "\nVertices not converged: {unconverged}.");
    write_csv(
        &o.out,
        "motion.csv",
        "motion,vertices,median_s,vertices_per_s",
        &rows,
    )
}

/// Runs the chosen sections; returns the Markdown report.
/// The `texture` section: per-texel colour (the bake) against per-vertex colour on the textured
/// globe example, at its own texture size and at larger ones (the same map, texels repeated).
fn texture(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    use relexport::mesh::Texture;
    use relexport_exporters::gltf_writer::{frame_glb, texture_png};
    let loaded = relexport_exporters::export::load_scene(
        &crate::repo().join("examples/textured_globe.toml"),
    )?;
    let base = &loaded.plan;
    let source = base.meshes()[0].texture.clone().expect("a textured globe");
    let k = 6;
    let threads = rayon::current_num_threads();
    let _ = writeln!(
        report,
        "\n## Texture cost: the textured globe (examples/textured_globe.toml, frame {k}), {threads} threads\n\n\
         Per-vertex colour: the same mesh with the texture's colour at each vertex as its albedo \
         (no texture in the frame). Per-texel: the observed texture baked every frame \
         (`relexport export --timings` calls it `texture bake`) and written as a PNG into the \
         frame.\n"
    );
    let _ = writeln!(
        report,
        "| colour | texture | median frame | of which bake | PNG encode | .glb bytes |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    // Per vertex: the mesh without its texture, coloured by it at the vertices.
    let mut untextured = base.meshes();
    untextured[0].texture = None;
    untextured[0].uvs = None;
    let per_vertex = plan_meshes_of(base, untextured)?;
    let mut f = per_vertex.frame(k);
    let t = median_secs(o.repeats, || {
        per_vertex.frame_into(k, &mut f);
        std::hint::black_box(&f);
    });
    let bytes = frame_glb(&per_vertex, &f)?.len();
    let _ = writeln!(
        report,
        "| per vertex | none | {:.2} ms | — | — | {bytes} |",
        t * 1e3
    );
    rows.push(format!("per vertex,0,0,{t:.6},0,0,{bytes}"));
    for scale in [1u32, 2, 4] {
        let (w, h) = (source.width() * scale, source.height() * scale);
        let texels: Vec<[f32; 3]> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| source.texels()[((y / scale) * source.width() + x / scale) as usize])
            .collect();
        let mut meshes = base.meshes();
        meshes[0].texture = Some(std::sync::Arc::new(Texture::new(w, h, texels)?));
        let plan = plan_meshes_of(base, meshes)?;
        let mut f = plan.frame(k);
        let mut bake = Vec::new();
        let t = median_secs(o.repeats, || {
            bake.push(
                plan.frame_with(k, &mut f, relexport::FrameOutputs::DEFAULT)
                    .bake
                    .as_secs_f64(),
            );
            std::hint::black_box(&f);
        });
        bake.sort_by(f64::total_cmp);
        let bake = bake[bake.len() / 2];
        let baked = f.objects[0].texture.clone().expect("baked");
        let encode = median_secs(o.repeats, || {
            std::hint::black_box(texture_png(&baked));
        });
        let bytes = frame_glb(&plan, &f)?.len();
        let _ = writeln!(
            report,
            "| per texel | {w} × {h} | {:.2} ms | {:.2} ms | {:.2} ms | {bytes} |",
            t * 1e3,
            bake * 1e3,
            encode * 1e3
        );
        rows.push(format!(
            "per texel,{w},{h},{t:.6},{bake:.6},{encode:.6},{bytes}"
        ));
    }
    write_csv(
        &o.out,
        "texture.csv",
        "colour,width,height,frame_s,bake_s,png_s,glb_bytes",
        &rows,
    )
}

/// `base`'s scene planned anew with `meshes`.
fn plan_meshes_of(base: &Plan, meshes: Vec<relexport::mesh::Mesh>) -> anyhow::Result<Plan> {
    Ok(Plan::try_new(base.scene.clone(), meshes)?)
}

/// The cost of lamps and shadows per vertex and frame: a sphere and a floor lit by one distant
/// light or one point lamp, shadows off and on, against the same scene lit through the plan's
/// bases (a distant light, shadows off: nothing lit point by point).
fn lights(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let segments = sphere_segments(o.vertices / 4);
    let scene = |light: &str, shadows: bool| {
        format!(
            "[time]\nend = 10.0\nframes = 11\n[effects]\nshadows = {shadows}\n{light}\n\
             [ambient]\nintensity = 0.1\n[accuracy]\nsubdivide = false\n\
             [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = {segments}\nscale = 2.0\n\
             position = [-8.0, 0.0, -20.0]\nvelocity = [0.8, 0.0, 0.0]\nalbedo = [0.7, 0.4, 0.2]\n\
             [[object]]\nname = \"floor\"\nmesh = \"builtin:plane\"\nsegments = {}\nscale = 20.0\n\
             position = [0.0, -3.0, -20.0]\nalbedo = [0.6, 0.6, 0.6]\n",
            segments
        )
    };
    let distant = "[[light]]\ndirection = [0.3, 1.0, 0.5]\nspectrum = { blackbody_k = 5800 }";
    let point =
        "[[light]]\nkind = \"point\"\nposition = [-20.0, 4.0, -18.0]\nvelocity = [0.6, 0.0, 0.0]\n\
                 spectrum = { blackbody_k = 3500 }\nintensity = 200.0";
    let k = 5;
    let _ = writeln!(
        report,
        "\n## Lamps and shadows: a sphere at 0.8c over a floor, frame {k}\n\n\
         Per vertex and frame: the median frame time over the vertices of both objects. The first \
         row is lit through the plan's bases (a distant light on inertial bodies without shadows); \
         every other row lights each vertex at its own emission event (light-cone solve of the \
         lamp, boost, and with shadows one ray query per light and body), unrefined.\n"
    );
    let _ = writeln!(
        report,
        "| light | shadows | vertices | median frame | per vertex-frame | vs. first row |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|---|");
    let mut first = None;
    let mut rows = Vec::new();
    for (name, light, shadows) in [
        ("distant", distant, false),
        ("distant", distant, true),
        ("point lamp at 0.6c", point, false),
        ("point lamp at 0.6c", point, true),
    ] {
        let plan = plan_from(&scene(light, shadows))?;
        let n: usize = plan.objects.iter().map(|o| o.vertex_count()).sum();
        let mut f = plan.frame(k);
        let t = median_secs(o.repeats, || {
            plan.frame_into(k, &mut f);
            std::hint::black_box(&f);
        });
        let base = *first.get_or_insert(t);
        let _ = writeln!(
            report,
            "| {name} | {} | {n} | {:.2} ms | {:.0} ns | {:.2}× |",
            if shadows { "on" } else { "off" },
            t * 1e3,
            t / n as f64 * 1e9,
            t / base
        );
        rows.push(format!("{name},{shadows},{n},{t:.6}"));
    }
    write_csv(
        &o.out,
        "lights.csv",
        "light,shadows,vertices,frame_s",
        &rows,
    )?;
    shadow_edges(o, report)
}

/// The accuracy–cost of shadow-edge refinement: a box crossing sunlight at 0.6c over a floor of
/// 12 × 12 squares (about 30 pixels each), refined at several tolerances, its preview's dark
/// floor pixels against the reference tracer's.
fn shadow_edges(o: &BenchOptions, report: &mut String) -> anyhow::Result<()> {
    let scene = |accuracy: &str, shadows: bool| {
        format!(
            "[time]\nstart = 30.0\nend = 30.0\n[observer]\nposition = [0.0, 12.0, 9.0]\n\
             look = [0.0, -12.0, -9.0]\nup = [0.0, 1.0, 0.0]\nfov_deg = 50.0\n\
             resolution = [640, 360]\n[effects]\nshadows = {shadows}\n[accuracy]\n{accuracy}\n\
             [[light]]\ndirection = [0.25, 1.0, 0.3]\nspectrum = {{ blackbody_k = 5800 }}\n\
             [ambient]\nintensity = 0.1\n\
             [[object]]\nname = \"floor\"\nmesh = \"builtin:plane\"\nsegments = 12\nscale = 8.0\n\
             albedo = [0.8, 0.8, 0.8]\n\
             [[object]]\nname = \"box\"\nmesh = \"builtin:cube\"\nsegments = 2\nscale = 0.9\n\
             position = [-9.0, 2.5, 0.0]\nvelocity = [0.6, 0.0, 0.0]\nalbedo = [0.8, 0.3, 0.2]\n"
        )
    };
    let size = [640, 360];
    let traced = {
        let plan = plan_from(&scene("subdivide = false", true))?;
        let options = relexport::trace::TraceOptions {
            samples: 1,
            size: Some(size),
            ..Default::default()
        };
        relexport::trace::Tracer::new(&plan, &options)?.trace(0, &|| {})
    };
    let _ = writeln!(
        report,
        "\n## Shadow edges: accuracy against cost\n\n\
         A box crossing sunlight at 0.6c over a floor of 12 × 12 squares (about 60 pixels each at \
         {} × {}): the preview's dark floor pixels against the reference tracer's (one sample per \
         pixel, exact shadow rays), as intersection over union (IoU), and the median time of the \
         frame. Shadow edges are refined where neighbouring vertices disagree about which lights \
         a body blocks, down to the tolerance; the last row is the same frame without shadows.\n",
        size[0], size[1]
    );
    let _ = writeln!(
        report,
        "| tolerance | shadows | triangles | median frame | vs. unrefined | shadow IoU |"
    );
    let _ = writeln!(report, "|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    let mut first = None;
    for (name, accuracy, shadows) in [
        ("unrefined", "subdivide = false", true),
        ("4 px", "tolerance_px = 4.0", true),
        ("2 px", "tolerance_px = 2.0", true),
        ("1 px", "tolerance_px = 1.0", true),
        ("0.5 px", "tolerance_px = 0.5", true),
        ("0.25 px", "tolerance_px = 0.25", true),
        ("0.5 px", "tolerance_px = 0.5", false),
    ] {
        let plan = plan_from(&scene(accuracy, shadows))?;
        let mut f = plan.frame(0);
        let t = median_secs(o.repeats, || {
            plan.frame_into(0, &mut f);
            std::hint::black_box(&f);
        });
        let triangles: usize = plan
            .objects
            .iter()
            .zip(&f.objects)
            .map(|(obj, of)| of.triangles(obj).len())
            .sum();
        let base = *first.get_or_insert(t);
        let iou = if shadows {
            let raster = relexport_exporters::preview::render(
                &plan,
                None,
                0,
                &relexport_exporters::preview::PreviewOptions {
                    size: Some(size),
                    ..Default::default()
                },
            );
            let overlap = relexport::trace::shadow_overlap(&traced, &raster, 0);
            let both = overlap
                .dark
                .iter()
                .flatten()
                .filter(|(a, b)| *a && *b)
                .count();
            anyhow::ensure!(
                both > 1000,
                "the tracer's and the preview's shadows must both be there ({both} pixels)"
            );
            format!("{:.3}", overlap.iou)
        } else {
            "—".into()
        };
        let _ = writeln!(
            report,
            "| {name} | {} | {triangles} | {:.2} ms | {:.2}× | {iou} |",
            if shadows { "on" } else { "off" },
            t * 1e3,
            t / base
        );
        rows.push(format!("{name},{shadows},{triangles},{t:.6},{iou}"));
    }
    write_csv(
        &o.out,
        "shadow_edges.csv",
        "tolerance,shadows,triangles,frame_s,iou",
        &rows,
    )
}

pub fn run(o: &BenchOptions) -> anyhow::Result<String> {
    std::fs::create_dir_all(&o.out)
        .with_context(|| format!("cannot create {}", o.out.display()))?;
    let mut report = String::new();
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .and_then(|out| String::from_utf8(out.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let _ = writeln!(
        report,
        "# relexport bench\n\nMachine: {cpu}, {} logical cores; commit {commit}; {} repeats per number (medians); \
         release build.",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        o.repeats
    );
    for s in &o.sections {
        match s.as_str() {
            "kernel" => kernel(o, &mut report)?,
            "colour" => colour(o, &mut report)?,
            "effects" => effects(o, &mut report)?,
            "accuracy" => accuracy(o, &mut report)?,
            "raster" => raster(o, &mut report)?,
            "scale" => scale(o, &mut report)?,
            "motion" => motion(o, &mut report)?,
            "texture" => texture(o, &mut report)?,
            "lights" => lights(o, &mut report)?,
            "process" => crate::process::process(o, &mut report)?,
            "preview" => crate::process::preview(o, &mut report)?,
            other => anyhow::bail!(
                "unknown bench section \"{other}\" (kernel, colour, effects, accuracy, raster, scale, motion, texture, lights, process, preview)"
            ),
        }
    }
    let path = o.out.join("report.md");
    std::fs::create_dir_all(&o.out)?;
    std::fs::write(&path, &report).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(report)
}
