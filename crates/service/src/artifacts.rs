//! Run artifacts: the files a worker renders at the end of a computed run — the final
//! density images (views along z, y and x), the energy/Q(t) plot, the time series as CSV
//! and the final snapshot as a gzip-compressed VTU — the same figures `accrete run` writes.
//! They are kept with the result (in the database by default, or as files under
//! `--artifact-dir`), at most `--artifact-max-bytes` per run.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use accrete_output::{ImageOptions, OwnedSnapshot, PlasticState, PlotOptions, TimeSample, TimeSeries, View};
use accrete_runner::Scenario;
use accrete_sph::scenario::MaterialSpec;
use accrete_sph::{Branch, Particles, Simulation};

use crate::storage::{ArtifactBody, NewArtifact};

/// Where and how much to keep.
#[derive(Clone, Debug, Default)]
pub struct ArtifactSettings {
    /// Total bytes per run; 0 keeps nothing.
    pub max_bytes: u64,
    /// Files under this directory instead of the database.
    pub dir: Option<PathBuf>,
}

/// Media type of the figures.
pub const PNG: &str = "image/png";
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

/// Collects what the artifacts are drawn from while the run steps: the energy series
/// (thinned to about 2000 samples) and a copy of the final state.
pub struct Collector {
    series: Option<TimeSeries>,
    interval: f64,
    solid_density: Option<f64>,
    final_state: Option<OwnedSnapshot>,
    spacing: f64,
}

impl Collector {
    /// A collector for a run of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        Collector {
            series: None,
            interval: scenario.t_end / 2000.0,
            solid_density: match &scenario.material {
                MaterialSpec::Sirono(m) => Some(m.solid_density),
                MaterialSpec::Elastic(_) => None,
            },
            final_state: None,
            spacing: 0.0,
        }
    }

    /// Called after every step (from the engine's observer).
    pub fn on_step(&mut self, sim: &Simulation) {
        if self.series.is_none() {
            let initial = sim.initial_diagnostics();
            let mut ts = TimeSeries::new(initial.kinetic_energy, self.interval);
            ts.record(time_sample(initial));
            self.series = Some(ts);
            self.spacing = sim.spacing();
        }
        // A run ends when it reaches t_end or when a stop is requested (settled).
        let last = sim.is_finished() || sim.stop_was_requested();
        if let Some(ts) = self.series.as_mut() {
            ts.contact_time = sim.contact_time();
            if last {
                ts.record_final(time_sample(sim.diagnostics()));
            } else {
                ts.record(time_sample(sim.diagnostics()));
            }
        }
        if last {
            self.final_state = Some(snapshot_of(sim, self.solid_density));
        }
    }
}

/// One row of the time series from a step's diagnostics (`accrete run` writes the same).
pub fn time_sample(d: &accrete_sph::Diagnostics) -> TimeSample {
    TimeSample {
        step: d.step,
        time: d.time,
        dt: d.dt,
        kinetic_energy: d.kinetic_energy,
        density_min: d.density_min,
        density_max: d.density_max,
        momentum: d.momentum,
        angular_momentum: d.angular_momentum,
    }
}

/// The kernel's arrays now as an output snapshot.
fn snapshot_of(sim: &Simulation, solid_density: Option<f64>) -> OwnedSnapshot {
    particles_snapshot(sim.particles(), sim.time(), sim.smoothing_length(), solid_density)
}

/// `p` at `time` with smoothing length `h` as an output snapshot: the one conversion of the
/// kernel's arrays for files, shared by the worker's artifacts and `accrete run`.
pub fn particles_snapshot(p: &Particles, time: f64, h: f64, solid_density: Option<f64>) -> OwnedSnapshot {
    OwnedSnapshot {
        time,
        position: p.position.iter().map(|v| [v.x, v.y, v.z]).collect(),
        velocity: p.velocity.iter().map(|v| [v.x, v.y, v.z]).collect(),
        density: p.density.clone(),
        porosity: match solid_density {
            Some(rs) => p.density.iter().map(|d| 1.0 - d / rs).collect(),
            None => vec![0.0; p.len()],
        },
        pressure: p.pressure.clone(),
        stress_norm: p.deviatoric_stress.iter().map(|s| s.norm()).collect(),
        plastic_state: p
            .branch
            .iter()
            .map(|b| match b {
                Branch::Elastic => PlasticState::Elastic,
                Branch::Compaction => PlasticState::Compaction,
                Branch::Tension => PlasticState::Tension,
            })
            .collect(),
        body: p.body.clone(),
        id: p.id.clone(),
        mass: p.mass.clone(),
        smoothing_length: vec![h; p.len()],
        fragment: Vec::new(),
    }
}

/// Render the artifacts of a finished run, most useful first, keeping those that fit in
/// `settings.max_bytes` together. `key` names the run (the scenario hash) for temporary
/// files and the artifact directory. A figure that cannot be drawn is logged and left out:
/// the result itself is what matters.
pub fn render(scenario: &Scenario, collected: &Collector, key: &str, settings: &ArtifactSettings) -> Vec<NewArtifact> {
    if settings.max_bytes == 0 {
        return Vec::new();
    }
    let scratch = std::env::temp_dir().join(format!("accrete-artifacts-{}-{key}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&scratch) {
        tracing::warn!("artifacts: cannot create {}: {e}", scratch.display());
        return Vec::new();
    }
    let files = draw_files(scenario, collected, &scratch);
    let _ = std::fs::remove_dir_all(&scratch);
    let mut kept = Vec::new();
    let mut budget = settings.max_bytes;
    for (name, content_type, encoding, bytes) in files {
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

fn draw_files(scenario: &Scenario, c: &Collector, scratch: &Path) -> Vec<File> {
    let mut files: Vec<File> = Vec::new();
    let name = if scenario.name.is_empty() { "scenario" } else { scenario.name.as_str() };
    let mut png = |file: &str, drawn: accrete_output::Result<()>| match drawn
        .map_err(|e| e.to_string())
        .and_then(|_| std::fs::read(scratch.join(file)).map_err(|e| e.to_string()))
    {
        Ok(bytes) => files.push((file.to_string(), PNG, None, bytes)),
        Err(e) => tracing::warn!("artifact {file} not drawn: {e}"),
    };
    if let Some(state) = &c.final_state {
        let rho0 = scenario.material.initial_density();
        // As `accrete run`: from the initial density up, 0.5 % and 99.5 % quantiles, so a few
        // extreme particles at the contact do not wash out the remnants' compaction.
        let mut sorted = state.density.clone();
        sorted.sort_by(f64::total_cmp);
        let quantile = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        let (lo, hi) = (quantile(0.005).min(rho0), quantile(0.995).max(rho0 * 1.1));
        let contact = c.series.as_ref().and_then(|s| s.contact_time);
        let subtitle = match contact {
            Some(tc) => format!("t − t_contact = {:.3} s", state.time - tc),
            None => format!("t = {:.3} s (no contact)", state.time),
        };
        for (view, file) in
            [(View::Z, "final_density.png"), (View::Y, "final_density_y.png"), (View::X, "final_density_x.png")]
        {
            let opts = ImageOptions {
                title: format!("{name}: density"),
                subtitle: subtitle.clone(),
                view,
                particle_radius: 0.5 * c.spacing,
                density_range: Some((lo, hi)),
                ..Default::default()
            };
            png(file, accrete_output::render_density_png(&scratch.join(file), &state.view(), &opts));
            if file == "final_density.png" {
                if let Some(ts) = c.series.as_ref().filter(|ts| ts.samples.len() >= 2) {
                    let opts = PlotOptions { title: format!("{name}: kinetic energy and Q(t)"), ..Default::default() };
                    png("energy.png", accrete_output::render_energy_png(&scratch.join("energy.png"), ts, &opts));
                }
            }
        }
    }
    if let Some(ts) = &c.series {
        files.push(("timeseries.csv".into(), CSV, None, ts.to_csv().into_bytes()));
    }
    if let Some(state) = &c.final_state {
        match accrete_output::vtu::vtu_string(&state.view(), accrete_output::Encoding::Binary) {
            Ok(xml) => match gzip(xml.as_bytes()) {
                Ok(bytes) => files.push(("final.vtu".into(), VTU, Some("gzip".into()), bytes)),
                Err(e) => tracing::warn!("artifact final.vtu not compressed: {e}"),
            },
            Err(e) => tracing::warn!("artifact final.vtu not written: {e}"),
        }
    }
    files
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
