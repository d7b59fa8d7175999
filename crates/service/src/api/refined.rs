//! The outcome map of a sweep with refinement: its refined axes are drawn on the lattice
//! of the finest level reached (so every point has a place, `ix`/`iy` as on any map), and
//! the boundaries between classes come with it (`plan::refinement::boundary`, when both map axes are
//! refined). Sweeps without refinement never come here.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::{ApiError, ApiResult};
use crate::plan::refinement::{boundary, Lattice, PointId, RefineSpec};
use crate::plan::Axis;
use crate::storage::{OutcomeCell, RunState, SweepRow};

/// What a refined map says about its refinement.
#[derive(Debug, Serialize, utoipa::ToSchema)]
#[schema(as = Refinement)]
pub struct RefineView {
    pub axes: Vec<String>,
    pub budget: u64,
    pub max_depth: u32,
    /// Points refinement has added
    pub added: u64,
    /// Nothing more will be added (or the sweep was cancelled)
    pub finished: bool,
    /// The deepest level among the map's points
    pub level: u32,
}

/// A segment of boundary: its ends in axis values (x, y) and in the map's index space (a
/// point sits at (ix, iy))
#[derive(Debug, Serialize, utoipa::ToSchema)]
#[schema(as = Boundary)]
pub struct BoundaryView {
    /// The two classes it separates, alphabetically
    #[schema(min_items = 2, max_items = 2)]
    pub classes: [String; 2],
    #[schema(min_items = 2, max_items = 2)]
    pub from: [f64; 2],
    #[schema(min_items = 2, max_items = 2)]
    pub to: [f64; 2],
    #[schema(min_items = 2, max_items = 2)]
    pub index_from: [f64; 2],
    #[schema(min_items = 2, max_items = 2)]
    pub index_to: [f64; 2],
}

/// A sweep's refinement with its lattice.
pub struct Refined {
    pub spec: RefineSpec,
    lattice: Lattice,
    /// Sweep-axis position of each refined axis.
    pos: Vec<usize>,
}

fn corrupt(what: String) -> ApiError {
    ApiError::new(axum::http::StatusCode::INTERNAL_SERVER_ERROR, "corrupt_sweep", what)
}

impl Refined {
    /// The refinement of a stored sweep, if it has one.
    pub fn of(sweep: &SweepRow, axes: &[Axis]) -> ApiResult<Option<Refined>> {
        let Some(json) = &sweep.refine_json else { return Ok(None) };
        let spec: RefineSpec =
            serde_json::from_str(json).map_err(|e| corrupt(format!("sweep {}: refinement: {e}", sweep.id)))?;
        let (Some(lattice), Some(pos)) = (spec.lattice(axes), spec.positions(axes)) else {
            return Err(corrupt(format!("sweep {}: refinement names an axis it lacks", sweep.id)));
        };
        Ok(Some(Refined { spec, lattice, pos }))
    }

    /// Which refined axis sweep axis `k` is.
    pub fn rank(&self, k: usize) -> Option<usize> {
        self.pos.iter().position(|&p| p == k)
    }

    /// The lattice point of a run.
    pub fn id(&self, cell: &OutcomeCell) -> ApiResult<PointId> {
        cell.point_key
            .as_deref()
            .and_then(PointId::parse)
            .ok_or_else(|| corrupt(format!("run {} has no refinement lattice point", cell.run_id)))
    }

    /// Finest steps between neighbouring values on a map drawn to `level`.
    fn stride(&self, level: u32) -> u64 {
        1 << (self.spec.max_depth - level)
    }

    /// Refined axis `r` as a map axis at `level`: every lattice value of that level.
    pub fn axis(&self, r: usize, name: &str, level: u32) -> Axis {
        let la = &self.lattice.axes[r];
        let n = la.extent(self.spec.max_depth) / self.stride(level);
        let values = (0..=n).map(|i| la.value_at((i * self.stride(level)) as f64, self.spec.max_depth)).collect();
        Axis { name: name.to_string(), values }
    }

    /// Index of a lattice coordinate on the map axis of `level` (points of deeper levels
    /// are never on such a map: `level` is the deepest of its points).
    pub fn index(&self, coord: u64, level: u32) -> usize {
        (coord / self.stride(level)) as usize
    }

    /// The boundaries of a map over refined axes `rx` and `ry`, from its points.
    pub fn boundaries(
        &self,
        rx: usize,
        ry: usize,
        points: &[(PointId, &OutcomeCell)],
        level: u32,
    ) -> Vec<BoundaryView> {
        let plane = Lattice {
            axes: vec![self.lattice.axes[rx].clone(), self.lattice.axes[ry].clone()],
            depth: self.spec.max_depth,
        };
        let classes: BTreeMap<[u64; 2], Option<String>> = points
            .iter()
            .map(|(id, c)| {
                let class = (c.state == RunState::Succeeded).then(|| c.class.clone()).flatten();
                ([id.coord[rx], id.coord[ry]], class)
            })
            .collect();
        let depth = self.spec.max_depth;
        let stride = self.stride(level) as f64;
        let value = |p: [f64; 2]| [plane.axes[0].value_at(p[0], depth), plane.axes[1].value_at(p[1], depth)];
        let index = |p: [f64; 2]| [p[0] / stride, p[1] / stride];
        boundary::boundaries(&plane, &classes)
            .into_iter()
            .map(|s| BoundaryView {
                classes: s.classes,
                from: value(s.from),
                to: value(s.to),
                index_from: index(s.from),
                index_to: index(s.to),
            })
            .collect()
    }

    /// The summary served with the map.
    pub fn view(&self, sweep: &SweepRow, level: u32) -> RefineView {
        RefineView {
            axes: self.spec.axes.clone(),
            budget: self.spec.budget,
            max_depth: self.spec.max_depth,
            added: sweep.refined_points,
            finished: sweep.refined_at.is_some() || sweep.cancelled_at.is_some(),
            level,
        }
    }
}
