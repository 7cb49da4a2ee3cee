//! Files as every writer and reader of the file side handles them: inputs read only when they
//! are regular files under a size limit, outputs written under a temporary name and renamed when
//! complete, and the temporaries a killed writer left removed.
//!
//! Temporaries carry the writer's `HOST-PID` tag (`writer_tag`): `NAME.HOST-PID.tmp` for a file
//! being written, `NAME.HOST-PID.part` for a bundle part waiting for its final name. Writers on
//! several machines sharing a folder never share one, and a temporary of this machine whose
//! process is gone is a leftover ([`remove_stale_temporaries`]).

use crate::ExportError;
use std::path::{Path, PathBuf};

/// Reads a whole input file that must be a regular file of at most `limit` bytes: a FIFO, a
/// device or a folder is refused before it is opened (so nothing blocks or reads forever).
///
/// # Errors
/// A message naming what the path is, or its size against the limit, or the I/O error.
pub fn read_regular(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read file: {e}"))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a pipe, socket or device)"
        };
        return Err(format!("cannot read file: it is {kind}"));
    }
    if meta.len() > limit {
        return Err(format!(
            "the file has {} bytes, more than the limit of {limit}",
            meta.len()
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read file: {e}"))?;
    if bytes.len() as u64 > limit {
        return Err(format!(
            "the file grew past the limit of {limit} bytes while being read"
        ));
    }
    Ok(bytes)
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that
/// `path` is either absent, the old file, or complete.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    write_atomic_with(path, |w| std::io::Write::write_all(w, bytes))
}

/// [`write_atomic`] for content streamed by `write` into a buffered writer.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), ExportError> {
    use std::io::Write;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", writer_tag()));
    let tmp = PathBuf::from(tmp);
    let result = std::fs::File::create(&tmp).and_then(|f| {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
        write(&mut w)?;
        w.flush()
    });
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(ExportError::io(&tmp, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| ExportError::io(path, e))
}

/// `HOST-PID` of this process: temporary files carry it, so that writers on several machines
/// sharing a folder never share one, and a killed writer's leftovers can be told apart.
pub(crate) fn writer_tag() -> &'static str {
    static TAG: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TAG.get_or_init(|| format!("{}-{}", host_name(), std::process::id()))
}

fn host_name() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_default();
    let name: String = name
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if name.is_empty() {
        "host".to_string()
    } else {
        name
    }
}

/// The name of bundle part `i` of an export of frames `range` while it waits for its final
/// name: `.sequence_part_A-B_III.HOST-PID.part`.
pub fn bundle_part_name(range: (u32, u32), i: usize) -> String {
    format!(
        ".sequence_part_{}-{}_{i:03}.{}.part",
        range.0,
        range.1,
        writer_tag()
    )
}

/// Removes the temporary files that writers on this machine left in `dir` when they were killed
/// (their process no longer exists): files being written (`.tmp`) and bundle parts (`.part`).
/// Files of live writers and of other machines are kept. Returns the names removed.
pub fn remove_stale_temporaries(dir: &Path) -> Vec<String> {
    let host = host_name();
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return removed;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(stem) = name
            .strip_suffix(".tmp")
            .or_else(|| name.strip_suffix(".part"))
        else {
            continue;
        };
        let Some((_, tag)) = stem.rsplit_once('.') else {
            continue;
        };
        let Some((h, pid)) = tag.rsplit_once('-') else {
            continue;
        };
        if h != host || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        if !Path::new("/proc").join(pid).exists() && std::fs::remove_file(entry.path()).is_ok() {
            removed.push(name);
        }
    }
    removed.sort();
    removed
}
