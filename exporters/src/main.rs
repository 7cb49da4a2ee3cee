//! `relexport`: export what an observer really sees of relativistic scenes.

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relexport_exporters::export::{export, load_scene, parse_frame_range, LoadedScene};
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

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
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
        } => {
            if jobs == Some(0) {
                anyhow::bail!("--jobs must be at least 1");
            }
            let loaded = load_scene(&scene)?;
            warn_all(&loaded);
            let total = loaded.plan.scene.time.frames;
            let range = match &frames {
                Some(f) => parse_frame_range(f, total)?,
                None => (0, total - 1),
            };
            let count = u64::from(range.1 - range.0 + 1);
            let bar = if quiet {
                ProgressBar::hidden()
            } else {
                let b = ProgressBar::with_draw_target(Some(count), ProgressDrawTarget::stderr());
                b.set_style(
                    ProgressStyle::with_template(
                        "{bar:40} {pos}/{len} frames  {elapsed} (eta {eta})",
                    )
                    .expect("valid template"),
                );
                b
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(jobs.unwrap_or(0))
                .build()
                .context("cannot start worker threads")?;
            let summary = pool.install(|| export(&loaded, &output, range, &|| bar.inc(1)))?;
            bar.finish_and_clear();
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
    writeln!(w, "  objects:").unwrap();
    for obj in &loaded.plan.objects {
        let st = obj.stages;
        let per_frame = if st.static_relative {
            "static relative to observer: geometry computed once, clock advanced per frame"
                .to_string()
        } else {
            let mut v = Vec::new();
            if st.contraction {
                v.push("contraction (once)");
            }
            v.push(if st.light_delay {
                "light-cone solve (closed form)"
            } else {
                "simultaneous picture"
            });
            v.push("boost to observer");
            v.push("Doppler factor");
            v.push("clock");
            format!("per frame: {}", v.join(", "))
        };
        writeln!(
            w,
            "    {:<20} {:>7} vertices {:>7} triangles  |β| = {:<10.6} γ = {:<10.6} {}",
            format!("\"{}\"", obj.name),
            obj.vertex_count(),
            obj.triangle_count(),
            obj.beta.speed(),
            obj.gamma,
            per_frame
        )
        .unwrap();
    }
    w
}
