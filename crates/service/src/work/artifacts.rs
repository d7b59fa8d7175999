//! Run artifacts: the files a worker renders at the end of a computed run — the final
//! density images (views along z, y and x, and an SVG), the energy/Q(t) plot (PNG and
//! SVG), the time series as CSV and the final snapshot as a gzip-compressed VTU — drawn by
//! the code that writes `accrete run`'s files (`accrete_runner::files`).
//! They are kept with the result (in the database by default, or as files under
//! `--artifact-dir`), at most `--artifact-max-bytes` per run.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use accrete_output::View;
use accrete_runner::files::{self, Collector, FigureOptions};
use accrete_runner::{RunResult, Scenario};

use crate::storage::{ArtifactBody, NewArtifact};

/// Where and how much to keep.
#[derive(Clone, Debug, Default)]
pub struct ArtifactSettings {
    /// Total bytes per run; 0 keeps nothing.
    pub max_bytes: u64,
    /// Files under this directory instead of the database.
    pub dir: Option<PathBuf>,
    /// Where figures are drawn before they are kept.
    pub scratch: PathBuf,
}

impl ArtifactSettings {
    /// The settings of a worker process.
    pub fn of(config: &crate::config::WorkConfig) -> Self {
        ArtifactSettings {
            max_bytes: config.artifact_max_bytes,
            dir: config.artifact_dir.clone(),
            scratch: config.scratch_dir(),
        }
    }

    /// Fail unless figures can be drawn in the scratch directory (a read-only root file
    /// system without a writable temporary directory would lose every run's figures).
    pub fn check_writable(&self) -> Result<(), String> {
        if self.max_bytes == 0 {
            return Ok(());
        }
        let probe = self.scratch.join(format!("accrete-probe-{}", std::process::id()));
        let written = std::fs::create_dir_all(&probe).and_then(|_| std::fs::write(probe.join("probe"), b"ok"));
        let _ = std::fs::remove_dir_all(&probe);
        written.map_err(|e| {
            format!(
                "workers cannot draw figures in {}: {e}; give a writable --scratch-dir (ACCRETE_SCRATCH_DIR), \
                 mount one (an emptyDir on /tmp in Kubernetes), or keep no files with --artifact-max-bytes 0",
                self.scratch.display()
            )
        })
    }
}

/// Media type of the figures.
pub const PNG: &str = "image/png";
/// Media type of the vector figures.
pub const SVG: &str = "image/svg+xml";
/// Media type of the time series.
pub const CSV: &str = "text/csv; charset=utf-8";
/// VTK XML files are XML; there is no registered type of their own.
pub const VTU: &str = "application/xml";
/// Media type of `result.json`.
pub const JSON: &str = "application/json";

/// Is `name` a file name artifacts may have (also what the API accepts in a path)?
pub fn valid_name(name: &str) -> bool {
    (1..=64).contains(&name.len())
        && !name.starts_with('.')
        && name.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"_.-".contains(&b))
}

/// Render the artifacts of a finished run, most useful first, keeping those that fit in
/// `settings.max_bytes` together: the files `accrete run` writes (drawn by the same code,
/// `accrete_runner::files`) and the final snapshot as a gzip-compressed `final.vtu` with
/// every particle's fragment. `key` names the run (the scenario hash) for scratch files and
/// the artifact directory. A figure that cannot be drawn is logged and left out: the result
/// itself is what matters.
pub fn render(
    scenario: &Scenario,
    collected: &mut Collector,
    result: &RunResult,
    settings: &ArtifactSettings,
) -> Vec<NewArtifact> {
    if settings.max_bytes == 0 {
        return Vec::new();
    }
    let key = &result.scenario_hash;
    if let Some(state) = collected.final_state.as_mut() {
        files::label_fragments(state, result);
    }
    let scratch = settings.scratch.join(format!("accrete-artifacts-{}-{key}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&scratch) {
        tracing::warn!("artifacts: cannot create {}: {e}", scratch.display());
        return Vec::new();
    }
    let drawn = draw_files(scenario, collected, &scratch);
    let _ = std::fs::remove_dir_all(&scratch);
    let mut kept = Vec::new();
    let mut budget = settings.max_bytes;
    for (name, content_type, encoding, bytes) in drawn {
        let size = bytes.len() as u64;
        if size > budget {
            tracing::warn!(name = %name, size, budget, "artifact left out: over --artifact-max-bytes");
            continue;
        }
        let body = match &settings.dir {
            None => ArtifactBody::Bytes(bytes),
            Some(dir) => match write_file(dir, key, &name, &bytes) {
                Ok(path) => ArtifactBody::File { path, size },
                Err(e) => {
                    tracing::warn!(name = %name, "artifact left out: cannot write it under {}: {e}", dir.display());
                    continue;
                }
            },
        };
        budget -= size;
        kept.push(NewArtifact { name, content_type: content_type.into(), content_encoding: encoding, body });
    }
    kept
}

type File = (String, &'static str, Option<String>, Vec<u8>);

/// The order in which files are kept within the budget; `final.vtu` comes last.
const KEEP_ORDER: [&str; 8] = [
    "final_density.png",
    "energy.png",
    "final_density_y.png",
    "final_density_x.png",
    "final_density_z.png",
    "timeseries.csv",
    "energy.svg",
    "final_density.svg",
];

fn content_type(name: &str) -> &'static str {
    match name.rsplit('.').next() {
        Some("png") => PNG,
        Some("svg") => SVG,
        Some("csv") => CSV,
        _ => "application/octet-stream",
    }
}

fn draw_files(scenario: &Scenario, c: &Collector, scratch: &Path) -> Vec<File> {
    let opts = FigureOptions {
        name: if scenario.name.is_empty() { "scenario".into() } else { scenario.name.clone() },
        view: View::Z,
        density_range: None,
        initial_density: scenario.material.initial_density(),
    };
    let mut out: Vec<File> = Vec::new();
    match files::write_figures(scratch, c, &opts) {
        Ok(mut names) => {
            // Most useful first: the budget leaves out what comes last.
            names.sort_by_key(|n| KEEP_ORDER.iter().position(|k| k == n).unwrap_or(KEEP_ORDER.len()));
            for name in names {
                match std::fs::read(scratch.join(&name)) {
                    Ok(bytes) => out.push((name.clone(), content_type(&name), None, bytes)),
                    Err(e) => tracing::warn!("artifact {name} not read back: {e}"),
                }
            }
        }
        Err(e) => tracing::warn!("artifacts not drawn: {e}"),
    }
    match files::final_vtu(c) {
        Some(Ok(xml)) => match gzip(xml.as_bytes()) {
            Ok(bytes) => out.push(("final.vtu".into(), VTU, Some("gzip".into()), bytes)),
            Err(e) => tracing::warn!("artifact final.vtu not compressed: {e}"),
        },
        Some(Err(e)) => tracing::warn!("artifact final.vtu not written: {e}"),
        None => {}
    }
    out
}

fn gzip(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes)?;
    enc.finish()
}

/// Uncompress a stored gzip artifact for a client that does not accept gzip.
pub fn gunzip(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(bytes), &mut out)?;
    Ok(out)
}

/// Write `<dir>/<key[..2]>/<key>/<name>` (through a temporary name, so a reader never sees
/// half a file); returns the path relative to `dir`.
fn write_file(dir: &Path, key: &str, name: &str, bytes: &[u8]) -> std::io::Result<String> {
    let prefix: String = key.chars().take(2).collect();
    let relative = format!("{prefix}/{key}/{name}");
    let path = dir.join(&relative);
    let parent = path.parent().unwrap_or(dir);
    std::fs::create_dir_all(parent)?;
    let temp = parent.join(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&temp, bytes)?;
    std::fs::rename(&temp, &path)?;
    Ok(relative)
}

/// Read a file artifact back; `relative` comes from the database, so it is checked not to
/// leave the directory.
pub fn read_file(dir: &Path, relative: &str) -> std::io::Result<Vec<u8>> {
    let safe = Path::new(relative).components().all(|c| matches!(c, std::path::Component::Normal(_)));
    if !safe {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, "artifact path leaves the directory"));
    }
    std::fs::read(dir.join(relative))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert!(valid_name("final_density.png"));
        assert!(valid_name("result.json"));
        assert!(!valid_name("../etc/passwd"));
        assert!(!valid_name(".hidden"));
        assert!(!valid_name("a/b"));
        assert!(!valid_name(""));
        assert!(!valid_name("Final.png"));
    }

    #[test]
    fn gzip_round_trip() {
        let text = b"<VTKFile>".repeat(1000);
        let packed = gzip(&text).unwrap();
        assert!(packed.len() < text.len() / 10);
        assert_eq!(gunzip(&packed).unwrap(), text);
    }

    #[test]
    fn file_store_round_trip_and_path_check() {
        let dir = tempfile::tempdir().unwrap();
        let rel = write_file(dir.path(), "abcdef", "energy.png", b"png bytes").unwrap();
        assert_eq!(rel, "ab/abcdef/energy.png");
        assert_eq!(read_file(dir.path(), &rel).unwrap(), b"png bytes");
        assert!(read_file(dir.path(), "../outside").is_err());
        assert!(read_file(dir.path(), "/etc/passwd").is_err());
    }
}
