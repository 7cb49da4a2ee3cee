//! `relexport`: export what an observer really sees of relativistic scenes.

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relexport_exporters::export::{export, load_scene, parse_frame_range, LoadedScene};
use relexport_exporters::preview::{write_previews, PreviewJob, PreviewOptions};
use relexport_exporters::trace::{write_traces, TraceJob};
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
        /// When DIR holds the sequence of another scene (or other settings, meshes or relexport
        /// version), discard it (its sequence.json and the frames it lists) instead of refusing.
        /// Shards of one scene — also running at the same time — always merge.
        #[arg(long)]
        replace: bool,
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
    /// Validate a scene and print the plan: objects, γ, and the stages that run per object.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Print the scene's normalized form instead: its tables as JSON with every default
        /// written out (reading it back, as TOML, gives the same scene).
        #[arg(long)]
        json: bool,
    },
    /// Print the JSON Schema of scene files (draft 2020-12): every key with its description,
    /// type, range and default, from the reader's own types. Save it beside a scene and start
    /// the scene with `#:schema ./scene.schema.json` for completion and checks in editors
    /// (taplo, Even Better TOML).
    Schema,
    /// Write every object's mesh as OBJ (builtins built, files read; before scale and rotation,
    /// relexport axes): DIR/object_000.obj, object_001.obj, … in scene order, one line per
    /// object printed. The Blender add-on builds a scene file's objects from them.
    Meshes {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output folder.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Print the frame ranges of N shards of a scene, one `A..B` per line, for `export --frames`
    /// on N machines or cluster tasks (scripts/slurm has a Slurm job array that does this).
    Shards {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Number of shards (consecutive ranges whose sizes differ by at most one frame).
        #[arg(long, value_name = "N")]
        count: u32,
        /// Print only shard I (0-based), e.g. from SLURM_ARRAY_TASK_ID.
        #[arg(long, value_name = "I")]
        index: Option<u32>,
    },
    /// Check a sequence folder: every frame of the scene listed in sequence.json and every listed
    /// file complete. Exit status 1 when something is missing or broken (after shards, e.g. as
    /// the job that depends on a Slurm array).
    Verify {
        /// The output folder of `export`.
        dir: PathBuf,
        /// Accept a folder that lists only part of the scene's frames (files must still be
        /// complete).
        #[arg(long)]
        partial: bool,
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
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let most = 4 * cores;
    if let Some(n) = jobs.filter(|&n| n > most) {
        anyhow::bail!(
            "--jobs {n}: at most {most} (4 × the {cores} core(s) of this machine; more threads \
             than cores only wait for each other)"
        );
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .context("cannot start worker threads")
}

/// `relexport preview`: turns the arguments into a [`PreviewJob`] and reports what it wrote.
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
    let loaded = load_scene(&scene)?;
    warn_all(&loaded);
    let plan = &loaded.plan;
    let total = plan.scene.time.frames;
    let range = frames
        .as_deref()
        .map(|f| parse_frame_range(f, total))
        .transpose()?;
    let mut job = PreviewJob {
        image: None,
        folder: None,
        gif: gif.map(|path| (range.unwrap_or((0, total - 1)), path)),
        options,
    };
    match (output, range) {
        (Some(dir), Some(r)) => {
            if dir.extension().is_some_and(|e| e == "png" || e == "exr") {
                anyhow::bail!(
                    "-o {}: with --frames the output is a folder (frames are written as frame_NNNNN.png)",
                    dir.display()
                );
            }
            job.folder = Some((r, dir, exr));
        }
        (Some(path), None) => {
            let path = if exr && path.extension().is_none_or(|e| e != "exr") {
                path.with_extension("exr")
            } else {
                path
            };
            job.image = Some((frame.unwrap_or(0), path, coverage));
        }
        (None, _) => {}
    }
    let ranges = job.gif.iter().map(|(r, _)| *r);
    let ranges = ranges.chain(job.folder.iter().map(|(r, ..)| *r));
    let count: u32 = ranges.map(|(a, b)| b - a + 1).sum();
    let bar = progress(quiet || count == 0, u64::from(count), "frames");
    let summary = write_previews(plan, &job, &|| bar.inc(1))?;
    bar.finish_and_clear();
    if quiet {
        return Ok(());
    }
    if let Some((_, path)) = &job.gif {
        eprintln!("wrote {} ({} frames)", path.display(), summary.gif_frames);
    }
    if let Some((_, dir, _)) = &job.folder {
        eprintln!(
            "wrote {} frame(s) to {}",
            summary.folder_frames,
            dir.display()
        );
    }
    if let (Some((k, ..)), Some((path, [w, h], covered))) = (&job.image, &summary.image) {
        eprintln!(
            "wrote {} (frame {k}, {w}×{h}, {covered} pixels covered)",
            path.display()
        );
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

/// `relexport trace`: turns the arguments into a [`TraceJob`] and reports each frame.
fn trace(a: TraceArgs) -> anyhow::Result<()> {
    let mut job = TraceJob {
        frames: (a.frame, a.frame),
        output: a.output,
        folder: a.frames.is_some(),
        exr: a.exr,
        exposure: a.exposure,
        compare: a.compare,
        options: relexport::trace::TraceOptions {
            samples: a.samples,
            size: a.size.as_deref().map(parse_size).transpose()?,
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
        },
    };
    job.check()?;
    let loaded = load_scene(&a.scene)?;
    warn_all(&loaded);
    let plan = &loaded.plan;
    if let Some(f) = &a.frames {
        job.frames = parse_frame_range(f, plan.scene.time.frames)?;
    }
    let count = u64::from(job.frames.1 - job.frames.0 + 1);
    let height = job
        .options
        .size
        .map_or(plan.scene.observer.resolution[1], |s| s[1]);
    let bar = progress(a.quiet, count * u64::from(height), "rows");
    let start = std::time::Instant::now();
    let mut size = [0, 0];
    let samples = job.options.samples;
    write_traces(
        plan,
        &a.scene.display().to_string(),
        &job,
        &|| bar.inc(1),
        &mut |t| {
            size = t.size;
            if let Some(g) = &t.agreement {
                bar.suspend(|| {
                    println!(
                        "mesh pipeline vs trace, frame {}: coverage mismatch {:.3} % of {} object pixels; \
                         relative luminance error over {} interior pixels: mean {:.3} %, 99th percentile {:.3} %",
                        t.frame,
                        100.0 * g.coverage_mismatch,
                        g.object_pixels,
                        g.compared_pixels,
                        100.0 * g.luminance_error_mean,
                        100.0 * g.luminance_error_p99
                    )
                });
            }
            if !a.quiet && !job.folder {
                bar.suspend(|| {
                    eprintln!(
                        "wrote {} (frame {}, {}×{}, {samples}×{samples} samples per pixel, {} pixels covered, {:.2} s)",
                        t.path.display(),
                        t.frame,
                        t.size[0],
                        t.size[1],
                        t.covered,
                        start.elapsed().as_secs_f64()
                    )
                });
            }
        },
    )?;
    bar.finish_and_clear();
    if !a.quiet && job.folder {
        eprintln!(
            "wrote {count} frame(s) to {} ({}×{}, {samples}×{samples} samples per pixel, {:.2} s)",
            job.output.display(),
            size[0],
            size[1],
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Trace(args) => pool(args.jobs)?.install(|| trace(args)),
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
        Command::Shards {
            scene,
            count,
            index,
        } => {
            let text = relexport_exporters::export::read_scene_text(&scene)?;
            let desc = relexport::scene::parse(&text, &scene.display().to_string())?;
            let ranges = relexport_exporters::export::shard_ranges(desc.time.frames, count)?;
            let chosen: Vec<(u32, u32)> = match index {
                Some(i) => match ranges.get(i as usize) {
                    Some(r) => vec![*r],
                    None => anyhow::bail!("--index {i}: shards are numbered 0..{}", count - 1),
                },
                None => ranges,
            };
            for (a, b) in chosen {
                println!("{a}..{b}");
            }
            Ok(())
        }
        Command::Verify { dir, partial } => {
            let v = relexport_exporters::manifest::verify(&dir)?;
            let m = &v.manifest;
            for (file, why) in &v.broken {
                eprintln!("error: {}: {why}", dir.join(file).display());
            }
            let missing: u32 = v.missing.iter().map(|(a, b)| b - a + 1).sum();
            if missing > 0 {
                let ranges: Vec<String> = v
                    .missing
                    .iter()
                    .map(|(a, b)| {
                        if a == b {
                            format!("{a}")
                        } else {
                            format!("{a}..{b}")
                        }
                    })
                    .collect();
                eprintln!(
                    "{}: {missing} of {} frame(s) not listed: {}",
                    dir.join(relexport_exporters::manifest::FILE_NAME).display(),
                    m.frame_count,
                    ranges.join(", ")
                );
            }
            if !v.broken.is_empty() || (missing > 0 && !partial) {
                anyhow::bail!(
                    "{}: incomplete ({} broken file(s), {missing} frame(s) missing)",
                    dir.display(),
                    v.broken.len()
                );
            }
            println!(
                "{}: scene \"{}\", {} of {} frame(s) listed and complete{}",
                dir.display(),
                m.scene,
                m.frames.len(),
                m.frame_count,
                if m.bundle.is_empty() {
                    String::new()
                } else {
                    format!(", {} bundle file(s)", m.bundle.len())
                }
            );
            Ok(())
        }
        Command::Meshes { scene, output } => {
            for (name, path) in relexport_exporters::export::write_meshes(&scene, &output)? {
                println!("{}\t{}", path.display(), name);
            }
            Ok(())
        }
        Command::Check { scene, json } => {
            let loaded = load_scene(&scene)?;
            warn_all(&loaded);
            let text = if json {
                let source = relexport_exporters::export::read_scene_text(&scene)?;
                let table = relexport::scene::normalized(&source, &scene.display().to_string())?;
                serde_json::to_string_pretty(&table)? + "\n"
            } else {
                relexport_exporters::export::describe_plan(&loaded)
            };
            print_all(&text)
        }
        Command::Schema => {
            print_all(&(serde_json::to_string_pretty(&relexport::scene::schema())? + "\n"))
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
            replace,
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
                replace,
            };
            // The scene first: a bad one is reported before any thread starts.
            let loaded = load_scene(&scene)?;
            let pool = pool(jobs)?;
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
                    relexport_exporters::export::timings_table(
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

/// Writes `text` to standard output; a closed pipe (`| head`) is not an error.
fn print_all(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match std::io::Write::write_all(&mut out, text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
