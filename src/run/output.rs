//! Output sinks for runs: CSV time series, NumPy `.npy` frames, ParaView `.vtp` + `.pvd`,
//! `summary.json`. Every sink writes as it goes, so an interrupted run keeps what it wrote.

use crate::error::{HoopError, Result};
use crate::Vec3;
use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Map an I/O error to [`HoopError::Io`] naming `path`.
pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> HoopError + '_ {
    move |source| HoopError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A CSV file with a header row, one row per output step, flushed at every row.
pub struct Csv {
    file: File,
    path: PathBuf,
    len: u64,
}

impl Csv {
    /// Create (or, with `append`, reopen) `path` with the given column names.
    pub fn open(path: &Path, columns: &[&str], append: bool) -> Result<Csv> {
        Self::open_at(path, columns, append.then_some(u64::MAX))
    }

    /// Create `path` with the given column names, or (`keep = Some(len)`) reopen it to append
    /// after its first `len` bytes (what a checkpoint recorded: rows written after it, by a
    /// run that failed or was killed before its next checkpoint, are dropped).
    pub fn open_at(path: &Path, columns: &[&str], keep: Option<u64>) -> Result<Csv> {
        let exists = keep.is_some() && path.exists();
        let mut file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(!exists)
            .open(path)
            .map_err(io(path))?;
        let len = if exists {
            let now = file.metadata().map_err(io(path))?.len();
            let len = now.min(keep.unwrap_or(u64::MAX));
            if len < now {
                file.set_len(len).map_err(io(path))?;
            }
            file.seek(SeekFrom::Start(len)).map_err(io(path))?;
            len
        } else {
            let header = format!("{}\n", columns.join(","));
            file.write_all(header.as_bytes()).map_err(io(path))?;
            header.len() as u64
        };
        Ok(Csv {
            file,
            path: path.to_path_buf(),
            len,
        })
    }

    /// Bytes written so far (the header included).
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether nothing has been written (not even the header).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Write one row.
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        let line: Vec<String> = values.iter().map(|v| format!("{v:.10e}")).collect();
        let line = format!("{}\n", line.join(","));
        self.file
            .write_all(line.as_bytes())
            .map_err(io(&self.path))?;
        self.len += line.len() as u64;
        self.file.flush().map_err(io(&self.path))
    }
}

/// A growing `.npy` array of shape `(frames, nodes, 3)`, little-endian f64. The header is
/// padded to a fixed size and rewritten in place after every appended frame.
pub struct NpyFrames {
    file: File,
    path: PathBuf,
    nodes: usize,
    frames: usize,
}

const NPY_HEADER: usize = 128;

impl NpyFrames {
    fn header(frames: usize, nodes: usize) -> Vec<u8> {
        let dict = format!(
            "{{'descr': '<f8', 'fortran_order': False, 'shape': ({frames}, {nodes}, 3), }}"
        );
        let mut h = Vec::with_capacity(NPY_HEADER);
        h.extend_from_slice(b"\x93NUMPY\x01\x00");
        let len = (NPY_HEADER - 10) as u16;
        h.extend_from_slice(&len.to_le_bytes());
        h.extend_from_slice(dict.as_bytes());
        while h.len() < NPY_HEADER - 1 {
            h.push(b' ');
        }
        h.push(b'\n');
        h
    }

    /// Create `path` for frames of `nodes` nodes, or reopen it holding `frames` frames.
    pub fn open(path: &Path, nodes: usize, frames: usize) -> Result<NpyFrames> {
        let mut file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(path)
            .map_err(io(path))?;
        let want = (NPY_HEADER + frames * nodes * 3 * 8) as u64;
        file.set_len(want).map_err(io(path))?;
        file.seek(SeekFrom::Start(0)).map_err(io(path))?;
        file.write_all(&Self::header(frames, nodes))
            .map_err(io(path))?;
        Ok(NpyFrames {
            file,
            path: path.to_path_buf(),
            nodes,
            frames,
        })
    }

    /// Append one frame of node positions (m).
    pub fn push(&mut self, x: &[Vec3]) -> Result<()> {
        let p = &self.path;
        let mut buf = Vec::with_capacity(self.nodes * 24);
        for r in x {
            for c in 0..3 {
                buf.extend_from_slice(&r[c].to_le_bytes());
            }
        }
        self.file.seek(SeekFrom::End(0)).map_err(io(p))?;
        self.file.write_all(&buf).map_err(io(p))?;
        self.frames += 1;
        self.file.seek(SeekFrom::Start(0)).map_err(io(p))?;
        self.file
            .write_all(&Self::header(self.frames, self.nodes))
            .map_err(io(p))?;
        self.file.flush().map_err(io(p))
    }

    /// Frames written.
    pub fn frames(&self) -> usize {
        self.frames
    }
}

/// Write one ParaView PolyData frame: the closed coil as a polyline, with point data.
pub fn write_vtp(path: &Path, x: &[Vec3], point_data: &[(&str, Vec<[f64; 3]>)]) -> Result<()> {
    write_vtp_loops(path, &[x], point_data)
}

/// Write one ParaView PolyData frame of several closed coils (one polyline each), with point
/// data over all their points in order.
pub fn write_vtp_loops(
    path: &Path,
    loops: &[&[Vec3]],
    point_data: &[(&str, Vec<[f64; 3]>)],
) -> Result<()> {
    let mut s = String::new();
    let n: usize = loops.iter().map(|l| l.len()).sum();
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n");
    s.push_str(&format!(
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
        loops.len()
    ));
    s.push_str("<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for r in loops.iter().flat_map(|l| l.iter()) {
        s.push_str(&format!("{:.9e} {:.9e} {:.9e}\n", r.x, r.y, r.z));
    }
    s.push_str("</DataArray></Points>\n<PointData>\n");
    for (name, data) in point_data {
        s.push_str(&format!(
            "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">\n"
        ));
        for v in data {
            s.push_str(&format!("{:.6e} {:.6e} {:.6e}\n", v[0], v[1], v[2]));
        }
        s.push_str("</DataArray>\n");
    }
    s.push_str("</PointData>\n<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    let mut start = 0;
    let mut offsets = Vec::new();
    let mut total = 0;
    for l in loops {
        let m = l.len();
        for i in 0..=m {
            s.push_str(&format!("{} ", start + i % m));
        }
        start += m;
        total += m + 1;
        offsets.push(total.to_string());
    }
    s.push_str(&format!(
        "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">{}</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n",
        offsets.join(" ")
    ));
    std::fs::write(path, s).map_err(io(path))
}

/// Write the ParaView collection file listing `(time, file name)` frames.
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (t, f) in frames {
        s.push_str(&format!(
            "<DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
        ));
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(io(path))
}

/// Write a JSON value atomically (temporary file, then rename).
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(value).map_err(|e| HoopError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&tmp, text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_valid_and_grows() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("x.npy");
        let mut f = NpyFrames::open(&p, 2, 0).unwrap();
        f.push(&[Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)])
            .unwrap();
        f.push(&[Vec3::new(7.0, 8.0, 9.0), Vec3::new(10.0, 11.0, 12.0)])
            .unwrap();
        let b = std::fs::read(&p).unwrap();
        assert_eq!(&b[..6], b"\x93NUMPY");
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + hl]).unwrap();
        assert!(h.contains("(2, 2, 3)"), "{h}");
        assert_eq!(b.len(), 10 + hl + 2 * 2 * 3 * 8);
        let last = f64::from_le_bytes(b[b.len() - 8..].try_into().unwrap());
        assert_eq!(last, 12.0);
        // reopen and continue
        let mut g = NpyFrames::open(&p, 2, 2).unwrap();
        g.push(&[Vec3::zeros(), Vec3::zeros()]).unwrap();
        assert_eq!(std::fs::read(&p).unwrap().len(), 10 + hl + 3 * 2 * 3 * 8);
    }
}
