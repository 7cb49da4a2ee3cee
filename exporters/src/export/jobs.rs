//! Planning the work: frame ranges of shards, the `--frames` argument, and whether an export
//! fits in memory before anything is written ([`MemoryEstimate`]).

use crate::ExportError;
use relexport::Plan;
use std::path::Path;

/// Splits frames `0..frames` into `count` consecutive ranges (inclusive) of sizes that differ by
/// at most one, the larger first: what `relexport shards` prints, one shard per cluster task.
///
/// # Errors
/// [`ExportError::Usage`] when `count` is 0 or more than the frames.
pub fn shard_ranges(frames: u32, count: u32) -> Result<Vec<(u32, u32)>, ExportError> {
    if count == 0 || count > frames {
        return Err(ExportError::Usage(format!(
            "--count {count}: must be between 1 and the scene's {frames} frame(s)"
        )));
    }
    let (base, extra) = (frames / count, frames % count);
    let mut start = 0;
    Ok((0..count)
        .map(|i| {
            let len = base + u32::from(i < extra);
            let range = (start, start + len - 1);
            start += len;
            range
        })
        .collect())
}

/// Parses a frame range `A..B` (inclusive), `A..=B` or a single `K`, checked against `frames`.
///
/// # Errors
/// [`ExportError::Usage`] for malformed or out-of-range ranges.
pub fn parse_frame_range(text: &str, frames: u32) -> Result<(u32, u32), ExportError> {
    let bad = || {
        ExportError::Usage(format!(
            "--frames {text}: expected A..B (inclusive) or a single frame K, with 0 <= A <= B < {frames}"
        ))
    };
    let (a, b) = match text.split_once("..") {
        Some((a, b)) => (a, b.strip_prefix('=').unwrap_or(b)),
        None => (text, text),
    };
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a > b || b >= frames {
        return Err(bad());
    }
    Ok((a, b))
}

/// Peak memory of an export, from a linear model measured on this project's bench machine
/// (tests/bench/RESULTS.md, "Memory"): a fixed part (program, spectral tables), a part per
/// vertex of the scene's meshes (the plan: source meshes, rest-frame data, constant colours), and
/// a part per vertex for each worker thread (one frame in f64, converted as it is written).
/// Vertices added by subdivision come on top (at most what `accuracy.max_triangles` allows per frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Vertices of the scene's meshes.
    pub vertices: usize,
    /// Worker threads.
    pub workers: usize,
    /// The estimated peak, bytes.
    pub bytes: u64,
    /// Memory the export may use: `RELEXPORT_MEMORY_BYTES`, else the smaller of the system's
    /// available memory and the cgroup's limit (as Slurm sets it), when known.
    pub available: Option<u64>,
}

impl MemoryEstimate {
    /// Fixed memory of an export, bytes.
    pub const FIXED_BYTES: u64 = 80 << 20;
    /// Bytes per vertex of the scene for the plan.
    pub const PLAN_BYTES_PER_VERTEX: u64 = 160;
    /// Bytes per vertex of the scene for each worker's frame.
    pub const FRAME_BYTES_PER_VERTEX: u64 = 80;

    /// Bytes per texel of a textured object's albedo texture, held by the plan.
    pub const PLAN_BYTES_PER_TEXEL: u64 = 12;
    /// Bytes per texel for each worker's bake: the observed texture (f32 RGB), its coverage
    /// flags and their copies while dilating, the 8-bit image and its PNG (counted from the
    /// buffers, not measured).
    pub const FRAME_BYTES_PER_TEXEL: u64 = 40;

    /// The estimate for `plan` exported with `workers` threads.
    pub fn of(plan: &Plan, workers: usize) -> MemoryEstimate {
        let vertices: usize = plan.objects.iter().map(|o| o.vertex_count()).sum();
        let texels: u64 = plan
            .objects
            .iter()
            .filter_map(|o| o.texture())
            .map(|(t, _, _)| u64::from(t.width()) * u64::from(t.height()))
            .sum();
        let texture_bytes = texels
            * (Self::PLAN_BYTES_PER_TEXEL + workers.max(1) as u64 * Self::FRAME_BYTES_PER_TEXEL);
        MemoryEstimate {
            vertices,
            workers,
            bytes: Self::peak(vertices as u64, workers as u64) + texture_bytes,
            available: available_memory(),
        }
    }

    fn peak(vertices: u64, workers: u64) -> u64 {
        Self::FIXED_BYTES
            + vertices
                * (Self::PLAN_BYTES_PER_VERTEX + workers.max(1) * Self::FRAME_BYTES_PER_VERTEX)
    }

    /// The largest scene (in vertices) that fits in `bytes` with `workers` threads.
    pub fn largest_scene(bytes: u64, workers: u64) -> u64 {
        bytes.saturating_sub(Self::FIXED_BYTES)
            / (Self::PLAN_BYTES_PER_VERTEX + workers.max(1) * Self::FRAME_BYTES_PER_VERTEX)
    }

    /// One line for `check`.
    pub fn describe(&self) -> String {
        let gb = |b: u64| b as f64 / 1e9;
        let mut line = format!(
            "about {:.2} GB peak for {} vertices with {} worker thread(s) (plus what subdivision adds)",
            gb(self.bytes),
            self.vertices,
            self.workers
        );
        if let Some(a) = self.available {
            line += &format!(
                "; {:.1} GB available, enough for about {:.1} M vertices",
                gb(a),
                Self::largest_scene(a, self.workers as u64) as f64 / 1e6
            );
        }
        line
    }

    /// Refuses, before any frame, an export whose estimate exceeds the memory available, with
    /// the number of worker threads that would fit, if any.
    ///
    /// # Errors
    /// [`ExportError::Usage`] naming the estimate, what is available and what to change.
    pub fn check(&self) -> Result<(), ExportError> {
        let Some(available) = self.available else {
            return Ok(());
        };
        if self.bytes <= available {
            return Ok(());
        }
        let fits = (1..self.workers as u64)
            .rev()
            .find(|&w| Self::peak(self.vertices as u64, w) <= available);
        let advice = match fits {
            Some(w) => format!("use --jobs {w} (each worker holds one frame)"),
            None => format!(
                "even one worker needs more; this machine fits about {:.1} M vertices: use a \
                 coarser mesh or a machine with more memory",
                Self::largest_scene(available, 1) as f64 / 1e6
            ),
        };
        Err(ExportError::Usage(format!(
            "this export needs about {:.2} GB ({} vertices, {} worker thread(s)) but {:.2} GB \
             is available (RELEXPORT_MEMORY_BYTES overrides): {advice}",
            self.bytes as f64 / 1e9,
            self.vertices,
            self.workers,
            available as f64 / 1e9
        )))
    }
}

/// What an export may use: `RELEXPORT_MEMORY_BYTES` when set, else the smaller of
/// `MemAvailable` (/proc/meminfo) and the cgroup v2 limit left (`memory.max − memory.current`).
pub fn available_memory() -> Option<u64> {
    if let Some(v) = std::env::var_os("RELEXPORT_MEMORY_BYTES") {
        return v.to_str().and_then(|s| s.trim().parse().ok());
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kb| kb * 1024)
    });
    let read = |name: &str| {
        std::fs::read_to_string(Path::new("/sys/fs/cgroup").join(name))
            .ok()
            .and_then(|t| t.trim().parse::<u64>().ok())
    };
    let cgroup =
        read("memory.max").map(|max| max.saturating_sub(read("memory.current").unwrap_or(0)));
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}
