//! `relexport`: export what an observer really sees of relativistic scenes.

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relexport_exporters::export::{export, load_scene, parse_frame_range, LoadedScene};
use relexport_exporters::preview::{save, PreviewOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "relexport",
    version,
    about = "Apparent geometry of objects moving near the speed of light, as glTF frame sequences",
    long_about = "relexport computes what an observer really sees of a relativistic scene: for every \
frame the Lorentz-contracted, light-delayed geometry of each object, with the Doppler factor, \
the object's clock reading at emission and the light travel time on every vertex, written as \
one glTF (.glb) file per frame plus a sequence.json manifest."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum FormatArg {
    Gltf,
    Pov,
}

#[derive(Subcommand)]
enum Command {
    /// Export frames as DIR/frame_NNNNN.glb and DIR/sequence.json.
    Export {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output folder (created if absent; frames with the same index are replaced).
        #[arg(short, long, value_name = "DIR")]
        output: PathBuf,
        /// Frames to export: A..B (inclusive) or a single K. Default: all.
        #[arg(long, value_name = "A..B")]
        frames: Option<String>,
        /// Worker threads. Default: one per core.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// No progress bar and no summary.
        #[arg(short, long)]
        quiet: bool,
        /// gltf: frame_NNNNN.glb; pov: POV-Ray scenes frame_NNNNN.pov plus sequence.ini
        /// (render with `povray -D sequence.ini`).
        #[arg(long, value_enum, default_value = "gltf")]
        format: FormatArg,
        /// Also write the whole range as one animated file, DIR/sequence.glb: one node per
        /// frame, shown in turn by a STEP scale animation at the scene's fps (what the Blender
        /// importer reads). Split into sequence_NNN.glb files above --bundle-max-mb.
        #[arg(long)]
        bundle: bool,
        /// Largest bundle file, in MiB.
        #[arg(long, value_name = "MIB", default_value_t = 1024, requires = "bundle")]
        bundle_max_mb: usize,
        /// Print where the time went: load and plan once, then per frame solve, colour,
        /// subdivision decisions, refinement, encode and write, next to the whole run.
        #[arg(long)]
        timings: bool,
    },
    /// Render preview images of what `export` writes, with the built-in rasterizer.
    ///
    /// One frame to a file (`--frame K -o out.png`), a range to a folder (`--frames A..B -o DIR`),
    /// or an animated GIF (`--gif out.gif`, all frames unless `--frames` says otherwise).
    Preview {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output: an image file (.png or .exr) with --frame, a folder with --frames.
        #[arg(short, long, value_name = "PATH", required_unless_present = "gif")]
        output: Option<PathBuf>,
        /// The frame to render. Default: 0.
        #[arg(long, value_name = "K", conflicts_with = "frames")]
        frame: Option<u32>,
        /// Frames to render: A..B (inclusive) or a single K.
        #[arg(long, value_name = "A..B")]
        frames: Option<String>,
        /// Write an animated GIF of the frames (played at the scene's fps).
        #[arg(long, value_name = "FILE")]
        gif: Option<PathBuf>,
        /// Linear EXR instead of PNG for a folder of frames.
        #[arg(long)]
        exr: bool,
        /// Put the rest view (no relativistic effects: world positions, rest colours) left of the
        /// relativistic view.
        #[arg(long)]
        side_by_side: bool,
        /// Image size WxH instead of the scene's resolution (same field of view).
        #[arg(long, value_name = "WxH")]
        size: Option<String>,
        /// Multiplies radiance before display encoding.
        #[arg(long, default_value_t = 1.0)]
        exposure: f64,
        /// Also write the coverage mask of the frame (8-bit grey PNG: 255 where a mesh covers
        /// the pixel), for compositing and for the golden-image tests.
        #[arg(long, value_name = "FILE", conflicts_with = "frames")]
        coverage: Option<PathBuf>,
        /// Worker threads. Default: one per core.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// No progress bar and no summary.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Render a frame with the exact reference ray tracer (per-pixel light cones, exact D).
    ///
    /// The ground truth the mesh pipeline approximates: every sample's backward light ray is
    /// carried into each object's rest frame and intersected there; colour comes from the same
    /// spectral model with the exact Doppler factor. `--compare` also rasterizes the frame with
    /// the mesh pipeline at the same size and prints how the two differ.
    Trace(TraceArgs),
    /// Measure what stages and effects cost (medians, side-by-side ratios, CSV into --out).
    Bench {
        /// Sections to run, comma-separated: kernel, colour, effects, accuracy, raster, scale,
        /// motion, process (whole export commands), preview (time-to-image against pyvista).
        #[arg(
            long,
            default_value = "kernel,colour,effects,accuracy,raster,scale,motion,process,preview",
            value_delimiter = ','
        )]
        sections: Vec<String>,
        /// Repeats per measurement (medians are reported).
        #[arg(long, default_value_t = 15)]
        repeats: usize,
        /// Vertices of the kernel and colour meshes.
        #[arg(long, default_value_t = 500_000)]
        vertices: usize,
        /// Output folder for the CSV files and report.md.
        #[arg(long, default_value = "target/bench")]
        out: PathBuf,
        /// Python interpreter with numpy for the numpy peer (scripts/setup.sh --bench makes one).
        #[arg(long, value_name = "PYTHON")]
        python: Option<PathBuf>,
    },
    /// Validate a scene and print the plan: objects, γ, and the stages that run per object.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn warn_all(scene: &LoadedScene) {
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
}

fn parse_size(text: &str) -> anyhow::Result<[u32; 2]> {
    let bad = || {
        anyhow::anyhow!("--size {text}: expected WxH with both sizes in 1..=16384, e.g. 640x360")
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(bad());
    }
    Ok([w, h])
}

fn progress(quiet: bool, count: u64, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(count), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what}  {{elapsed}} (eta {{eta}})"
        ))
        .expect("valid template"),
    );
    b
}

fn pool(jobs: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    if jobs == Some(0) {
        anyhow::bail!("--jobs must be at least 1");
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .context("cannot start worker threads")
}

#[allow(clippy::too_many_arguments)]
fn preview(
    scene: PathBuf,
    output: Option<PathBuf>,
    frame: Option<u32>,
    frames: Option<String>,
    gif: Option<PathBuf>,
    exr: bool,
    options: PreviewOptions,
    coverage: Option<PathBuf>,
    quiet: bool,
) -> anyhow::Result<()> {
    use rayon::prelude::*;
    let loaded = load_scene(&scene)?;
    warn_all(&loaded);
    let plan = &loaded.plan;
    let total = plan.scene.time.frames;
    if !(options.exposure.is_finite() && options.exposure > 0.0) {
        anyhow::bail!(
            "--exposure must be a positive number, got {}",
            options.exposure
        );
    }
    if let Some(k) = frame {
        if k >= total {
            anyhow::bail!("--frame {k}: the scene has frames 0..{}", total - 1);
        }
    }
    let rest = options.side_by_side.then(|| plan.rest_view());
    let range = match &frames {
        Some(f) => Some(parse_frame_range(f, total)?),
        None => None,
    };
    if let Some(path) = &gif {
        let (a, b) = range.unwrap_or((0, total - 1));
        let bar = progress(quiet, u64::from(b - a + 1), "frames");
        let images: Vec<_> = (a..=b)
            .into_par_iter()
            .map(|k| {
                let img = relexport_exporters::preview::render(plan, rest.as_ref(), k, &options);
                bar.inc(1);
                img
            })
            .collect();
        bar.set_message("encoding GIF");
        let bytes = relexport_exporters::preview::encode_gif(
            &images,
            options.exposure,
            plan.scene.time.fps,
        );
        bar.finish_and_clear();
        relexport_exporters::export::write_atomic(path, &bytes)?;
        if !quiet {
            eprintln!("wrote {} ({} frames)", path.display(), images.len());
        }
    }
    let Some(output) = output else { return Ok(()) };
    match range {
        Some((a, b)) if gif.is_none() || frame.is_none() => {
            if output.extension().is_some_and(|e| e == "png" || e == "exr") {
                anyhow::bail!(
                    "-o {}: with --frames the output is a folder (frames are written as frame_NNNNN.png)",
                    output.display()
                );
            }
            std::fs::create_dir_all(&output)
                .with_context(|| format!("cannot create {}", output.display()))?;
            let ext = if exr { "exr" } else { "png" };
            let bar = progress(quiet, u64::from(b - a + 1), "frames");
            (a..=b).into_par_iter().try_for_each(|k| {
                let img = relexport_exporters::preview::render(plan, rest.as_ref(), k, &options);
                save(
                    &output.join(format!("frame_{k:05}.{ext}")),
                    &img,
                    options.exposure,
                )?;
                bar.inc(1);
                Ok::<(), relexport_exporters::ExportError>(())
            })?;
            bar.finish_and_clear();
            if !quiet {
                eprintln!("wrote {} frame(s) to {}", b - a + 1, output.display());
            }
        }
        _ => {
            let k = frame.unwrap_or(0);
            let img = relexport_exporters::preview::render(plan, rest.as_ref(), k, &options);
            let path = if exr && output.extension().is_none_or(|e| e != "exr") {
                output.with_extension("exr")
            } else {
                output
            };
            save(&path, &img, options.exposure)?;
            if let Some(mask) = &coverage {
                relexport_exporters::export::write_atomic(
                    mask,
                    &relexport_exporters::preview::encode_coverage(&img),
                )?;
            }
            if !quiet {
                eprintln!(
                    "wrote {} (frame {k}, {}×{}, {} pixels covered)",
                    path.display(),
                    img.width,
                    img.height,
                    img.covered()
                );
            }
        }
    }
    Ok(())
}

/// What `relexport trace` was asked.
#[derive(clap::Args)]
struct TraceArgs {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output: an image (.png 8-bit sRGB, .exr linear float) with --frame, a folder of
    /// trace_NNNNN.png (or .exr with --exr) with --frames.
    #[arg(short, long, value_name = "PATH")]
    output: PathBuf,
    /// The frame to render.
    #[arg(long, value_name = "K", default_value_t = 0, conflicts_with = "frames")]
    frame: u32,
    /// Frames to render into the folder -o: A..B (inclusive) or a single K.
    #[arg(long, value_name = "A..B")]
    frames: Option<String>,
    /// Linear EXR instead of PNG for a folder of frames.
    #[arg(long, requires = "frames")]
    exr: bool,
    /// Image size WxH instead of the scene's resolution (same field of view).
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// N×N samples per pixel on a regular grid (1: the pixel centre).
    #[arg(long, value_name = "N", default_value_t = 2)]
    samples: u32,
    /// Builtin spheres and cubes as exact surfaces instead of their triangle meshes.
    #[arg(long)]
    analytic: bool,
    /// Shade mesh hits by interpolating the rest-frame shading of the triangle's corners (as
    /// the mesh pipeline does) instead of shading with the interpolated normal; the exact D
    /// is applied either way. With --compare this isolates what relativity costs the mesh
    /// pipeline from ordinary Gouraud shading.
    #[arg(long)]
    vertex_shading: bool,
    /// Multiplies radiance before display encoding (PNG).
    #[arg(long, default_value_t = 1.0)]
    exposure: f64,
    /// Also rasterize the frame (mesh pipeline, same size) and print the silhouette mismatch
    /// and colour error against the trace.
    #[arg(long)]
    compare: bool,
    /// Worker threads. Default: one per core.
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
}

fn trace(a: TraceArgs) -> anyhow::Result<()> {
    let size = a.size.as_deref().map(parse_size).transpose()?;
    if !(a.exposure.is_finite() && a.exposure > 0.0) {
        anyhow::bail!("--exposure must be a positive number, got {}", a.exposure);
    }
    if a.samples == 0 || a.samples > 64 {
        anyhow::bail!(
            "--samples {}: must be in 1..=64 (N×N samples per pixel)",
            a.samples
        );
    }
    let is_image = a
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("exr"));
    match (&a.frames, is_image) {
        (None, false) => anyhow::bail!(
            "-o {}: the output must be a .png or .exr file (or a folder, with --frames)",
            a.output.display()
        ),
        (Some(_), true) => anyhow::bail!(
            "-o {}: with --frames the output is a folder (frames are written as trace_NNNNN.png)",
            a.output.display()
        ),
        _ => {}
    }
    let loaded = load_scene(&a.scene)?;
    warn_all(&loaded);
    let plan = &loaded.plan;
    let total = plan.scene.time.frames;
    let range = match &a.frames {
        Some(f) => parse_frame_range(f, total)?,
        None => {
            if a.frame >= total {
                anyhow::bail!("--frame {}: the scene has frames 0..{}", a.frame, total - 1);
            }
            (a.frame, a.frame)
        }
    };
    let options = relexport::trace::TraceOptions {
        samples: a.samples,
        size,
        geometry: if a.analytic {
            relexport::trace::Geometry::Analytic
        } else {
            relexport::trace::Geometry::Mesh
        },
        shading: if a.vertex_shading {
            relexport::trace::Shading::Vertex
        } else {
            relexport::trace::Shading::Smooth
        },
    };
    let tracer = relexport::trace::Tracer::new(plan, &options)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.scene.display()))?;
    let camera = *tracer.camera();
    if a.frames.is_some() {
        std::fs::create_dir_all(&a.output)
            .with_context(|| format!("cannot create {}", a.output.display()))?;
    }
    let count = u64::from(range.1 - range.0 + 1);
    let bar = progress(a.quiet, count * u64::from(camera.height), "rows");
    let start = std::time::Instant::now();
    for k in range.0..=range.1 {
        let traced = tracer.trace(k, &|| bar.inc(1));
        let path = if a.frames.is_some() {
            a.output.join(format!(
                "trace_{k:05}.{}",
                if a.exr { "exr" } else { "png" }
            ))
        } else {
            a.output.clone()
        };
        relexport_exporters::preview::save(&path, &traced.to_image(), a.exposure)?;
        if a.compare {
            let raster = relexport_exporters::preview::render(
                plan,
                None,
                k,
                &PreviewOptions {
                    size: Some([camera.width, camera.height]),
                    ..Default::default()
                },
            );
            let g = relexport::trace::agreement(&traced, &raster);
            bar.suspend(|| {
                println!(
                    "mesh pipeline vs trace, frame {k}: coverage mismatch {:.3} % of {} object pixels; \
                     relative luminance error over {} interior pixels: mean {:.3} %, 99th percentile {:.3} %",
                    100.0 * g.coverage_mismatch,
                    g.object_pixels,
                    g.compared_pixels,
                    100.0 * g.luminance_error_mean,
                    100.0 * g.luminance_error_p99
                )
            });
        }
        if !a.quiet && a.frames.is_none() {
            let covered = traced.coverage.iter().filter(|&&c| c >= 0.5).count();
            bar.suspend(|| {
                eprintln!(
                    "wrote {} (frame {k}, {}×{}, {}×{} samples per pixel, {covered} pixels covered, {:.2} s)",
                    path.display(),
                    camera.width,
                    camera.height,
                    a.samples,
                    a.samples,
                    start.elapsed().as_secs_f64()
                )
            });
        }
    }
    bar.finish_and_clear();
    if !a.quiet && a.frames.is_some() {
        eprintln!(
            "wrote {count} frame(s) to {} ({}×{}, {}×{} samples per pixel, {:.2} s)",
            a.output.display(),
            camera.width,
            camera.height,
            a.samples,
            a.samples,
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Trace(args) => pool(args.jobs)?.install(|| trace(args)),
        Command::Bench {
            sections,
            repeats,
            vertices,
            out,
            python,
        } => {
            if repeats == 0 || vertices < 100 {
                anyhow::bail!("--repeats must be at least 1 and --vertices at least 100");
            }
            let report =
                relexport_exporters::bench::run(&relexport_exporters::bench::BenchOptions {
                    repeats,
                    vertices,
                    out: out.clone(),
                    python,
                    sections,
                })?;
            println!("{report}");
            eprintln!("CSV files and report.md in {}", out.display());
            Ok(())
        }
        Command::Preview {
            scene,
            output,
            frame,
            frames,
            gif,
            exr,
            side_by_side,
            size,
            exposure,
            coverage,
            jobs,
            quiet,
        } => {
            let size = size.as_deref().map(parse_size).transpose()?;
            let options = PreviewOptions {
                size,
                exposure,
                side_by_side,
            };
            pool(jobs)?.install(|| {
                preview(
                    scene, output, frame, frames, gif, exr, options, coverage, quiet,
                )
            })
        }
        Command::Check { scene } => {
            let loaded = load_scene(&scene)?;
            warn_all(&loaded);
            let mut out = std::io::stdout().lock();
            match std::io::Write::write_all(&mut out, print_plan(&loaded).as_bytes()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
                _ => Ok(()),
            }
        }
        Command::Export {
            scene,
            output,
            frames,
            jobs,
            quiet,
            format,
            bundle,
            bundle_max_mb,
            timings,
        } => {
            let started = std::time::Instant::now();
            if bundle_max_mb == 0 {
                anyhow::bail!("--bundle-max-mb must be at least 1");
            }
            let options = relexport_exporters::export::ExportOptions {
                format: match format {
                    FormatArg::Gltf => relexport_exporters::export::Format::Gltf,
                    FormatArg::Pov => relexport_exporters::export::Format::Pov,
                },
                bundle,
                bundle_max_bytes: bundle_max_mb.saturating_mul(1 << 20),
            };
            let pool = pool(jobs)?;
            let loaded = load_scene(&scene)?;
            warn_all(&loaded);
            let total = loaded.plan.scene.time.frames;
            let range = match &frames {
                Some(f) => parse_frame_range(f, total)?,
                None => (0, total - 1),
            };
            let count = u64::from(range.1 - range.0 + 1);
            let bar = progress(quiet, count, "frames");
            let summary =
                pool.install(|| export(&loaded, &output, range, options, &|| bar.inc(1)))?;
            bar.finish_and_clear();
            if summary.coarsened.0 > 0 {
                eprintln!(
                    "warning: {} frame(s) exceeded accuracy.max_triangles = {}; their subdivision tolerance \
                     was loosened uniformly, by up to {}× (see \"subdivision\" in sequence.json)",
                    summary.coarsened.0, loaded.plan.scene.accuracy.max_triangles, summary.coarsened.1
                );
            }
            let unconverged: Vec<&relexport_exporters::manifest::FrameEntry> = summary
                .manifest
                .frames
                .iter()
                .filter(|f| f.unconverged > 0 && (range.0..=range.1).contains(&f.index))
                .collect();
            if let Some(first) = unconverged.first() {
                let total: usize = unconverged.iter().map(|f| f.unconverged).sum();
                eprintln!(
                    "warning: the light-cone solve did not converge for {total} vertex/vertices in {} \
                     frame(s) (first: frame {}); their best estimates were written (see \
                     \"unconverged\" in sequence.json)",
                    unconverged.len(),
                    first.index
                );
            }
            if timings {
                eprint!(
                    "{}",
                    timings_table(
                        &loaded,
                        &summary,
                        pool.current_num_threads(),
                        started.elapsed()
                    )
                );
            }
            if !quiet {
                let tris: usize = summary.manifest.frames.iter().map(|f| f.triangles).sum();
                eprintln!(
                    "wrote {} frame(s) of \"{}\" to {}{} ({} frames listed, {} triangles in all)",
                    summary.written,
                    loaded.plan.scene.name,
                    output.display(),
                    if summary.merged {
                        ", merged with the existing sequence.json"
                    } else {
                        ""
                    },
                    summary.manifest.frames.len(),
                    tris
                );
            }
            Ok(())
        }
    }
}

/// The `export --timings` table: the stages' times (summed over frames, per frame and as a
/// share of the frames' total) under the whole command's elapsed time.
fn timings_table(
    loaded: &LoadedScene,
    summary: &relexport_exporters::export::ExportSummary,
    threads: usize,
    whole: std::time::Duration,
) -> String {
    use std::fmt::Write;
    let t = &summary.timings;
    let s = &t.stages;
    let frames = summary.written.max(1) as f64;
    let rows = [
        ("solve", s.solve),
        ("colour", s.colour),
        ("subdivision decisions", s.decisions),
        ("refinement", s.refinement),
        ("encode", t.encode),
        ("write", t.write),
    ];
    let sum: f64 = rows.iter().map(|(_, d)| d.as_secs_f64()).sum();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "timings: whole command {:.3} s ({} frame(s), {threads} worker thread(s))",
        whole.as_secs_f64(),
        summary.written
    );
    let _ = writeln!(
        out,
        "  load scene and meshes   {:9.3} s",
        loaded.load_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "  plan                    {:9.3} s",
        loaded.plan_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "  per frame (worker time summed over frames; {:.3} s in all):",
        sum
    );
    for (name, d) in rows {
        let d = d.as_secs_f64();
        let _ = writeln!(
            out,
            "    {name:<22}{d:9.3} s {:9.2} ms/frame {:5.1} %",
            1e3 * d / frames,
            if sum > 0.0 { 100.0 * d / sum } else { 0.0 }
        );
    }
    out
}

fn on_off(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

fn print_plan(loaded: &LoadedScene) -> String {
    use std::fmt::Write;
    let mut w = String::new();
    let s = &loaded.plan.scene;
    writeln!(w, "scene \"{}\" ({})", s.name, loaded.path.display()).unwrap();
    writeln!(
        w,
        "  c = {}   frames = {}   observer time {} .. {}   fps = {}",
        s.c, s.time.frames, s.time.start, s.time.end, s.time.fps
    )
    .unwrap();
    let e = &s.effects;
    writeln!(
        w,
        "  effects: contraction {}, light delay {}, doppler {}, searchlight {}, illumination aberration {}",
        on_off(e.contraction),
        on_off(e.light_delay),
        on_off(e.doppler),
        on_off(e.searchlight),
        on_off(e.illumination_aberration)
    ).unwrap();
    let o = &s.observer;
    writeln!(
        w,
        "  observer: position {:?}  β = {:?}  |β| = {}  γ = {:.6}",
        o.position.to_array(),
        o.beta.vector().to_array(),
        o.beta.speed(),
        o.beta.lorentz_factor()
    )
    .unwrap();
    writeln!(
        w,
        "  camera: look {:?}  up {:?}  fov {}°  {}×{}",
        o.look.to_array(),
        o.up.to_array(),
        o.fov_deg,
        o.resolution[0],
        o.resolution[1]
    )
    .unwrap();
    let a = &s.accuracy;
    if a.subdivide {
        writeln!(
            w,
            "  subdivision: tolerance {}, {} topology, max_depth {}, max_triangles {} per frame",
            match a.tolerance {
                relexport::scene::ToleranceSpec::Pixels(px) => format!("{px} px"),
                relexport::scene::ToleranceSpec::Arcmin(am) => format!("{am} arcmin"),
            },
            match a.topology {
                relexport::scene::Topology::Adaptive => "adaptive",
                relexport::scene::Topology::Fixed => "fixed",
            },
            a.max_depth,
            a.max_triangles
        )
        .unwrap();
    } else {
        writeln!(w, "  subdivision: off").unwrap();
    }
    writeln!(
        w,
        "  colour: {} model, exposure {}, shift_compress {}, {} light(s), ambient {}",
        match s.colour.model {
            relexport::scene::ColourModel::Spectral => "spectral",
            relexport::scene::ColourModel::Bands => "five-band",
        },
        s.colour.exposure,
        s.colour.shift_compress,
        s.lighting.lights.len(),
        s.lighting.ambient
    )
    .unwrap();
    writeln!(w, "  objects:").unwrap();
    for obj in &loaded.plan.objects {
        let st = obj.stages;
        let per_frame = if st.static_relative {
            "static relative to observer: geometry computed once, clock advanced per frame"
                .to_string()
        } else {
            let mut v = Vec::new();
            let motion = obj.motion();
            match motion {
                relexport::kinematics::Motion::Inertial(_) => {
                    if st.contraction {
                        v.push("contraction (once)");
                    }
                    v.push(if st.light_delay {
                        "light-cone solve (closed form)"
                    } else {
                        "simultaneous picture"
                    });
                }
                relexport::kinematics::Motion::Accelerated(_) => {
                    v.push("uniform proper acceleration (Born-rigid)");
                }
                relexport::kinematics::Motion::Keyframes(_) => v.push("keyframed path"),
            }
            if !motion.is_inertial() {
                v.push(if st.light_delay {
                    "light-cone solve (bracketed Newton per vertex)"
                } else {
                    "simultaneous picture (bracketed Newton per vertex)"
                });
            }
            v.push("boost to observer");
            v.push("Doppler factor");
            v.push("clock");
            v.push(if obj.colour().is_constant() {
                "colour (once)"
            } else {
                "colour from D"
            });
            if obj.has_patterns() {
                v.push("clock patterns");
            }
            if s.accuracy.subdivide {
                v.push("adaptive subdivision");
            }
            format!("per frame: {}", v.join(", "))
        };
        writeln!(
            w,
            "    {:<20} {:>7} vertices {:>7} triangles  |β| = {:<10.6} γ = {:<10.6} {}{}",
            format!("\"{}\"", obj.name),
            obj.vertex_count(),
            obj.triangle_count(),
            obj.beta.speed(),
            obj.gamma,
            per_frame,
            if obj.motion().is_inertial() {
                ""
            } else {
                " (β and γ at world time 0)"
            }
        )
        .unwrap();
    }
    w
}
