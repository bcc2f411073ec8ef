//! Bounded resources: the largest input file read into memory, the memory a problem may take
//! (estimated before it is allocated), the largest sweep and the most parallel jobs. Each
//! limit is refused with the estimate, the limit and how to raise it (an environment variable,
//! so that the CLI, the library and the Python module share them). docs/reliability.md.

use crate::error::{HoopError, Result};
use std::io::Read;
use std::path::Path;

/// Largest mesh or checkpoint file read (bytes; `HOOP_MAX_FILE_BYTES`): 1 GiB, a mesh of
/// about 15 million nodes (the node count where Expand's memory passes 24 GB is 600,000).
pub const MAX_DATA_FILE_BYTES: u64 = 1 << 30;
/// Largest scenario or sweep file read (bytes): 64 MiB of TOML.
pub const MAX_TEXT_FILE_BYTES: u64 = 64 << 20;
/// Largest number of runs of a sweep (`HOOP_MAX_RUNS`), checked before any is planned: a
/// planned run holds its scenario (about 2 kB), and planning takes ~50 µs a run, so 100,000
/// runs plan in seconds within ~200 MB (a seed-style trade study has thousands).
pub const MAX_SWEEP_RUNS: u64 = 100_000;
/// Most parallel jobs of a sweep (more are refused): far beyond any one machine's cores.
pub const MAX_JOBS: usize = 1024;

/// Expand's memory per node (bytes): measured 32-35 KB at N = 4096-16384 (peak RSS of
/// `hoop run`, docs/reliability.md), with a margin.
pub const EXPAND_BYTES_PER_NODE: f64 = 40e3;
/// Memory per node of a coil's geometry and its magnetic sums (`hoop force`, the rigid
/// modes' bodies; the tree code at 1e6 nodes stays under 2 GB): with a margin.
pub const COIL_BYTES_PER_NODE: f64 = 3e3;

/// An environment override of a limit: a number, with an optional `K`, `M`, `G` or `T`
/// (powers of 1024) for bytes. `None` when unset; an unreadable value is an error.
fn env_limit(var: &str) -> Result<Option<f64>> {
    let Ok(text) = std::env::var(var) else {
        return Ok(None);
    };
    let t = text.trim();
    let (num, mult) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let m = match c.to_ascii_uppercase() {
                'K' => 1024.0,
                'M' => 1024.0 * 1024.0,
                'G' => 1024.0 * 1024.0 * 1024.0,
                'T' => 1024.0 * 1024.0 * 1024.0 * 1024.0,
                _ => 0.0,
            };
            (&t[..i], m)
        }
        _ => (t, 1.0),
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && mult > 0.0 => Ok(Some(v * mult)),
        _ => Err(HoopError::Parameter {
            key: var.into(),
            reason: format!("`{text}` is not a positive number (bytes may end in K, M, G or T)"),
        }),
    }
}

/// The memory available to hoop (bytes): `HOOP_MAX_MEMORY` when set, else the machine's
/// `MemAvailable` (Linux), else no limit.
pub fn memory_limit() -> Result<Option<f64>> {
    if let Some(v) = env_limit("HOOP_MAX_MEMORY")? {
        return Ok(Some(v));
    }
    let Ok(info) = std::fs::read_to_string("/proc/meminfo") else {
        return Ok(None);
    };
    Ok(info
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))
        .and_then(|r| r.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map(|kb| kb * 1024.0))
}

/// Refuse `what` (a problem of `nodes` nodes at `bytes_per_node`) when its estimated memory
/// is above [`memory_limit`].
pub fn check_memory(what: &str, nodes: usize, bytes_per_node: f64) -> Result<()> {
    let need = nodes as f64 * bytes_per_node;
    if let Some(limit) = memory_limit()? {
        if need > limit {
            return Err(HoopError::Parameter {
                key: "nodes".into(),
                reason: format!(
                    "{what} of {nodes} nodes needs about {:.1} GB, more than the {:.1} GB \
                     available (set HOOP_MAX_MEMORY, e.g. HOOP_MAX_MEMORY=64G, to allow more)",
                    need / 1e9,
                    limit / 1e9
                ),
            });
        }
    }
    Ok(())
}

/// The run count limit of a sweep: `HOOP_MAX_RUNS` or [`MAX_SWEEP_RUNS`].
pub fn max_runs() -> Result<u64> {
    Ok(env_limit("HOOP_MAX_RUNS")?.map_or(MAX_SWEEP_RUNS, |v| v as u64))
}

/// Read the whole of `path`, refusing a file larger than `cap` bytes (or than
/// `HOOP_MAX_FILE_BYTES` where set) before reading more than that (a device such as
/// /dev/zero, a wrong file).
pub fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>> {
    let cap = env_limit("HOOP_MAX_FILE_BYTES")?.map_or(cap, |v| v as u64);
    let io = |source| HoopError::Io {
        path: path.to_path_buf(),
        source,
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let mut buf = Vec::new();
    f.take(cap + 1).read_to_end(&mut buf).map_err(io)?;
    if buf.len() as u64 > cap {
        return Err(HoopError::Scenario {
            path: path.to_path_buf(),
            reason: format!(
                "larger than {cap} bytes, more than hoop reads of such a file (set \
                 HOOP_MAX_FILE_BYTES to allow more)"
            ),
        });
    }
    Ok(buf)
}

/// [`read_capped`] as UTF-8 text.
pub fn read_text_capped(path: &Path, cap: u64) -> Result<String> {
    let bytes = read_capped(path, cap)?;
    String::from_utf8(bytes).map_err(|e| HoopError::Scenario {
        path: path.to_path_buf(),
        reason: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_without_end_is_refused_at_the_cap() {
        let e = read_capped(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("larger than"), "{e}");
    }

    #[test]
    fn a_file_at_the_cap_is_read_whole() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("f");
        std::fs::write(&p, vec![b'a'; 100]).unwrap();
        assert_eq!(read_capped(&p, 100).unwrap().len(), 100);
        assert!(read_capped(&p, 99).is_err());
    }
}
