//! An axis of a sweep after expansion: what the grid, the stored sweep and refinement
//! share.

use serde::{Deserialize, Serialize};

/// An axis after expansion: its name and its values in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Axis {
    /// The axis's name, as the sweep request gives it.
    pub name: String,
    /// In grid order.
    pub values: Vec<f64>,
}

/// The grid point's axis values as a JSON object.
pub fn params_json(axes: &[Axis], values: &[f64]) -> serde_json::Value {
    let map = axes.iter().zip(values).map(|(a, &v)| (a.name.clone(), serde_json::json!(v))).collect();
    serde_json::Value::Object(map)
}
