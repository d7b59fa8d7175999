//! Adaptive refinement of classification boundaries, the pure part (no I/O): the request
//! and its validation, the lattice of points a refinement may add ([`lattice`]), which
//! cells to split next ([`split`]) and the boundaries between classes ([`boundary`]).
//! The work layer's refinement step reads the stored results, calls
//! [`split::next_points`] and stores the points it returns.

pub mod boundary;
pub mod lattice;
pub mod split;
#[cfg(test)]
mod synthetic;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::axis::Axis;
use super::PlanError;
pub use lattice::{Lattice, LatticeAxis, PointId};
pub use split::{next_points, NewPoint, Status};

/// Refinement levels beyond this would ask for 2^depth points per initial interval.
pub const MAX_DEPTH: u32 = 8;
/// More axes would add 3^k − 2^k points per split.
pub const MAX_AXES: usize = 3;

/// Adaptive refinement: once the grid's runs have finished, points are added where
/// neighbouring points differ in class (or one failed or has not settled), splitting cells
/// of the chosen axes level by level until the budget is spent or max_depth reached
/// (`refine` of a sweep request).
#[derive(Clone, Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RefineRequest {
    /// Axes of the sweep (not particles), each with at least two values
    #[schema(min_items = 2, max_items = 3)]
    pub axes: Vec<String>,
    /// Points refinement may add; the grid's points plus the budget are at most --max-points
    #[serde(deserialize_with = "super::whole::required")]
    #[schema(minimum = 1)]
    pub budget: u64,
    /// Levels of splitting: the finest spacing is the grid's over 2^max_depth
    #[serde(deserialize_with = "super::whole::required")]
    #[schema(minimum = 1, maximum = 8)]
    pub max_depth: u32,
    /// Per refined axis: bisect in the value (linear, the default) or its logarithm (log:
    /// every value > 0)
    #[serde(default)]
    pub scale: BTreeMap<String, Scale>,
}

/// How an axis is bisected: half-way in the value (`linear`) or in its logarithm (`log`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Half-way in the value.
    Linear,
    /// Half-way in the logarithm of the value.
    Log,
}

/// A validated refinement, as stored with the sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefineSpec {
    /// Refined axes, by name, in request order.
    pub axes: Vec<String>,
    /// Points it may add.
    pub budget: u64,
    /// Levels of splitting.
    pub max_depth: u32,
    /// One per refined axis.
    pub scale: Vec<Scale>,
}

impl RefineRequest {
    /// Check against the sweep's expanded axes; `grid_points` counts against `max_points`
    /// together with the budget.
    pub fn validate(&self, axes: &[Axis], grid_points: u64, max_points: u64) -> Result<RefineSpec, PlanError> {
        if !(2..=MAX_AXES).contains(&self.axes.len()) {
            return Err(PlanError::new("refine.axes", format!("must name 2 to {MAX_AXES} axes of the sweep")));
        }
        let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        for (i, name) in self.axes.iter().enumerate() {
            let field = format!("refine.axes[{i}]");
            let Some(axis) = axes.iter().find(|a| &a.name == name) else {
                return Err(PlanError::new(
                    field,
                    format!("`{name}` is not an axis of this sweep (axes: {})", names.join(", ")),
                ));
            };
            if self.axes[..i].contains(name) {
                return Err(PlanError::new(field, format!("`{name}` is listed twice")));
            }
            if accrete_runner::axes::canonical_path(name) == "resolution.particles" {
                return Err(PlanError::new(field, "the particle count is a whole number and cannot be bisected"));
            }
            if axis.values.len() < 2 {
                return Err(PlanError::new(
                    field,
                    format!("axis `{name}` needs at least two values to refine between"),
                ));
            }
        }
        for (name, scale) in &self.scale {
            let field = format!("refine.scale.{name}");
            let Some(axis) = axes.iter().find(|a| &a.name == name).filter(|_| self.axes.contains(name)) else {
                return Err(PlanError::new(field, "is not one of refine.axes"));
            };
            if *scale == Scale::Log && axis.values.iter().any(|&v| v <= 0.0) {
                return Err(PlanError::new(field, "log needs every value of the axis to be > 0"));
            }
        }
        if self.budget == 0 {
            return Err(PlanError::new("refine.budget", "must be at least 1"));
        }
        if grid_points.saturating_add(self.budget) > max_points {
            return Err(PlanError::new(
                "refine.budget",
                format!(
                    "the grid's {grid_points} points plus a budget of {} exceed {max_points} (the limit per sweep)",
                    self.budget
                ),
            ));
        }
        if !(1..=MAX_DEPTH).contains(&self.max_depth) {
            return Err(PlanError::new("refine.max_depth", format!("must be 1 to {MAX_DEPTH}")));
        }
        let scale = self.axes.iter().map(|a| self.scale.get(a).copied().unwrap_or(Scale::Linear)).collect();
        Ok(RefineSpec { axes: self.axes.clone(), budget: self.budget, max_depth: self.max_depth, scale })
    }
}

impl RefineSpec {
    /// Where each refined axis is among the sweep's axes (`None` if the stored axes do not
    /// have it: a corrupt sweep).
    pub fn positions(&self, axes: &[Axis]) -> Option<Vec<usize>> {
        self.axes.iter().map(|n| axes.iter().position(|a| &a.name == n)).collect()
    }

    /// The lattice over the refined axes.
    pub fn lattice(&self, axes: &[Axis]) -> Option<Lattice> {
        let pos = self.positions(axes)?;
        let axes = pos.iter().zip(&self.scale).map(|(&k, s)| LatticeAxis::new(&axes[k].values, *s == Scale::Log));
        Some(Lattice { axes: axes.collect(), depth: self.max_depth })
    }

    /// The point id of an initial grid point (its values on every sweep axis).
    pub fn initial_id(&self, axes: &[Axis], values: &[f64]) -> Option<PointId> {
        let pos = self.positions(axes)?;
        let lattice = self.lattice(axes)?;
        let mut slice = Vec::new();
        for (k, (axis, &v)) in axes.iter().zip(values).enumerate() {
            if !pos.contains(&k) {
                slice.push(axis.values.iter().position(|&a| a == v)? as u32);
            }
        }
        let coord = pos
            .iter()
            .zip(&lattice.axes)
            .map(|(&k, la)| la.coord_of(values[k], self.max_depth))
            .collect::<Option<_>>()?;
        Some(PointId { slice, coord })
    }

    /// The values on every sweep axis of a point id.
    pub fn values(&self, axes: &[Axis], id: &PointId) -> Option<Vec<f64>> {
        let pos = self.positions(axes)?;
        let lattice = self.lattice(axes)?;
        let mut slice = id.slice.iter();
        let mut out = Vec::with_capacity(axes.len());
        for (k, axis) in axes.iter().enumerate() {
            match pos.iter().position(|&p| p == k) {
                Some(r) => out.push(lattice.axes[r].value_at(*id.coord.get(r)? as f64, self.max_depth)),
                None => out.push(*axis.values.get(*slice.next()? as usize)?),
            }
        }
        Some(out)
    }
}
