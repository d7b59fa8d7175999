//! `/api/v1/sweeps/{id}/outcomes.svg` and `.png`: the outcome map as a paper-ready figure
//! (axis labels with units, legend, title) in the dashboard's colours. The figure draws
//! exactly what `/api/v1/sweeps/{id}/outcomes` returns for the same query — the handler is
//! called and its JSON read — so the two can never disagree about which points are shown
//! or how they are classed.

use std::collections::HashMap;

use accrete_output::outcome_map::{self, MapAxis, MapCell, OutcomeMapFigure, PointState};
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use serde_json::Value;

use super::{outcomes, parse_id, views, AppState};
use crate::error::{ApiError, ApiResult};

/// Short axis names and the scenario paths they stand for, with labels and units.
const AXIS_LABELS: &[(&str, &str, &str)] = &[
    ("v", "setup.relative_speed", "impact speed v [m/s]"),
    ("b", "setup.impact_parameter", "impact parameter b [m]"),
    ("sigma0", "material.compressive_strength", "compressive strength Σ₀ [Pa]"),
    ("t0", "material.tensile_strength", "tensile strength T₀ [Pa]"),
    ("particles", "resolution.particles", "particles in the larger body"),
    ("t_end", "t_end", "simulated time after contact t_end [s]"),
];

/// The label of an axis with its unit; other scenario paths are shown as they are.
pub(super) fn axis_label(name: &str) -> String {
    AXIS_LABELS
        .iter()
        .find(|(short, path, _)| *short == name || *path == name)
        .map_or_else(|| name.to_string(), |(_, _, label)| label.to_string())
}

/// `(short name, label)` of every known axis, for the dashboard.
pub(super) fn axis_labels() -> impl Iterator<Item = (&'static str, &'static str)> {
    AXIS_LABELS.iter().map(|(short, _, label)| (*short, *label))
}

#[derive(Clone, Copy)]
enum Format {
    Svg,
    Png,
}

pub async fn svg(state: State<AppState>, id: Path<String>, q: Query<HashMap<String, String>>) -> ApiResult<Response> {
    figure(state, id, q, Format::Svg).await
}

pub async fn png(state: State<AppState>, id: Path<String>, q: Query<HashMap<String, String>>) -> ApiResult<Response> {
    figure(state, id, q, Format::Png).await
}

fn size_param(q: &mut HashMap<String, String>, name: &str, default: u32, max: u32, min: u32) -> ApiResult<u32> {
    match q.remove(name) {
        None => Ok(default),
        Some(raw) => raw
            .parse::<u32>()
            .ok()
            .filter(|n| (min..=max).contains(n))
            .ok_or_else(|| ApiError::invalid(name, format!("must be an integer from {min} to {max} (pixels)"))),
    }
}

async fn figure(
    State(state): State<AppState>,
    Path(raw_id): Path<String>,
    Query(mut q): Query<HashMap<String, String>>,
    format: Format,
) -> ApiResult<Response> {
    let id = parse_id(&raw_id, "sweep")?;
    let width = size_param(&mut q, "width", 1100, 4000, 400)?;
    let height = size_param(&mut q, "height", 760, 4000, 300)?;
    if q.contains_key("format") {
        return Err(ApiError::invalid("format", "is given by the path (.svg or .png)"));
    }
    let sweep =
        state.store.get_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    let axes = views::axes(&sweep);
    // A figure is always a map: x and y default to the sweep's first two axes.
    if !q.contains_key("x") {
        if q.contains_key("y") {
            return Err(ApiError::invalid("y", "needs `x` as well"));
        }
        if let Some(first) = axes.first() {
            q.insert("x".into(), first.name.clone());
        }
        if let Some(second) = axes.get(1).filter(|a| !q.contains_key(&a.name)) {
            q.insert("y".into(), second.name.clone());
        }
    }
    q.insert("format".into(), "json".into());
    let map = outcome_map_json(state.clone(), raw_id, q).await?;
    let fig = build(&map, &sweep.name, id, width, height)?;
    let rendered = tokio::task::spawn_blocking(move || match format {
        Format::Svg => outcome_map::render_outcome_map_svg(&fig).map(String::into_bytes),
        Format::Png => outcome_map::render_outcome_map_png(&fig),
    })
    .await
    .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("drawing failed: {e}")))?
    .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("drawing failed: {e}")))?;
    let content_type = match format {
        Format::Svg => "image/svg+xml",
        Format::Png => "image/png",
    };
    Ok(([(header::CONTENT_TYPE, content_type), (header::CACHE_CONTROL, "no-cache")], rendered).into_response())
}

/// The outcome map as `GET /api/v1/sweeps/{id}/outcomes` serves it (errors included).
async fn outcome_map_json(state: AppState, raw_id: String, q: HashMap<String, String>) -> ApiResult<Value> {
    let response = outcomes::get(State(state), Path(raw_id), Query(q), HeaderMap::new()).await?;
    let bytes = axum::body::to_bytes(response.into_body(), usize::MAX)
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string()))?;
    serde_json::from_slice(&bytes)
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string()))
}

fn map_axis(axis: &Value) -> Option<MapAxis> {
    let name = axis.get("name")?.as_str()?;
    let values = axis.get("values")?.as_array()?.iter().filter_map(Value::as_f64).collect();
    Some(MapAxis { label: axis_label(name), values })
}

fn build(map: &Value, sweep_name: &str, id: i64, width: u32, height: u32) -> ApiResult<OutcomeMapFigure> {
    let corrupt =
        |what: &str| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("outcome map: {what}"));
    let x = map_axis(&map["x"]).ok_or_else(|| corrupt("no x axis"))?;
    let y = map_axis(&map["y"]);
    let mut cells = Vec::new();
    let list = map["cells"].as_array().ok_or_else(|| corrupt("no cells"))?;
    for c in list {
        let ix = c["ix"].as_u64().ok_or_else(|| corrupt("cell without ix"))? as usize;
        let iy = if y.is_some() { c["iy"].as_u64().ok_or_else(|| corrupt("cell without iy"))? as usize } else { 0 };
        let state = match (c["state"].as_str(), c["class"].as_str()) {
            (Some("succeeded"), Some(class)) => PointState::Done {
                class: class.to_string(),
                // Absent on results from before the classifier reported it: take as settled.
                settled: c["settled"].as_bool().unwrap_or(true),
            },
            (Some("failed"), _) => PointState::Failed,
            _ => PointState::Pending,
        };
        cells.push(MapCell { ix, iy, state });
    }
    let done = cells.iter().filter(|c| matches!(c.state, PointState::Done { .. })).count();
    let mut parts: Vec<String> = map["fixed"]
        .as_object()
        .map(|f| {
            f.iter()
                .map(|(k, v)| format!("{k} = {}", v.as_f64().map(outcome_map::format_value).unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    parts.push(format!("{done} of {} points computed", cells.len()));
    Ok(OutcomeMapFigure {
        title: format!("Collision outcomes: {sweep_name} (sweep {id})"),
        subtitle: parts.join("   ·   "),
        x,
        y,
        cells,
        width,
        height,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_carry_units() {
        assert_eq!(axis_label("v"), "impact speed v [m/s]");
        assert_eq!(axis_label("setup.impact_parameter"), "impact parameter b [m]");
        assert_eq!(axis_label("numerics.cfl"), "numerics.cfl");
    }
}
