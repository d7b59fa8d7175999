//! `/api/v1/sweeps/{id}/outcomes`: the outcome map. `x` and `y` pick the map's axes; every
//! other axis is fixed, by `?AXIS=VALUE` or to its first value. Without `x` the whole grid
//! is returned. JSON by default, CSV with `Accept: text/csv` or `?format=csv`.

use std::collections::HashMap;

use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Map, Value};

use super::{parse_id, views, AppState};
use crate::error::{ApiError, ApiResult};
use crate::spec::Axis;
use crate::storage::OutcomeCell;

const RESERVED: &[&str] = &["x", "y", "format"];

/// The slice requested: map axes and fixed values (index into each axis's values).
struct Slice {
    x: Option<usize>,
    y: Option<usize>,
    fixed: Vec<Option<usize>>,
}

pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
) -> ApiResult<Response> {
    let id = parse_id(&id, "sweep")?;
    let csv = wants_csv(&q, &headers)?;
    let sweep =
        state.store.get_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    let axes = views::axes(&sweep);
    let slice = slice(&axes, &q)?;
    let cells = state.store.outcome_cells(id).await?;
    let mut selected = Vec::new();
    for cell in &cells {
        let values = cell_values(cell, &axes)?;
        let index: Vec<Option<usize>> = axes.iter().zip(&values).map(|(a, v)| value_index(a, *v)).collect();
        let keep = slice.fixed.iter().zip(&index).all(|(f, i)| f.is_none() || f == i);
        if keep {
            selected.push((cell, values, index));
        }
    }
    if csv {
        let mut out = String::new();
        let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        out.push_str(&names.join(","));
        out.push_str(
            ",run_id,state,class,sub_label,settled,q,fragment_count,largest_remnant_mass_fraction,largest_remnant_density\n",
        );
        for (cell, values, _) in &selected {
            let mut fields: Vec<String> = values.iter().map(|v| v.to_string()).collect();
            fields.push(cell.run_id.to_string());
            fields.push(cell.state.as_str().to_string());
            fields.push(cell.class.clone().unwrap_or_default());
            fields.push(cell.sub_label.clone().unwrap_or_default());
            fields.push(cell.settled.map(|b| b.to_string()).unwrap_or_default());
            fields.push(opt(cell.q));
            fields.push(cell.fragment_count.map(|n| n.to_string()).unwrap_or_default());
            fields.push(opt(cell.largest_remnant_mass_fraction));
            fields.push(opt(cell.largest_remnant_density));
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        return Ok(([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], out).into_response());
    }
    let json_cells: Vec<Value> = selected
        .iter()
        .map(|(cell, values, index)| {
            let params: Map<String, Value> = axes.iter().zip(values).map(|(a, v)| (a.name.clone(), json!(v))).collect();
            json!({
                "run_id": cell.run_id,
                "point_index": cell.point_index,
                "params": params,
                "ix": slice.x.and_then(|k| index[k]),
                "iy": slice.y.and_then(|k| index[k]),
                "state": cell.state,
                "class": cell.class,
                "sub_label": cell.sub_label,
                "settled": cell.settled,
                "q": cell.q,
                "fragment_count": cell.fragment_count,
                "largest_remnant_mass_fraction": cell.largest_remnant_mass_fraction,
                "largest_remnant_density": cell.largest_remnant_density,
            })
        })
        .collect();
    let axis_json = |k: Option<usize>| k.map_or(Value::Null, |k| json!(axes[k]));
    let fixed: Map<String, Value> =
        axes.iter().zip(&slice.fixed).filter_map(|(a, f)| f.map(|i| (a.name.clone(), json!(a.values[i])))).collect();
    Ok(Json(json!({
        "sweep_id": id,
        "axes": axes,
        "x": axis_json(slice.x),
        "y": axis_json(slice.y),
        "fixed": fixed,
        "cells": json_cells,
    }))
    .into_response())
}

fn opt(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite()).map(|v| v.to_string()).unwrap_or_default()
}

fn wants_csv(q: &HashMap<String, String>, headers: &HeaderMap) -> ApiResult<bool> {
    match q.get("format").map(String::as_str) {
        Some("csv") => Ok(true),
        Some("json") => Ok(false),
        Some(_) => Err(ApiError::invalid("format", "must be json or csv")),
        None => Ok(headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|a| a.split(',').any(|t| t.trim().starts_with("text/csv")))),
    }
}

fn slice(axes: &[Axis], q: &HashMap<String, String>) -> ApiResult<Slice> {
    let pick = |param: &str| -> ApiResult<Option<usize>> {
        match q.get(param) {
            None => Ok(None),
            Some(name) => axes.iter().position(|a| &a.name == name).map(Some).ok_or_else(|| {
                let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
                ApiError::invalid(param, format!("`{name}` is not an axis of this sweep (axes: {})", names.join(", ")))
            }),
        }
    };
    let x = pick("x")?;
    let y = pick("y")?;
    if y.is_some() && x.is_none() {
        return Err(ApiError::invalid("y", "needs `x` as well"));
    }
    if x.is_some() && x == y {
        return Err(ApiError::invalid("y", "must differ from `x`"));
    }
    for key in q.keys() {
        if !RESERVED.contains(&key.as_str()) && !axes.iter().any(|a| &a.name == key) {
            return Err(ApiError::invalid(key.clone(), "is neither x, y, format nor an axis of this sweep"));
        }
    }
    let mut fixed = Vec::with_capacity(axes.len());
    for (k, axis) in axes.iter().enumerate() {
        if Some(k) == x || Some(k) == y {
            if q.contains_key(&axis.name) {
                return Err(ApiError::invalid(axis.name.clone(), "is a map axis and cannot also be fixed"));
            }
            fixed.push(None);
            continue;
        }
        fixed.push(match q.get(&axis.name) {
            Some(raw) => {
                let v: f64 = raw.parse().map_err(|_| ApiError::invalid(axis.name.clone(), "must be a number"))?;
                Some(value_index(axis, v).ok_or_else(|| {
                    ApiError::invalid(
                        axis.name.clone(),
                        format!("{v} is not a value of this axis (values: {:?})", axis.values),
                    )
                })?)
            }
            // A 2-D slice needs every other axis pinned: default to its first value.
            None if x.is_some() => Some(0),
            None => None,
        });
    }
    Ok(Slice { x, y, fixed })
}

/// Index of `v` among the axis values, tolerating float formatting round trips.
fn value_index(axis: &Axis, v: f64) -> Option<usize> {
    axis.values.iter().position(|&a| a == v || (a - v).abs() <= 1e-9 * a.abs().max(v.abs()))
}

fn cell_values(cell: &OutcomeCell, axes: &[Axis]) -> ApiResult<Vec<f64>> {
    let params: Map<String, Value> = serde_json::from_str(&cell.params_json).unwrap_or_default();
    axes.iter()
        .map(|a| {
            params.get(&a.name).and_then(Value::as_f64).ok_or_else(|| {
                ApiError::new(
                    axum::http::StatusCode::INTERNAL_SERVER_ERROR,
                    "corrupt_run",
                    format!("run {} has no value for axis {}", cell.run_id, a.name),
                )
            })
        })
        .collect()
}
