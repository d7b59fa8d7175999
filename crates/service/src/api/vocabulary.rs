//! `GET /api/v1/vocabulary`: the words and colours the figures use, for the dashboard and
//! the clients to read instead of keeping copies — the axis table
//! (`accrete_runner::axes::AXES`: name, scenario path, label, unit), the outcome classes'
//! palette and the states of a point (`accrete_output::outcome_map::PALETTE`), the
//! colours of classes the palette does not know, and viridis as the figures draw it.

use accrete_output::colour::viridis;
use accrete_output::outcome_map::{ClassStyle, CLASS_STYLES, FALLBACK, STATE_STYLES};
use accrete_runner::axes::AXES;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use utoipa::openapi::schema::{ArrayBuilder, Schema, Type};
use utoipa::openapi::RefOr;
use utoipa::{PartialSchema, ToSchema};

use super::schemas::typed;

/// Stops of the viridis table handed out (linear between them, within 2/255 of the
/// figures' 256 entries).
const VIRIDIS_STOPS: usize = 33;

/// The figures' words and colours (the body of `GET /api/v1/vocabulary`).
#[derive(Debug, Serialize, ToSchema)]
// No other properties (for the schema; the struct is only serialised).
#[serde(deny_unknown_fields)]
pub struct Vocabulary {
    #[schema(inline)]
    pub axes: Vec<AxisWords>,
    #[schema(inline)]
    pub classes: Vec<Style>,
    #[schema(inline)]
    pub states: Vec<Style>,
    #[schema(inline)]
    pub fallback: Vec<Colour>,
    /// RGB stops from low to high (the description is `rgb_list`'s).
    #[schema(schema_with = rgb_list)]
    pub viridis: Vec<[u8; 3]>,
}

/// A named sweep axis, as the figures label it.
#[derive(Debug, Serialize, ToSchema)]
// No other properties (for the schema; the struct is only serialised).
#[serde(deny_unknown_fields)]
pub struct AxisWords {
    /// The short name a sweep's axis may give.
    #[schema(examples("v"))]
    pub name: &'static str,
    /// The dotted scenario path it sets.
    #[schema(examples("setup.relative_speed"))]
    pub path: &'static str,
    #[schema(examples("impact speed v"))]
    pub label: &'static str,
    /// SI unit; empty for a count.
    #[schema(examples("m/s"))]
    pub unit: &'static str,
    /// Label and unit as figure axes show them.
    #[schema(examples("impact speed v [m/s]"))]
    pub axis_label: String,
}

/// An outcome class or a point's state with its legend text and colour.
#[derive(Debug, Serialize, ToSchema)]
// No other properties (for the schema; the struct is only serialised).
#[serde(deny_unknown_fields)]
pub struct Style {
    /// The name results store (`class` of a run or map cell), or a point's state.
    pub key: &'static str,
    /// Legend text.
    pub label: &'static str,
    #[schema(inline)]
    pub colour: Colour,
}

/// A colour as `#rrggbb`.
#[derive(Debug, Serialize)]
pub struct Colour(String);

impl PartialSchema for Colour {
    fn schema() -> RefOr<Schema> {
        typed(Type::String).pattern(Some("^#[0-9a-f]{6}$")).into()
    }
}

impl ToSchema for Colour {}

/// RGB colours, each channel from 0 to 255.
fn rgb_list() -> ArrayBuilder {
    let channel = typed(Type::Integer).minimum(Some(0)).maximum(Some(255));
    let rgb = ArrayBuilder::new().items(channel).min_items(Some(3)).max_items(Some(3));
    ArrayBuilder::new().items(rgb).description(Some("RGB stops from low to high."))
}

/// The figures' vocabulary: axes, class palette, viridis
///
/// What the outcome-map figures call and colour things, for the dashboard and clients to
/// read instead of keeping copies: the named sweep axes (short name, the scenario path it
/// sets, label and SI unit, and the label with its unit as figure axes show it), the
/// outcome classes' colours in legend order (colour-blind-safe Okabe–Ito), the colours of a
/// point's states (`unsettled`, `failed`, `pending`), two fallback colours for a class the
/// palette does not know (picked by the sum of the name's bytes modulo 2), and viridis at
/// 33 stops (linear between them it is the figures' within 2/255).
#[utoipa::path(
    get,
    path = "/api/v1/vocabulary",
    operation_id = "getVocabulary",
    responses((status = 200, description = "The vocabulary", body = inline(Vocabulary)))
)]
pub async fn get() -> Response {
    ([(header::CACHE_CONTROL, "no-cache")], Json(vocabulary())).into_response()
}

fn hex(c: [u8; 3]) -> Colour {
    Colour(format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]))
}

fn styles(list: &[ClassStyle]) -> Vec<Style> {
    list.iter().map(|s| Style { key: s.key, label: s.label, colour: hex(s.rgb) }).collect()
}

/// The document: `axes`, `classes`, `states`, `fallback` and `viridis`.
pub(super) fn vocabulary() -> Vocabulary {
    let axes = AXES
        .iter()
        .map(|a| AxisWords {
            name: a.name,
            path: a.path,
            label: a.label,
            unit: a.unit,
            axis_label: a.label_with_unit(),
        })
        .collect();
    Vocabulary {
        axes,
        classes: styles(CLASS_STYLES),
        states: styles(STATE_STYLES),
        fallback: FALLBACK.iter().map(|c| hex(*c)).collect(),
        viridis: (0..VIRIDIS_STOPS).map(|k| viridis(k as f64 / (VIRIDIS_STOPS - 1) as f64)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    /// Every class and axis is there with the figures' colours and labels.
    #[test]
    fn the_vocabulary_is_the_figures() {
        let v = serde_json::to_value(vocabulary()).unwrap();
        let classes = v["classes"].as_array().unwrap();
        assert_eq!(classes.len(), CLASS_STYLES.len());
        assert_eq!(classes[0], json!({ "key": "sticking", "label": "sticking", "colour": "#0072b2" }));
        let states: Vec<&str> = v["states"].as_array().unwrap().iter().map(|s| s["key"].as_str().unwrap()).collect();
        assert_eq!(states, ["unsettled", "failed", "pending"]);
        let v_axis = v["axes"].as_array().unwrap().iter().find(|a| a["name"] == "v").unwrap();
        assert_eq!(v_axis["path"], "setup.relative_speed");
        assert_eq!(
            (v_axis["unit"].as_str(), v_axis["axis_label"].as_str()),
            (Some("m/s"), Some("impact speed v [m/s]"))
        );
        assert_eq!(v["fallback"], json!(["#56b4e9", "#cc79a7"]));
    }

    /// The dashboard's viridis (linear between the stops it is sent) is the figures' to
    /// within 2/255 per channel, so a cell has the same colour in the page and the PNG.
    #[test]
    fn the_dashboards_viridis_is_the_figures() {
        let stops: Vec<[f64; 3]> = vocabulary().viridis.iter().map(|c| c.map(f64::from)).collect();
        assert_eq!(stops.len(), VIRIDIS_STOPS);
        for k in 0..=1000 {
            let t = k as f64 / 1000.0;
            // As common.js's viridis(t).
            let x = t * (stops.len() - 1) as f64;
            let i = (x.floor() as usize).min(stops.len() - 2);
            let f = x - i as f64;
            let want = viridis(t);
            for ch in 0..3 {
                let got = (stops[i][ch] + f * (stops[i + 1][ch] - stops[i][ch])).round();
                assert!((got - want[ch] as f64).abs() <= 2.0, "t = {t}: {got} against {want:?}");
            }
        }
    }
}
