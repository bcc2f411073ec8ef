//! The saved scenario of a run folder: what `--resume DIR` rebuilds the run from (the
//! checkpoint itself is the run loop's, [`super::driver::Checkpoint`]).

use super::output::io;
use crate::error::{HoopError, Result};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// A 64-bit FNV-1a checksum of `bytes`, as 16 hex digits: what a checkpoint and its run's
/// saved scenario are checked against on resume (a changed digit changes it; not a
/// cryptographic hash).
pub fn checksum(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The checksum of the saved scenario of the run folder `dir` ([`checksum`] of
/// scenario.toml's text).
pub fn scenario_checksum(dir: &Path) -> Result<String> {
    let p = dir.join("scenario.toml");
    Ok(checksum(&std::fs::read(&p).map_err(io(&p))?))
}

/// The text of the scenario as a run folder saves it (`scenario.toml`, mesh paths made
/// absolute so that `--resume DIR` finds them from DIR).
pub fn scenario_text(scen: &Scenario, scen_path: &Path) -> Result<String> {
    let mut saved = scen.clone();
    let base = scen_path.parent().unwrap_or(Path::new("."));
    for c in saved.coil.iter_mut() {
        if let Some(m) = &c.mesh {
            if m.is_relative() {
                let p = base.join(m);
                c.mesh = Some(p.canonicalize().unwrap_or(p));
            }
        }
        // the gap the fold was built with, so that a resume rebuilds the same shape
        if c.mesh.is_none() && c.shape.is_some_and(|s| s.is_layered()) {
            c.fold_gap
                .get_or_insert(crate::geometry::folds::DEFAULT_FOLD_GAP_M);
        }
    }
    saved.to_toml().map_err(|e| HoopError::Scenario {
        path: scen_path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Write the scenario into a run folder ([`scenario_text`] into `scenario.toml`); returns
/// its [`checksum`].
pub fn save_scenario(scen: &Scenario, scen_path: &Path, dir: &Path) -> Result<String> {
    write_scenario(dir, &scenario_text(scen, scen_path)?)
}

/// Write a scenario's `text` into the run folder `dir` (`scenario.toml`); returns its
/// [`checksum`].
pub fn write_scenario(dir: &Path, text: &str) -> Result<String> {
    let sp = dir.join("scenario.toml");
    std::fs::write(&sp, text).map_err(io(&sp))?;
    Ok(checksum(text.as_bytes()))
}

/// Read the scenario saved in a run folder (for `--resume`).
pub fn saved_scenario(dir: &Path) -> Result<(Scenario, PathBuf)> {
    let p = dir.join("scenario.toml");
    Ok((Scenario::read(&p)?, p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::folds;
    use crate::scenario::CoilSpec;

    #[test]
    fn a_run_folder_records_the_gap_its_fold_was_built_with() {
        let d = tempfile::tempdir().unwrap();
        let mut s = crate::scenario::presets::default_scenario();
        s.coil.push(CoilSpec::default()); // a circle: no gap recorded
        crate::run::checkpoint::save_scenario(&s, Path::new("<test>"), d.path()).unwrap();
        let (back, _) = crate::run::checkpoint::saved_scenario(d.path()).unwrap();
        assert_eq!(back.coil[0].fold_gap, Some(folds::DEFAULT_FOLD_GAP_M));
        assert_eq!(back.coil[1].fold_gap, None);
    }
}
