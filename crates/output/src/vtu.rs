//! VTK XML snapshots: one `.vtu` UnstructuredGrid per state and a `.pvd` collection.
//!
//! Particles are points with one VTK_VERTEX cell each, so ParaView shows them directly
//! (Points representation or the Point Gaussian filter) and filters such as Threshold
//! work per particle. Binary data arrays are written inline as base64 with a UInt64
//! byte-count header (`header_type="UInt64"`): the file stays well-formed XML, is about
//! a third smaller than ASCII, and round-trips every bit of an f64.

use std::fmt::Write as _;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use base64::Engine as _;

use crate::snapshot::Snapshot;
use crate::{OutputError, Result};

/// VTK_VERTEX, a single point cell.
const VTK_VERTEX: u8 = 1;

/// How data arrays are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// Human-readable numbers (shortest representation that round-trips).
    Ascii,
    /// Little-endian raw values, base64-encoded inline.
    #[default]
    Binary,
}

/// A value type that VTK can store in a DataArray.
trait VtkValue: Copy {
    const TYPE: &'static str;
    fn push_le(self, out: &mut Vec<u8>);
    fn push_ascii(self, out: &mut String);
}

impl VtkValue for f64 {
    const TYPE: &'static str = "Float64";
    fn push_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_ascii(self, out: &mut String) {
        // `{:e}` is Rust's shortest round-trip form without 300-digit expansions.
        let _ = write!(out, "{self:e}");
    }
}

macro_rules! int_value {
    ($t:ty, $name:literal) => {
        impl VtkValue for $t {
            const TYPE: &'static str = $name;
            fn push_le(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn push_ascii(self, out: &mut String) {
                let _ = write!(out, "{self}");
            }
        }
    };
}
int_value!(u8, "UInt8");
int_value!(u32, "UInt32");
int_value!(i64, "Int64");

struct ArrayWriter {
    encoding: Encoding,
    out: String,
}

impl ArrayWriter {
    fn array<T: VtkValue>(&mut self, name: &str, components: usize, values: impl ExactSizeIterator<Item = T>) {
        let format = match self.encoding {
            Encoding::Ascii => "ascii",
            Encoding::Binary => "binary",
        };
        let _ = write!(self.out, "        <DataArray type=\"{}\"", T::TYPE);
        if !name.is_empty() {
            let _ = write!(self.out, " Name=\"{name}\"");
        }
        if components > 1 {
            let _ = write!(self.out, " NumberOfComponents=\"{components}\"");
        }
        let _ = writeln!(self.out, " format=\"{format}\">");
        self.out.push_str("          ");
        match self.encoding {
            Encoding::Ascii => {
                for (k, v) in values.enumerate() {
                    if k > 0 {
                        // Line breaks keep editors and diff tools usable on big files.
                        self.out.push(if k % (6 * components.max(1)) == 0 { '\n' } else { ' ' });
                    }
                    v.push_ascii(&mut self.out);
                }
            }
            Encoding::Binary => {
                let n = values.len() * std::mem::size_of::<T>();
                let mut bytes = Vec::with_capacity(8 + n);
                // Uncompressed inline binary: header and data are one base64 stream.
                bytes.extend_from_slice(&(n as u64).to_le_bytes());
                for v in values {
                    v.push_le(&mut bytes);
                }
                base64::engine::general_purpose::STANDARD.encode_string(&bytes, &mut self.out);
            }
        }
        self.out.push_str("\n        </DataArray>\n");
    }
}

fn flat3(v: &[[f64; 3]]) -> impl ExactSizeIterator<Item = f64> + '_ {
    // ExactSizeIterator is not implemented for Flatten, so index instead.
    (0..v.len() * 3).map(move |k| v[k / 3][k % 3])
}

/// The `.vtu` document for one snapshot, as a string.
pub fn vtu_string(snap: &Snapshot, encoding: Encoding) -> Result<String> {
    snap.validate()?;
    let n = snap.len();
    let mut w = ArrayWriter { encoding, out: String::with_capacity(64 + n * 160) };
    w.out.push_str("<?xml version=\"1.0\"?>\n");
    w.out.push_str("<!-- accrete snapshot. SI units. plastic_state: 0 elastic, 1 compaction, 2 tension. -->\n");
    let _ = writeln!(
        w.out,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    );
    w.out.push_str("  <UnstructuredGrid>\n    <FieldData>\n");
    // ParaView reads TimeValue as the dataset's time when a file is opened alone.
    let _ = writeln!(
        w.out,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{:e}</DataArray>",
        snap.time
    );
    w.out.push_str("    </FieldData>\n");
    let _ = writeln!(w.out, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    w.out.push_str("      <PointData Scalars=\"density\" Vectors=\"velocity\">\n");
    w.array("density", 1, snap.density.iter().copied());
    w.array("porosity", 1, snap.porosity.iter().copied());
    w.array("velocity", 3, flat3(snap.velocity));
    w.array("pressure", 1, snap.pressure.iter().copied());
    w.array("deviatoric_stress_norm", 1, snap.stress_norm.iter().copied());
    w.array("plastic_state", 1, snap.plastic_state.iter().map(|s| *s as u8));
    w.array("body", 1, snap.body.iter().copied());
    w.array("id", 1, snap.id.iter().copied());
    // Optional arrays, written when given (ParaView's SPH Volume Interpolator and SPH
    // Plane Interpolator ask for mass and smoothing length; `fragment` colours remnants).
    if !snap.mass.is_empty() {
        w.array("mass", 1, snap.mass.iter().copied());
    }
    if !snap.smoothing_length.is_empty() {
        w.array("smoothing_length", 1, snap.smoothing_length.iter().copied());
    }
    if !snap.fragment.is_empty() {
        w.array("fragment", 1, snap.fragment.iter().copied());
    }
    w.out.push_str("      </PointData>\n      <Points>\n");
    w.array("", 3, flat3(snap.position));
    w.out.push_str("      </Points>\n      <Cells>\n");
    w.array("connectivity", 1, (0..n).map(|k| k as i64));
    w.array("offsets", 1, (1..n + 1).map(|k| k as i64));
    w.array("types", 1, (0..n).map(|_| VTK_VERTEX));
    w.out.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    Ok(w.out)
}

/// Write one snapshot as a `.vtu` file.
pub fn write_vtu(path: &Path, snap: &Snapshot, encoding: Encoding) -> Result<()> {
    let text = vtu_string(snap, encoding)?;
    write_atomically(path, text.as_bytes())
}

/// Write a `.pvd` collection listing `(time, file name relative to the .pvd)` pairs.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<()> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (time, file) in entries {
        let _ = writeln!(s, "    <DataSet timestep=\"{time:e}\" group=\"\" part=\"0\" file=\"{}\"/>", xml_escape(file));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_atomically(path, s.as_bytes())
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Write through a temporary file and rename, so a reader (ParaView reloading the `.pvd`
/// of a run in progress) never sees a half-written file.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let file = fs::File::create(&tmp).map_err(|e| OutputError::io(&tmp, e))?;
    let mut w = BufWriter::new(file);
    w.write_all(bytes).and_then(|_| w.flush()).map_err(|e| OutputError::io(&tmp, e))?;
    drop(w);
    fs::rename(&tmp, path).map_err(|e| OutputError::io(path, e))
}

/// A growing series of snapshots in one directory: `PREFIX_00000.vtu`, … and `PREFIX.pvd`.
///
/// The `.pvd` is rewritten after every snapshot, so an interrupted run still leaves a
/// valid time series of what it wrote.
#[derive(Debug)]
pub struct SnapshotSeries {
    dir: PathBuf,
    prefix: String,
    encoding: Encoding,
    entries: Vec<(f64, String)>,
}

impl SnapshotSeries {
    /// A series that writes into `dir` (which must exist) with file names starting
    /// `prefix` and data arrays stored as `encoding`; nothing is written yet.
    pub fn new(dir: impl Into<PathBuf>, prefix: impl Into<String>, encoding: Encoding) -> Self {
        SnapshotSeries { dir: dir.into(), prefix: prefix.into(), encoding, entries: Vec::new() }
    }

    /// Write the next snapshot and update the collection; returns the `.vtu` path.
    pub fn write(&mut self, snap: &Snapshot) -> Result<PathBuf> {
        let name = format!("{}_{:05}.vtu", self.prefix, self.entries.len());
        let path = self.dir.join(&name);
        write_vtu(&path, snap, self.encoding)?;
        self.entries.push((snap.time, name));
        write_pvd(&self.pvd_path(), &self.entries)?;
        Ok(path)
    }

    /// Write `snap` over the last snapshot written (same time and file), e.g. the final
    /// state again with its fragment ids once the analysis has found them.
    pub fn rewrite_last(&mut self, snap: &Snapshot) -> Result<PathBuf> {
        let Some((_, name)) = self.entries.last() else {
            return Err(OutputError::Invalid("no snapshot has been written yet".into()));
        };
        let path = self.dir.join(name);
        write_vtu(&path, snap, self.encoding)?;
        Ok(path)
    }

    /// Path of the `.pvd` collection.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.prefix))
    }

    /// `(time, file name)` of every snapshot written so far.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
}
