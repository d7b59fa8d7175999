//! `/api/v1/sweeps/{id}/outcomes.svg` and `.png`: the outcome map as a paper-ready figure
//! (axis labels with units, legend, title) in the dashboard's colours. The figure draws
//! exactly what `/api/v1/sweeps/{id}/outcomes` returns for the same query (both are drawn
//! from [`outcomes::outcome_map`]), so the two can never disagree about which points are
//! shown or how they are classed.

use accrete_output::outcome_map::{self, ColourScale, Colouring, MapAxis, MapCell, OutcomeMapFigure, PointState};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use super::outcomes::{self, OutcomeMap, OutcomeQuery};
use super::query::{self, ApiQuery};
use super::{parse_id, views, AppState};
use crate::error::{ApiError, ApiResult};
use crate::spec::Axis;
use crate::storage::RunState;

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

pub async fn svg(state: State<AppState>, id: Path<String>, q: ApiQuery<FigureQuery>) -> ApiResult<Response> {
    figure(state, id, q, Format::Svg).await
}

pub async fn png(state: State<AppState>, id: Path<String>, q: ApiQuery<FigureQuery>) -> ApiResult<Response> {
    figure(state, id, q, Format::Png).await
}

/// The query of a figure: its size in pixels, what the cells' colours show, and the map it
/// draws (which is always a map: `x` and `y` default to the sweep's first two axes; the
/// format is given by the path).
#[derive(Debug, Deserialize)]
pub struct FigureQuery {
    /// Pixels (PNG) or user units (SVG).
    #[serde(default, deserialize_with = "query::from_text")]
    pub width: Option<u32>,
    /// See `width`.
    #[serde(default, deserialize_with = "query::from_text")]
    pub height: Option<u32>,
    /// What the cells' colours show.
    #[serde(default)]
    pub colour: FigureColour,
    /// The map drawn.
    #[serde(flatten)]
    pub map: OutcomeQuery,
}

/// `?colour=`: the dashboard's "colour by" choices, by the same names (`MEASURES` in
/// `ui/app.js`), drawn on the same scales: Q on a log scale, the remnant density linear over
/// the values shown, M₁/M linear from 0 to 1, all in viridis.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureColour {
    /// Outcome class, with the class legend (the default).
    #[default]
    Class,
    /// Q = E_kin,end / E_kin,start.
    Q,
    /// The largest remnant's density.
    Density,
    /// The largest remnant's mass fraction M₁/M.
    M1,
}

impl FigureColour {
    fn colouring(self) -> Colouring {
        let scale = |label: &str, log: bool, range: Option<(f64, f64)>| {
            Colouring::Scale(ColourScale { label: label.to_string(), log, range })
        };
        match self {
            FigureColour::Class => Colouring::Class,
            // Spaces round the slash let a narrow legend break the label there.
            FigureColour::Q => scale("Q = E_kin,end / E_kin,start", true, None),
            FigureColour::Density => scale("remnant density ρ [kg/m³]", false, None),
            FigureColour::M1 => scale("largest remnant M₁/M", false, Some((0.0, 1.0))),
        }
    }

    fn value(self, c: &outcomes::MapCellView) -> Option<f64> {
        match self {
            FigureColour::Class => None,
            FigureColour::Q => c.q,
            FigureColour::Density => c.largest_remnant_density,
            FigureColour::M1 => c.largest_remnant_mass_fraction,
        }
    }
}

fn size_param(value: Option<u32>, name: &str, default: u32, max: u32, min: u32) -> ApiResult<u32> {
    match value {
        None => Ok(default),
        Some(n) if (min..=max).contains(&n) => Ok(n),
        Some(_) => Err(ApiError::invalid(name, format!("must be an integer from {min} to {max} (pixels)"))),
    }
}

async fn figure(
    State(state): State<AppState>,
    Path(raw_id): Path<String>,
    ApiQuery(q): ApiQuery<FigureQuery>,
    format: Format,
) -> ApiResult<Response> {
    let id = parse_id(&raw_id, "sweep")?;
    let width = size_param(q.width, "width", 1100, 4000, outcome_map::MIN_WIDTH)?;
    let height = size_param(q.height, "height", 760, 4000, outcome_map::MIN_HEIGHT)?;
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
    let fig = build(&map, &sweep.name, id, (width, height), q.colour)?;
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

/// A refined axis (drawn at the map's deepest level) labels the values of its initial grid.
fn map_axis(axis: &Axis, map: &OutcomeMap) -> MapAxis {
    let tick_stride = match &map.refine {
        Some(r) if r.axes.contains(&axis.name) => 1 << r.level,
        _ => 0,
    };
    MapAxis { label: axis_label(&axis.name), values: axis.values.clone(), tick_stride }
}

fn build(
    map: &OutcomeMap,
    sweep_name: &str,
    id: i64,
    (width, height): (u32, u32),
    colour: FigureColour,
) -> ApiResult<OutcomeMapFigure> {
    let corrupt =
        |what: &str| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("outcome map: {what}"));
    let x = map.x.as_ref().map(|a| map_axis(a, map)).ok_or_else(|| corrupt("no x axis"))?;
    let y = map.y.as_ref().map(|a| map_axis(a, map));
    let level = map.refine.as_ref().map_or(0, |r| r.level as i64);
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
        let span = 1u32 << (level - c.level).clamp(0, 16);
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
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_takes_the_dashboards_names() {
        use crate::api::query::parse;
        for (name, colour) in [
            ("class", FigureColour::Class),
            ("q", FigureColour::Q),
            ("density", FigureColour::Density),
            ("m1", FigureColour::M1),
        ] {
            let q: FigureQuery = parse(&format!("colour={name}&x=v&b=0.5")).unwrap();
            assert_eq!((q.colour, q.map.x.as_deref(), q.map.fixed.len()), (colour, Some("v"), 1), "{name}");
        }
        assert_eq!(parse::<FigureQuery>("x=v").unwrap().colour, FigureColour::Class, "by class unless asked");
        let e = parse::<FigureQuery>("colour=nonsense").unwrap_err();
        assert_eq!((e.status.as_u16(), e.field.as_deref()), (422, Some("colour")), "{}", e.message);
        for name in ["class", "q", "density", "m1"] {
            assert!(e.message.contains(name), "the message lists {name}: {}", e.message);
        }
        assert!(matches!(FigureColour::Q.colouring(), Colouring::Scale(ColourScale { log: true, .. })));
    }

    #[test]
    fn labels_carry_units() {
        assert_eq!(axis_label("v"), "impact speed v [m/s]");
        assert_eq!(axis_label("setup.impact_parameter"), "impact parameter b [m]");
        assert_eq!(axis_label("numerics.cfl"), "numerics.cfl");
    }
}
