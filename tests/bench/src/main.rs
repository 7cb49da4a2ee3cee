//! `relexport-bench`: what every stage and knob of relexport costs, measured on this machine —
//! in-process sections (kernel, colour, effects, accuracy, raster, scale, motion, texture, lights) and
//! whole-process sections (`relexport export` against writing the same bytes and a numpy peer;
//! `relexport preview` against pyvista, with coverage checks), with CSV files and PNG charts.
//!
//! A development tool, not part of the product: `scripts/bench.sh` builds and runs it next to
//! the release `relexport` binary it measures.

mod plot;
mod process;
mod sections;

use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Measure what stages and effects cost (medians, side-by-side ratios, CSV into --out).
#[derive(Parser)]
#[command(name = "relexport-bench", version)]
struct Cli {
    /// Sections to run, comma-separated: kernel, colour, effects, accuracy, raster, scale,
    /// motion, texture (per-texel against per-vertex colour), lights (lamps and shadows per vertex-frame), process (whole export commands),
    /// preview (time-to-image against pyvista).
    #[arg(
        long,
        default_value = "kernel,colour,effects,accuracy,raster,scale,motion,texture,lights,process,preview",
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
    /// The `relexport` binary the whole-process sections run. Default: the one beside this
    /// program (`cargo build --release` puts both in target/release).
    #[arg(long, value_name = "PATH")]
    relexport: Option<PathBuf>,
}

static RELEXPORT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// The repository root.
fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The `relexport` binary under measurement.
fn relexport_binary() -> anyhow::Result<PathBuf> {
    let path = RELEXPORT.get().cloned().map_or_else(
        || {
            let me = std::env::current_exe()?;
            Ok::<_, std::io::Error>(me.with_file_name("relexport"))
        },
        Ok,
    )?;
    if !path.is_file() {
        anyhow::bail!(
            "{}: no relexport binary there (build it with `cargo build --release`, or pass \
             --relexport PATH)",
            path.display()
        );
    }
    Ok(path)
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

fn run(cli: Cli) -> anyhow::Result<()> {
    if cli.repeats == 0 || cli.vertices < 100 {
        anyhow::bail!("--repeats must be at least 1 and --vertices at least 100");
    }
    if let Some(p) = cli.relexport {
        let _ = RELEXPORT.set(p);
    }
    let report = sections::run(&sections::BenchOptions {
        repeats: cli.repeats,
        vertices: cli.vertices,
        out: cli.out.clone(),
        python: cli.python,
        sections: cli.sections,
    })?;
    println!("{report}");
    eprintln!("CSV files and report.md in {}", cli.out.display());
    Ok(())
}
