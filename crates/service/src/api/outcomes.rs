//! `/api/v1/sweeps/{id}/outcomes`: the outcome map. `x` and `y` pick the map's axes; every
//! other axis is fixed, by `?AXIS=VALUE` or to its first value. Without `x` the whole grid
//! is returned. JSON by default, CSV with `Accept: text/csv` or `?format=csv`.

use std::collections::BTreeMap;

use axum::extract::{Path, State};
use axum::http::{header, HeaderMap};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::openapi::path::{Parameter, ParameterIn};
use utoipa::openapi::schema::Type;
use utoipa::{IntoParams, PartialSchema, ToSchema};

use super::query::ApiQuery;
use super::refined::{BoundaryView, RefineView, Refined};
use super::schemas::{fixed_axes_param, query_param, typed};
use super::{parse_id, views, AppState};
use crate::error::{ApiError, ApiResult, ErrorBody};
use crate::plan::Axis;
use crate::storage::{OutcomeCell, RunState};

/// The query of an outcome map. Every parameter other than `x`, `y` and `format` fixes an
/// axis: `?AXIS=VALUE`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct OutcomeQuery {
    pub x: Option<String>,
    pub y: Option<String>,
    pub format: Option<MapFormat>,
    #[serde(flatten)]
    pub fixed: BTreeMap<String, String>,
}

/// The query's parameters in the OpenAPI document (a derive cannot state the flattened map
/// of the fixed axes).
impl IntoParams for OutcomeQuery {
    fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
        let axis = || typed(Type::String).min_length(Some(1));
        vec![
            query_param("x", axis(), None),
            query_param("y", axis(), None),
            query_param("format", MapFormat::schema(), None),
            fixed_axes_param(),
        ]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum MapFormat {
    Json,
    Csv,
}

/// The outcome map of a sweep: the map's axes, the fixed values of the others, and one cell
/// per grid point shown.
#[derive(Debug, Serialize, ToSchema)]
pub struct OutcomeMap {
    pub sweep_id: i64,
    pub axes: Vec<Axis>,
    /// The map axis; a refined axis lists every value of the finest level among the map's
    /// points
    #[schema(required)]
    pub x: Option<Axis>,
    /// The map axis; a refined axis lists every value of the finest level among the map's
    /// points
    #[schema(required)]
    pub y: Option<Axis>,
    /// The value of every axis that is not a map axis.
    pub fixed: BTreeMap<String, f64>,
    #[schema(inline)]
    pub cells: Vec<MapCellView>,
    /// The sweep's refinement; `null` for a sweep without.
    #[schema(required)]
    pub refine: Option<RefineView>,
    /// Segments between classes on a map over two refined axes (empty otherwise)
    pub boundaries: Vec<BoundaryView>,
}

/// One grid point of the map; `ix`/`iy` index the x and y axes' values.
#[derive(Debug, Serialize, ToSchema)]
pub struct MapCellView {
    pub run_id: i64,
    pub point_index: i64,
    pub params: BTreeMap<String, f64>,
    #[schema(required)]
    pub ix: Option<usize>,
    #[schema(required)]
    pub iy: Option<usize>,
    pub state: RunState,
    #[schema(required)]
    pub class: Option<String>,
    /// Finer label (e.g. perfect_sticking, at_rest_without_sticking, still_approaching,
    /// separating, mass_transfer)
    #[schema(required)]
    pub sub_label: Option<String>,
    /// Whether the outcome had stopped changing at t_end; false marks a provisional class,
    /// null a result stored before settledness was assessed
    #[schema(required)]
    pub settled: Option<bool>,
    #[schema(required)]
    pub q: Option<f64>,
    #[schema(required)]
    pub fragment_count: Option<i64>,
    #[schema(required)]
    pub largest_remnant_mass_fraction: Option<f64>,
    #[schema(required)]
    pub largest_remnant_density: Option<f64>,
    /// Refinement level: 0 for the initial grid
    #[schema(minimum = 0)]
    pub level: i64,
}

/// The slice requested: map axes and fixed values (index into each axis's values).
struct Slice {
    x: Option<usize>,
    y: Option<usize>,
    fixed: Vec<Option<usize>>,
}

/// Outcome map
///
/// One cell per grid point with its axis values, class, Q, fragment count, largest-remnant
/// mass fraction and density. `x` and `y` pick the map axes; every other axis is fixed by
/// `?AXIS=VALUE` (default: its first value). Without `x`, the whole grid. CSV with
/// `Accept: text/csv` or `format=csv`.
#[utoipa::path(
    get,
    path = "/api/v1/sweeps/{id}/outcomes",
    operation_id = "getSweepOutcomes",
    params(("id" = i64, Path, minimum = 1), OutcomeQuery),
    responses(
        (status = 200, description = "The map", content(
            (OutcomeMap = "application/json"),
            (String = "text/csv"),
        )),
        (status = 404, description = "No such resource", body = ErrorBody),
        (status = 422, description = "Unknown axis or value", body = ErrorBody),
    )
)]
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<OutcomeQuery>,
    headers: HeaderMap,
) -> ApiResult<Response> {
    let id = parse_id(&id, "sweep")?;
    let csv = wants_csv(q.format, &headers);
    let map = outcome_map(&state, id, &q).await?;
    if csv {
        return Ok(([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], to_csv(&map)).into_response());
    }
    Ok(Json(map).into_response())
}

/// The map of sweep `id` for the query (its format aside).
pub(super) async fn outcome_map(state: &AppState, id: i64, q: &OutcomeQuery) -> ApiResult<OutcomeMap> {
    let sweep =
        state.store.get_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    let axes = views::axes(&sweep);
    let slice = slice(&axes, q)?;
    let refined = Refined::of(&sweep, &axes)?;
    let mut kept = Vec::new();
    for cell in state.store.outcome_cells(id).await? {
        let values = cell_values(&cell, &axes)?;
        let index: Vec<Option<usize>> = axes.iter().zip(&values).map(|(a, v)| value_index(a, *v)).collect();
        if slice.fixed.iter().zip(&index).all(|(f, i)| f.is_none() || f == i) {
            kept.push((cell, values, index));
        }
    }
    // Refined map axes are drawn at the deepest level among the map's points.
    let level = kept.iter().map(|(c, ..)| c.level).max().unwrap_or(0) as u32;
    let on_lattice = |k: Option<usize>| k.and_then(|k| refined.as_ref().and_then(|r| r.rank(k)).map(|r| (k, r)));
    let map_axis = |k: Option<usize>| match (k, &refined, on_lattice(k)) {
        (_, Some(r), Some((k, rank))) => Some(r.axis(rank, &axes[k].name, level)),
        (Some(k), ..) => Some(axes[k].clone()),
        _ => None,
    };
    let mut cells = Vec::new();
    let mut points = Vec::new();
    for (cell, values, index) in &kept {
        let id = refined.as_ref().map(|r| r.id(cell)).transpose()?;
        let map_index = |k: Option<usize>| match (on_lattice(k), &refined, &id) {
            (Some((_, rank)), Some(r), Some(id)) => Some(r.index(id.coord[rank], level)),
            _ => k.and_then(|k| index[k]),
        };
        cells.push(MapCellView {
            run_id: cell.run_id,
            point_index: cell.point_index,
            params: axes.iter().zip(values).map(|(a, v)| (a.name.clone(), *v)).collect(),
            ix: map_index(slice.x),
            iy: map_index(slice.y),
            state: cell.state,
            class: cell.class.clone(),
            sub_label: cell.sub_label.clone(),
            settled: cell.settled,
            q: cell.q,
            fragment_count: cell.fragment_count,
            largest_remnant_mass_fraction: cell.largest_remnant_mass_fraction,
            largest_remnant_density: cell.largest_remnant_density,
            level: cell.level,
        });
        if let Some(id) = id {
            points.push((id, cell));
        }
    }
    let boundaries = match (&refined, on_lattice(slice.x), on_lattice(slice.y)) {
        (Some(r), Some((_, rx)), Some((_, ry))) => r.boundaries(rx, ry, &points, level),
        _ => Vec::new(),
    };
    let fixed = axes.iter().zip(&slice.fixed).filter_map(|(a, f)| f.map(|i| (a.name.clone(), a.values[i]))).collect();
    Ok(OutcomeMap {
        sweep_id: id,
        x: map_axis(slice.x),
        y: map_axis(slice.y),
        refine: refined.as_ref().map(|r| r.view(&sweep, level)),
        axes,
        fixed,
        cells,
        boundaries,
    })
}

/// One line per cell: the axis values, then the run's state and result columns.
fn to_csv(map: &OutcomeMap) -> String {
    let mut out = String::new();
    let names: Vec<&str> = map.axes.iter().map(|a| a.name.as_str()).collect();
    out.push_str(&names.join(","));
    out.push_str(",run_id,state,class,sub_label,settled,q,fragment_count,largest_remnant_mass_fraction,largest_remnant_density,level\n");
    for cell in &map.cells {
        let mut fields: Vec<String> = map.axes.iter().map(|a| cell.params[&a.name].to_string()).collect();
        fields.push(cell.run_id.to_string());
        fields.push(cell.state.as_str().to_string());
        fields.push(cell.class.clone().unwrap_or_default());
        fields.push(cell.sub_label.clone().unwrap_or_default());
        fields.push(cell.settled.map(|b| b.to_string()).unwrap_or_default());
        fields.push(opt(cell.q));
        fields.push(cell.fragment_count.map(|n| n.to_string()).unwrap_or_default());
        fields.push(opt(cell.largest_remnant_mass_fraction));
        fields.push(opt(cell.largest_remnant_density));
        fields.push(cell.level.to_string());
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

fn opt(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite()).map(|v| v.to_string()).unwrap_or_default()
}

/// CSV when asked for by `?format=csv`, or by `Accept: text/csv` without a format.
fn wants_csv(format: Option<MapFormat>, headers: &HeaderMap) -> bool {
    match format {
        Some(f) => f == MapFormat::Csv,
        None => headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|a| a.split(',').any(|t| t.trim().starts_with("text/csv"))),
    }
}

fn slice(axes: &[Axis], q: &OutcomeQuery) -> ApiResult<Slice> {
    let pick = |param: &str, value: &Option<String>| -> ApiResult<Option<usize>> {
        match value {
            None => Ok(None),
            Some(name) => axes.iter().position(|a| &a.name == name).map(Some).ok_or_else(|| {
                let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
                ApiError::invalid(param, format!("`{name}` is not an axis of this sweep (axes: {})", names.join(", ")))
            }),
        }
    };
    let x = pick("x", &q.x)?;
    let y = pick("y", &q.y)?;
    if y.is_some() && x.is_none() {
        return Err(ApiError::invalid("y", "needs `x` as well"));
    }
    if x.is_some() && x == y {
        return Err(ApiError::invalid("y", "must differ from `x`"));
    }
    for key in q.fixed.keys() {
        if !axes.iter().any(|a| &a.name == key) {
            return Err(ApiError::invalid(key.clone(), "is neither x, y, format nor an axis of this sweep"));
        }
    }
    let mut fixed = Vec::with_capacity(axes.len());
    for (k, axis) in axes.iter().enumerate() {
        if Some(k) == x || Some(k) == y {
            if q.fixed.contains_key(&axis.name) {
                return Err(ApiError::invalid(axis.name.clone(), "is a map axis and cannot also be fixed"));
            }
            fixed.push(None);
            continue;
        }
        fixed.push(match q.fixed.get(&axis.name) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::query::parse;

    #[test]
    fn fixed_axes_are_the_other_parameters() {
        let q: OutcomeQuery = parse("x=v&y=b&format=csv&sigma0=1000").unwrap();
        assert_eq!((q.x.as_deref(), q.y.as_deref(), q.format), (Some("v"), Some("b"), Some(MapFormat::Csv)));
        assert_eq!(q.fixed.into_iter().collect::<Vec<_>>(), [("sigma0".to_string(), "1000".to_string())]);
        let e = parse::<OutcomeQuery>("x=v&format=xml").unwrap_err();
        assert_eq!((e.status.as_u16(), e.field.as_deref()), (422, Some("format")), "{}", e.message);
    }
}
