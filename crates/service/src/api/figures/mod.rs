//! `/api/v1/sweeps/{id}/outcomes.svg` and `.png`: the outcome map as a paper-ready figure
//! (axis labels with units, legend, title) in the dashboard's colours. The figure draws
//! exactly what `/api/v1/sweeps/{id}/outcomes` returns for the same query (both are drawn
//! from [`outcomes::outcome_map`]), so the two can never disagree about which points are
//! shown or how they are classed. `mark=X,Y` rings reference points on the map.

use accrete_output::outcome_map::{self, MapAxis, MapCell, OutcomeMapFigure, PointState};
use accrete_runner::axes::axis_label;
use axum::extract::{Path, RawQuery, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
mod query;

pub use query::{parse_figure_query, FigureColour, FigureQuery};
use query::{size_param, DEFAULT_HEIGHT, DEFAULT_WIDTH, MAX_SIZE};

use super::outcomes::{self, OutcomeMap};
use super::refined::Refined;
use super::schemas::BinaryFile;
use super::{parse_id, views, AppState};
use crate::error::{ApiError, ApiResult, ErrorBody};
use crate::plan::refinement::{RefineSpec, Scale};
use crate::plan::Axis;
use crate::storage::RunState;

#[derive(Clone, Copy)]
enum Format {
    Svg,
    Png,
}

/// What the SVG and PNG figures show, for the OpenAPI document.
const FIGURE_DESCRIPTION: &str = "A paper-ready figure of the same slice as `/outcomes` (same `x`, `y` and \
    `AXIS=VALUE` parameters; `x` and `y` default to the sweep's first two axes): one cell per grid point coloured \
    by outcome class with the dashboard's colour-blind-safe (Okabe–Ito) palette, failed points crossed, unsettled \
    points ringed, not yet computed points grey; axis labels with units, legend and title. `colour` colours by Q \
    (log scale), remnant density or M₁/M instead, on the viridis map with a colour bar, as the dashboard's \
    \"colour by\" does. Type, margins, tick labels and legend scale with the size, from 320 × 240 (below a paper \
    column, 85 mm at 100 dpi) up: titles wrap or shrink, tick labels thin out, and the legend goes right of the map \
    or below it. `mark=X,Y` (repeatable) rings reference points at their axis values, with a legend entry \
    `mark_label`.";

/// The outcome map as a SVG figure
#[utoipa::path(
    get,
    path = "/api/v1/sweeps/{id}/outcomes.svg",
    operation_id = "getSweepsIdOutcomesSvg",
    description = FIGURE_DESCRIPTION,
    params(("id" = i64, Path, minimum = 1), FigureQuery),
    responses(
        (status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such sweep", body = ErrorBody),
        (status = 422, description = "A query parameter is not valid; `field` names it", body = ErrorBody),
    )
)]
pub async fn svg(state: State<AppState>, id: Path<String>, q: RawQuery) -> ApiResult<Response> {
    figure(state, id, q, Format::Svg).await
}

/// The outcome map as a PNG figure
#[utoipa::path(
    get,
    path = "/api/v1/sweeps/{id}/outcomes.png",
    operation_id = "getSweepsIdOutcomesPng",
    description = FIGURE_DESCRIPTION,
    params(("id" = i64, Path, minimum = 1), FigureQuery),
    responses(
        (status = 200, description = "The figure", content_type = "image/png", body = inline(BinaryFile)),
        (status = 404, description = "No such sweep", body = ErrorBody),
        (status = 422, description = "A query parameter is not valid; `field` names it", body = ErrorBody),
    )
)]
pub async fn png(state: State<AppState>, id: Path<String>, q: RawQuery) -> ApiResult<Response> {
    figure(state, id, q, Format::Png).await
}

async fn figure(
    State(state): State<AppState>,
    Path(raw_id): Path<String>,
    RawQuery(raw): RawQuery,
    format: Format,
) -> ApiResult<Response> {
    let q = parse_figure_query(raw.as_deref().unwrap_or_default())?;
    let id = parse_id(&raw_id, "sweep")?;
    let width = size_param(q.width, "width", DEFAULT_WIDTH, MAX_SIZE, outcome_map::MIN_WIDTH)?;
    let height = size_param(q.height, "height", DEFAULT_HEIGHT, MAX_SIZE, outcome_map::MIN_HEIGHT)?;
    let mut map_query = q.map;
    if map_query.format.is_some() {
        return Err(ApiError::invalid("format", "is given by the path (.svg or .png)"));
    }
    let sweep =
        state.store.get_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    let axes = views::axes(&sweep);
    if map_query.x.is_none() {
        if map_query.y.is_some() {
            return Err(ApiError::invalid("y", "needs `x` as well"));
        }
        map_query.x = axes.first().map(|a| a.name.clone());
        map_query.y = axes.get(1).filter(|a| !map_query.fixed.contains_key(&a.name)).map(|a| a.name.clone());
    }
    let map = outcomes::outcome_map(&state, id, &map_query).await?;
    let refined = Refined::of(&sweep, &axes)?;
    let mut fig = build(&map, &sweep.name, id, (width, height), q.colour, refined.as_ref().map(|r| &r.spec))?;
    fig.marks = place_marks(&fig, &q.marks)?;
    fig.mark_label = q.mark_label.unwrap_or_else(|| outcome_map::DEFAULT_MARK_LABEL.to_string());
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

/// The marks on the figure's axes: one number per axis, each within its axis's values.
fn place_marks(fig: &OutcomeMapFigure, marks: &[Vec<f64>]) -> ApiResult<Vec<[f64; 2]>> {
    let axes: Vec<(&str, &MapAxis)> = std::iter::once(("x", &fig.x)).chain(fig.y.as_ref().map(|y| ("y", y))).collect();
    let names: Vec<&str> = axes.iter().map(|(_, a)| a.label.as_str()).collect();
    marks
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let text = m.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",");
            let bad = |why: String| ApiError::invalid("mark", format!("mark {} (`{text}`): {why}", k + 1));
            if m.len() != axes.len() {
                return Err(bad(match axes.len() {
                    1 => format!("the map has one axis ({}): give `mark=X`", names[0]),
                    _ => format!("the map has two axes: give `mark=X,Y` (x: {}; y: {})", names[0], names[1]),
                }));
            }
            for ((which, axis), v) in axes.iter().zip(m) {
                if axis.position(*v).is_none() {
                    let (lo, hi) = axis.range();
                    return Err(bad(format!("{v} is outside the {which} axis's range, {lo} to {hi} ({})", axis.label)));
                }
            }
            Ok([m[0], m.get(1).copied().unwrap_or(0.0)])
        })
        .collect()
}

/// A refined axis (drawn at the map's deepest level) labels the values of its initial grid
/// and is bisected in its refinement's scale; another axis is taken as logarithmic when its
/// values are positive and more evenly spaced in the logarithm than in the value (two
/// values: when they are a decade or more apart).
fn map_axis(axis: &Axis, map: &OutcomeMap, refine: Option<&RefineSpec>) -> MapAxis {
    let tick_stride = match &map.refine {
        Some(r) if r.axes.contains(&axis.name) => 1 << r.level,
        _ => 0,
    };
    let refined = refine.and_then(|r| r.axes.iter().position(|a| *a == axis.name).map(|k| r.scale[k]));
    let log = match refined {
        Some(scale) => scale == Scale::Log,
        None => looks_logarithmic(&axis.values),
    };
    MapAxis { label: axis_label(&axis.name), values: axis.values.clone(), tick_stride, log }
}

/// Whether values read as log-spaced: all positive and their steps more even in the
/// logarithm than in the value (the ratio of the largest to the smallest step); two values
/// when they are a decade apart or more.
fn looks_logarithmic(values: &[f64]) -> bool {
    if values.len() < 2 || values.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
        return false;
    }
    let (lo, hi) = values.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if values.len() == 2 {
        return hi / lo >= 10.0;
    }
    let unevenness = |f: fn(f64) -> f64| {
        let steps: Vec<f64> = values.windows(2).map(|w| (f(w[1]) - f(w[0])).abs()).collect();
        let (min, max) = steps.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
        if min > 0.0 {
            max / min
        } else {
            f64::INFINITY
        }
    };
    unevenness(f64::ln) < unevenness(|v| v)
}

fn build(
    map: &OutcomeMap,
    sweep_name: &str,
    id: i64,
    (width, height): (u32, u32),
    colour: FigureColour,
    refine: Option<&RefineSpec>,
) -> ApiResult<OutcomeMapFigure> {
    let corrupt =
        |what: &str| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("outcome map: {what}"));
    let x = map.x.as_ref().map(|a| map_axis(a, map, refine)).ok_or_else(|| corrupt("no x axis"))?;
    let y = map.y.as_ref().map(|a| map_axis(a, map, refine));
    let level = map.refine.as_ref().map_or(0, |r| r.level as i64);
    // Only a refined axis has coarser cells: along another a point keeps one value's width.
    let refined = |a: &Option<Axis>| match (a, &map.refine) {
        (Some(a), Some(r)) => r.axes.contains(&a.name),
        _ => false,
    };
    let (x_refined, y_refined) = (refined(&map.x), refined(&map.y));
    let mut cells = Vec::new();
    for c in &map.cells {
        let ix = c.ix.ok_or_else(|| corrupt("cell without ix"))?;
        let iy = if y.is_some() { c.iy.ok_or_else(|| corrupt("cell without iy"))? } else { 0 };
        let state = match (c.state, &c.class) {
            (RunState::Succeeded, Some(class)) => PointState::Done {
                class: class.clone(),
                // Absent on results from before the classifier reported it: take as settled.
                settled: c.settled.unwrap_or(true),
            },
            (RunState::Failed, _) => PointState::Failed,
            _ => PointState::Pending,
        };
        // A point of a coarser level than the map's stands for the cell around it.
        let k = 1u32 << (level - c.level).clamp(0, 16);
        let span = [if x_refined { k } else { 1 }, if y_refined { k } else { 1 }];
        cells.push(MapCell { ix, iy, state, span, value: colour.value(c) });
    }
    let done = cells.iter().filter(|c| matches!(c.state, PointState::Done { .. })).count();
    let mut parts: Vec<String> =
        map.fixed.iter().map(|(k, v)| format!("{k} = {}", outcome_map::format_value(*v))).collect();
    parts.push(format!("{done} of {} points computed", cells.len()));
    Ok(OutcomeMapFigure {
        title: format!("Collision outcomes: {sweep_name} (sweep {id})"),
        subtitle: parts.join("   ·   "),
        x,
        y,
        cells,
        boundaries: map
            .boundaries
            .iter()
            .map(|b| [(b.index_from[0] + 0.5, b.index_from[1] + 0.5), (b.index_to[0] + 0.5, b.index_to[1] + 0.5)])
            .collect(),
        width,
        height,
        colouring: colour.colouring(),
        marks: Vec::new(),
        mark_label: outcome_map::DEFAULT_MARK_LABEL.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use accrete_output::outcome_map::Colouring;

    fn axis(values: &[f64], log: bool) -> MapAxis {
        MapAxis { label: "compressive strength Σ₀ [Pa]".into(), values: values.to_vec(), tick_stride: 0, log }
    }

    #[test]
    fn marks_must_lie_on_the_maps_axes() {
        let mut fig = OutcomeMapFigure {
            title: String::new(),
            subtitle: String::new(),
            x: axis(&[600.0, 6000.0, 60000.0], true),
            y: Some(MapAxis { label: "tensile strength T₀ [Pa]".into(), ..axis(&[600.0, 6000.0], true) }),
            cells: Vec::new(),
            boundaries: Vec::new(),
            width: 1100,
            height: 760,
            colouring: Colouring::Class,
            marks: Vec::new(),
            mark_label: String::new(),
        };
        let placed = place_marks(&fig, &[vec![600.0, 6000.0], vec![1897.0, 600.0]]).unwrap();
        assert_eq!(placed, [[600.0, 6000.0], [1897.0, 600.0]]);
        let e = place_marks(&fig, &[vec![600.0, 6000.0], vec![60000.0, 60000.0]]).unwrap_err();
        assert_eq!((e.status.as_u16(), e.field.as_deref()), (422, Some("mark")));
        assert!(
            e.message.contains("mark 2 (`60000,60000`): 60000 is outside the y axis's range, 600 to 6000"),
            "{}",
            e.message
        );
        let e = place_marks(&fig, &[vec![100.0, 600.0]]).unwrap_err();
        assert!(e.message.contains("outside the x axis's range, 600 to 60000"), "{}", e.message);
        let e = place_marks(&fig, &[vec![600.0]]).unwrap_err();
        assert!(e.message.contains("give `mark=X,Y`"), "{}", e.message);
        fig.y = None;
        assert_eq!(place_marks(&fig, &[vec![6000.0]]).unwrap(), [[6000.0, 0.0]]);
        let e = place_marks(&fig, &[vec![6000.0, 1.0]]).unwrap_err();
        assert!(e.message.contains("one axis") && e.message.contains("`mark=X`"), "{}", e.message);
    }

    #[test]
    fn axes_know_their_scale() {
        assert!(looks_logarithmic(&[200.0, 600.0, 2000.0, 6000.0, 20000.0, 60000.0, 200000.0]));
        assert!(looks_logarithmic(&[0.1, 0.2, 0.5, 1.0, 2.0, 5.0]));
        assert!(looks_logarithmic(&[600.0, 6000.0]), "a decade apart");
        assert!(!looks_logarithmic(&[10.0, 20.0]));
        assert!(!looks_logarithmic(&[0.0, 0.4, 0.8, 1.2]), "zero has no logarithm");
        assert!(!looks_logarithmic(&[1.0, 2.0, 3.0, 4.0]));
        assert!(!looks_logarithmic(&[5.0]));
        // A refined axis takes its refinement's scale.
        let spec = RefineSpec {
            axes: vec!["b".into(), "v".into()],
            budget: 1,
            max_depth: 1,
            scale: vec![Scale::Linear, Scale::Log],
        };
        let map = OutcomeMap {
            sweep_id: 1,
            axes: Vec::new(),
            x: None,
            y: None,
            fixed: Default::default(),
            cells: Vec::new(),
            refine: None,
            boundaries: Vec::new(),
        };
        let v = Axis { name: "v".into(), values: vec![10.0, 20.0] };
        let b = Axis { name: "b".into(), values: vec![0.1, 1.0, 10.0] };
        assert!(map_axis(&v, &map, Some(&spec)).log && !map_axis(&v, &map, None).log);
        assert!(!map_axis(&b, &map, Some(&spec)).log && map_axis(&b, &map, None).log);
    }

    /// On a map over a refined axis and one that is not, a coarser point's cell is wider
    /// along the refined axis only: along the other each value keeps its own row.
    #[test]
    fn coarser_cells_span_the_refined_axes_only() {
        use crate::api::refined::RefineView;
        let cell = |ix: usize, iy: usize, level: i64| outcomes::MapCellView {
            run_id: 1,
            point_index: 0,
            params: Default::default(),
            ix: Some(ix),
            iy: Some(iy),
            state: RunState::Succeeded,
            class: Some("sticking".into()),
            sub_label: None,
            settled: Some(true),
            q: None,
            fragment_count: None,
            largest_remnant_mass_fraction: None,
            largest_remnant_density: None,
            level,
        };
        let axis = |name: &str, n: usize| Axis { name: name.into(), values: (1..=n).map(|k| k as f64).collect() };
        let mut map = OutcomeMap {
            sweep_id: 1,
            axes: Vec::new(),
            x: Some(axis("sigma0", 5)),
            y: Some(axis("b", 3)),
            fixed: Default::default(),
            cells: vec![cell(0, 0, 0), cell(1, 0, 1), cell(2, 1, 0)],
            refine: Some(RefineView {
                axes: vec!["sigma0".into(), "t0".into()],
                budget: 1,
                max_depth: 2,
                added: 1,
                finished: true,
                level: 1,
            }),
            boundaries: Vec::new(),
        };
        let spans = |map: &OutcomeMap| -> Vec<[u32; 2]> {
            build(map, "s", 1, (1100, 760), FigureColour::Class, None).unwrap().cells.iter().map(|c| c.span).collect()
        };
        assert_eq!(spans(&map), [[2, 1], [1, 1], [2, 1]]);
        map.y = Some(axis("t0", 5));
        assert_eq!(spans(&map), [[2, 2], [1, 1], [2, 2]], "both axes refined");
        (map.x, map.y) = (Some(axis("b", 3)), Some(axis("sigma0", 5)));
        assert_eq!(spans(&map), [[1, 2], [1, 1], [1, 2]]);
    }
}
