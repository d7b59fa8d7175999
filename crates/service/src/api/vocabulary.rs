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
use serde_json::{json, Value};

/// Stops of the viridis table handed out (linear between them, within 2/255 of the
/// figures' 256 entries).
const VIRIDIS_STOPS: usize = 33;

pub async fn get() -> Response {
    ([(header::CACHE_CONTROL, "no-cache")], Json(vocabulary())).into_response()
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn styles(list: &[ClassStyle]) -> Vec<Value> {
    list.iter().map(|s| json!({ "key": s.key, "label": s.label, "colour": hex(s.rgb) })).collect()
}

/// The document: `axes`, `classes`, `states`, `fallback` and `viridis`.
pub(super) fn vocabulary() -> Value {
    let axes: Vec<Value> = AXES
        .iter()
        .map(|a| {
            json!({ "name": a.name, "path": a.path, "label": a.label, "unit": a.unit,
                    "axis_label": a.label_with_unit() })
        })
        .collect();
    let stops: Vec<[u8; 3]> = (0..VIRIDIS_STOPS).map(|k| viridis(k as f64 / (VIRIDIS_STOPS - 1) as f64)).collect();
    json!({
        "axes": axes,
        "classes": styles(CLASS_STYLES),
        "states": styles(STATE_STYLES),
        "fallback": FALLBACK.iter().map(|c| hex(*c)).collect::<Vec<_>>(),
        "viridis": stops,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every class and axis is there with the figures' colours and labels.
    #[test]
    fn the_vocabulary_is_the_figures() {
        let v = vocabulary();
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
        let stops: Vec<[f64; 3]> = serde_json::from_value(vocabulary()["viridis"].clone()).unwrap();
        assert_eq!(stops.len(), VIRIDIS_STOPS);
        for k in 0..=1000 {
            let t = k as f64 / 1000.0;
            // As app.js's viridis(t).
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
