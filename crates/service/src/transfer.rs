//! The portable file of a sweep: its request and every run with its result, as JSON lines,
//! so that a map computed over days, on several machines or in cluster jobs can be moved
//! between databases (SQLite and PostgreSQL alike) and published.
//!
//! Line 1 is the header: the format, when and by which code and model version the file was
//! written, the sweep as stored, and how many run lines follow (a cut-off file is refused,
//! never half imported). Each further line is one run, with its scenario and, when it has
//! one, its result (the typed columns plus the full `result.json`). Stored JSON travels as
//! raw JSON, byte for byte, so the request still matches its hash after any number of
//! exports and imports. A file whose name ends in `.gz` is written gzip-compressed;
//! [`parse`] reads either.

use std::io::{Read, Write};

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use sha2::{Digest, Sha256};

use crate::storage::{ImportReport, Millis, ResultRecord, RunRecord, RunState, SweepRecord};

/// The `format` of the header line.
pub const FORMAT: &str = "accrete-sweep";
/// The version of the format this code writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Largest file [`parse`] accepts after decompression (a 10 000-point sweep with full
/// results is about 1 GB; a map of a few hundred points a few MB).
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// What is wrong with a file; the message names the line and the field.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct TransferError(pub String);

fn bad(line: usize, what: impl std::fmt::Display) -> TransferError {
    TransferError(format!("line {line}: {what}"))
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    format_version: u32,
    exported_at: Millis,
    /// The code that wrote the file (crate version and commit).
    code_version: String,
    /// The model version of that code: results in the file whose scenario hashes were
    /// made with another model version are not reused by this code's runs.
    model_version: String,
    sweep: SweepLine,
    runs: u64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepLine {
    name: String,
    request: Box<RawValue>,
    request_hash: String,
    base: Box<RawValue>,
    axes: Box<RawValue>,
    idempotency_key: Option<String>,
    max_attempts: u32,
    created_at: Millis,
    cancelled_at: Option<Millis>,
    refine: Option<Box<RawValue>>,
    refined_at: Option<Millis>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunLine {
    point_index: i64,
    level: i64,
    point_key: Option<String>,
    params: Box<RawValue>,
    scenario_hash: String,
    state: String,
    reused: bool,
    finished_at: Option<Millis>,
    error: Option<ErrorLine>,
    result: Option<ResultLine>,
    scenario: Box<RawValue>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ErrorLine {
    kind: String,
    message: Option<String>,
    diagnostics: Option<Box<RawValue>>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ResultLine {
    code_version: String,
    class: String,
    sub_label: Option<String>,
    settled: Option<bool>,
    /// `null` for NaN (nothing moved at the start).
    q: Option<f64>,
    fragment_count: i64,
    largest_remnant_mass_fraction: f64,
    largest_remnant_density: f64,
    wall_seconds: f64,
    particle_steps_per_second: f64,
    result: Box<RawValue>,
}

/// A parsed file: what [`crate::storage::SweepStore::import_sweep`] takes, and the header's
/// provenance.
pub struct SweepFile {
    /// The sweep as stored where it was exported.
    pub sweep: SweepRecord,
    /// Its runs, in grid order.
    pub runs: Vec<RunRecord>,
    /// The code that wrote the file.
    pub code_version: String,
    /// The model version of that code.
    pub model_version: String,
    /// When it was written.
    pub exported_at: Millis,
}

fn raw(json: &str, what: &str) -> Result<Box<RawValue>, TransferError> {
    RawValue::from_string(json.to_owned()).map_err(|e| TransferError(format!("stored {what} is not JSON: {e}")))
}

/// Stored numbers that JSON cannot hold (NaN, ±∞) are written as `null`.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The file's text: header line, then one line per run in grid order.
pub fn write(sweep: &SweepRecord, runs: &[RunRecord], exported_at: Millis) -> Result<String, TransferError> {
    let header = Header {
        format: FORMAT.to_owned(),
        format_version: FORMAT_VERSION,
        exported_at,
        code_version: accrete_runner::code_version().to_owned(),
        model_version: accrete_runner::model_version().to_owned(),
        sweep: SweepLine {
            name: sweep.name.clone(),
            request: raw(&sweep.request_json, "request")?,
            request_hash: sweep.request_hash.clone(),
            base: raw(&sweep.base_json, "base scenario")?,
            axes: raw(&sweep.axes_json, "axes")?,
            idempotency_key: sweep.idempotency_key.clone(),
            max_attempts: sweep.max_attempts,
            created_at: sweep.created_at,
            cancelled_at: sweep.cancelled_at,
            refine: sweep.refine_json.as_deref().map(|r| raw(r, "refinement")).transpose()?,
            refined_at: sweep.refined_at,
        },
        runs: runs.len() as u64,
    };
    let mut out = serde_json::to_string(&header).map_err(|e| TransferError(e.to_string()))?;
    out.push('\n');
    for run in runs {
        let line = RunLine {
            point_index: run.point_index,
            level: run.level,
            point_key: run.point_key.clone(),
            params: raw(&run.params_json, "run parameters")?,
            scenario_hash: run.scenario_hash.clone(),
            state: run.state.as_str().to_owned(),
            reused: run.reused,
            finished_at: run.finished_at,
            error: run
                .error_kind
                .as_ref()
                .map(|kind| -> Result<ErrorLine, TransferError> {
                    Ok(ErrorLine {
                        kind: kind.clone(),
                        message: run.error_message.clone(),
                        diagnostics: run.error_json.as_deref().map(|d| raw(d, "diagnostics")).transpose()?,
                    })
                })
                .transpose()?,
            result: run
                .result
                .as_ref()
                .map(|r| -> Result<ResultLine, TransferError> {
                    Ok(ResultLine {
                        code_version: r.code_version.clone(),
                        class: r.class.clone(),
                        sub_label: r.sub_label.clone(),
                        settled: r.settled,
                        q: finite(r.q),
                        fragment_count: r.fragment_count,
                        largest_remnant_mass_fraction: r.largest_remnant_mass_fraction,
                        largest_remnant_density: r.largest_remnant_density,
                        wall_seconds: r.wall_seconds,
                        particle_steps_per_second: r.particle_steps_per_second,
                        result: raw(&r.result_json, "result")?,
                    })
                })
                .transpose()?,
            scenario: raw(&run.scenario_json, "scenario")?,
        };
        out.push_str(&serde_json::to_string(&line).map_err(|e| TransferError(e.to_string()))?);
        out.push('\n');
    }
    Ok(out)
}

/// `text` as bytes, gzip-compressed when `gzip`.
pub fn encode(text: &str, gzip: bool) -> std::io::Result<Vec<u8>> {
    if !gzip {
        return Ok(text.as_bytes().to_vec());
    }
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(text.as_bytes())?;
    enc.finish()
}

/// The text of a file's bytes, gunzipped when they start with gzip's magic number.
pub fn decode(bytes: &[u8]) -> Result<String, TransferError> {
    let mut text = String::new();
    let read = if bytes.starts_with(&[0x1f, 0x8b]) {
        flate2::read::GzDecoder::new(bytes).take(MAX_FILE_BYTES + 1).read_to_string(&mut text)
    } else {
        bytes.take(MAX_FILE_BYTES + 1).read_to_string(&mut text)
    };
    read.map_err(|e| TransferError(format!("not a readable text file: {e}")))?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(TransferError(format!("larger than {MAX_FILE_BYTES} bytes")));
    }
    Ok(text)
}

fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

fn is_hash(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
}

/// Parse and check a whole file before anything is stored.
pub fn parse(text: &str) -> Result<SweepFile, TransferError> {
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l)).filter(|(_, l)| !l.trim().is_empty());
    let (n, first) = lines.next().ok_or_else(|| TransferError("the file is empty".into()))?;
    // The format first, so that another kind of file gets a plain answer.
    let format: Option<String> = serde_json::from_str::<serde_json::Value>(first)
        .ok()
        .and_then(|v| v.get("format").and_then(|f| f.as_str()).map(str::to_owned));
    if format.as_deref() != Some(FORMAT) {
        return Err(bad(n, format!("not an accrete sweep export (the header's `format` is not \"{FORMAT}\")")));
    }
    let header: Header = serde_json::from_str(first).map_err(|e| bad(n, format!("header: {e}")))?;
    if header.format_version != FORMAT_VERSION {
        return Err(bad(
            n,
            format!("`format_version` {} is not {FORMAT_VERSION}, the one this code reads", header.format_version),
        ));
    }
    let s = header.sweep;
    let request_json = s.request.get().to_owned();
    if sha256_hex(&request_json) != s.request_hash {
        return Err(bad(n, "`sweep.request_hash` is not the SHA-256 of `sweep.request`"));
    }
    if s.max_attempts == 0 {
        return Err(bad(n, "`sweep.max_attempts` must be at least 1"));
    }
    let sweep = SweepRecord {
        name: s.name,
        request_json,
        request_hash: s.request_hash,
        base_json: s.base.get().to_owned(),
        axes_json: s.axes.get().to_owned(),
        idempotency_key: s.idempotency_key,
        max_attempts: s.max_attempts,
        created_at: s.created_at,
        cancelled_at: s.cancelled_at,
        refine_json: s.refine.map(|r| r.get().to_owned()),
        refined_at: s.refined_at,
    };
    let mut runs = Vec::new();
    for (n, text) in lines {
        let line: RunLine = serde_json::from_str(text).map_err(|e| bad(n, format!("run: {e}")))?;
        runs.push(run_record(n, line)?);
    }
    if runs.len() as u64 != header.runs {
        return Err(TransferError(format!(
            "the header announces {} runs but the file has {}: cut off or edited; nothing imported",
            header.runs,
            runs.len()
        )));
    }
    Ok(SweepFile {
        sweep,
        runs,
        code_version: header.code_version,
        model_version: header.model_version,
        exported_at: header.exported_at,
    })
}

fn run_record(n: usize, line: RunLine) -> Result<RunRecord, TransferError> {
    if line.point_index < 0 || line.level < 0 {
        return Err(bad(n, "`point_index` and `level` must not be negative"));
    }
    if !is_hash(&line.scenario_hash) {
        return Err(bad(n, "`scenario_hash` is not 64 lower-case hex digits"));
    }
    let state = RunState::try_from(line.state).map_err(|e| bad(n, format!("`state`: {e}")))?;
    if state == RunState::Succeeded && line.result.is_none() {
        return Err(bad(n, "a succeeded run without `result`"));
    }
    let result = line.result.map(|r| ResultRecord {
        scenario_hash: line.scenario_hash.clone(),
        code_version: r.code_version,
        class: r.class,
        q: r.q.unwrap_or(f64::NAN),
        fragment_count: r.fragment_count,
        largest_remnant_mass_fraction: r.largest_remnant_mass_fraction,
        largest_remnant_density: r.largest_remnant_density,
        wall_seconds: r.wall_seconds,
        particle_steps_per_second: r.particle_steps_per_second,
        result_json: r.result.get().to_owned(),
        sub_label: r.sub_label,
        settled: r.settled,
    });
    let (error_kind, error_message, error_json) = match line.error {
        Some(e) => (Some(e.kind), e.message, e.diagnostics.map(|d| d.get().to_owned())),
        None => (None, None, None),
    };
    Ok(RunRecord {
        point_index: line.point_index,
        params_json: line.params.get().to_owned(),
        scenario_json: line.scenario.get().to_owned(),
        scenario_hash: line.scenario_hash,
        state,
        reused: line.reused,
        finished_at: line.finished_at,
        error_kind,
        error_message,
        error_json,
        level: line.level,
        point_key: line.point_key,
        result,
    })
}

/// Read, check and import one file into `store`.
pub async fn import_file(
    store: &crate::storage::DynStore,
    path: &std::path::Path,
) -> Result<(SweepFile, ImportReport), TransferError> {
    let at = |e: &dyn std::fmt::Display| TransferError(format!("{}: {e}", path.display()));
    let bytes = std::fs::read(path).map_err(|e| at(&e))?;
    let file = parse(&decode(&bytes).map_err(|e| at(&e))?).map_err(|e| at(&e))?;
    let report = store.import_sweep(&file.sweep, &file.runs, crate::storage::now_millis()).await.map_err(|e| at(&e))?;
    Ok((file, report))
}

/// The files to import for `path`: the file itself, or a directory's `*.jsonl` and
/// `*.jsonl.gz` files in name order.
pub fn files_in(path: &std::path::Path) -> std::io::Result<Vec<std::path::PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files: Vec<_> = std::fs::read_dir(path)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            p.is_file() && (name.ends_with(".jsonl") || name.ends_with(".jsonl.gz"))
        })
        .collect();
    files.sort();
    Ok(files)
}
