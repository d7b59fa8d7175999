//! The refinement step, the I/O around `plan::refinement`: once every run of a sweep with
//! refinement has finished, read its runs and results, ask [`refinement::next_points`] for
//! the next points and store them as runs of the sweep, all in one guarded write
//! ([`SweepStore::add_refined_points`]). Nothing else is stored: a step is derived from
//! the stored results alone, so after a crash the step is simply taken again (the
//! points' lattice keys are unique per sweep, so nothing is stored twice). Called by the
//! workers when a run ends, by the API when a submission was answered from stored
//! results, and by every process's [`SweepUp`] task periodically (a crash between a run's
//! end and its step).

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use accrete_runner::Scenario;
use tokio::sync::{watch, Notify};

use crate::plan::axis::{params_json, Axis};
use crate::plan::refinement::{self, PointId, RefineSpec, Status};
use crate::storage::{now_millis, DynStore, NewRun, OutcomeCell, RefineWrite, RunState, StoreError, StoreResult};

/// Take the refinement steps sweep `id` is ready for. Returns how many runs were queued
/// (0: refinement waits for runs, is over, or the sweep has none).
pub async fn advance(store: &DynStore, id: i64) -> StoreResult<u64> {
    // Steps whose points were all answered from stored results are followed at once.
    loop {
        let Some(sweep) = store.get_sweep(id).await? else { return Ok(0) };
        let (Some(refine_json), None, None) = (&sweep.refine_json, sweep.refined_at, sweep.cancelled_at) else {
            return Ok(0);
        };
        if sweep.counts.pending + sweep.counts.running > 0 {
            return Ok(0);
        }
        let corrupt = |what: &str, e: &dyn std::fmt::Display| StoreError::Corrupt(format!("sweep {id}: {what}: {e}"));
        let spec: RefineSpec = serde_json::from_str(refine_json).map_err(|e| corrupt("refine_json", &e))?;
        let axes: Vec<Axis> = serde_json::from_str(&sweep.axes_json).map_err(|e| corrupt("axes_json", &e))?;
        let base: Scenario = serde_json::from_str(&sweep.base_json).map_err(|e| corrupt("base_json", &e))?;
        let lattice = spec.lattice(&axes).ok_or_else(|| corrupt("refine", &"names an axis the sweep lacks"))?;
        let cells = store.outcome_cells(id).await?;
        let Some(known) = statuses(&cells) else {
            return Err(corrupt("runs", &"a run without a lattice point"));
        };
        if known.values().any(|s| *s == Status::Open) {
            return Ok(0);
        }
        let added = cells.iter().filter(|c| c.level > 0).count() as u64;
        let next = refinement::next_points(&lattice, &known, spec.budget.saturating_sub(added));
        let mut runs = Vec::with_capacity(next.len());
        for (k, point) in next.iter().enumerate() {
            match new_run(&spec, &axes, &base, point, cells.len() + k) {
                Ok(run) => runs.push(run),
                // Between two valid grid values a value is valid for every axis we know
                // of; should one not be, that point is left out rather than stop the sweep.
                Err(e) => tracing::warn!(sweep = id, point = %point.id.key(), "refinement point left out: {e}"),
            }
        }
        match store.add_refined_points(id, cells.len() as u64, &runs, now_millis()).await? {
            RefineWrite::Added { runs, reused } => {
                tracing::info!(sweep = id, runs, reused, level = next.first().map_or(0, |p| p.level), "refined");
                if runs > reused {
                    return Ok(runs - reused);
                }
                if runs == 0 {
                    return Ok(0);
                }
            }
            RefineWrite::Finished => {
                tracing::info!(sweep = id, added, "refinement finished");
                return Ok(0);
            }
            RefineWrite::Stale => return Ok(0),
        }
    }
}

/// Every sweep that is ready for a step (the periodic sweep-up). Returns runs queued.
pub async fn advance_all(store: &DynStore) -> StoreResult<u64> {
    let mut queued = 0;
    for id in store.refinable_sweeps().await? {
        queued += advance(store, id).await?;
    }
    Ok(queued)
}

/// The periodic sweep-up: every process takes the steps a crash (or a node that stopped)
/// left untaken.
pub struct SweepUp {
    /// Where the sweeps are.
    pub store: DynStore,
    /// Time between looks.
    pub interval: Duration,
}

impl SweepUp {
    /// Look every `interval` until shutdown; wake the workers when runs were queued.
    pub async fn run(self, wake: Arc<Notify>, mut shutdown: watch::Receiver<bool>) {
        loop {
            tokio::select! {
                _ = tokio::time::sleep(self.interval) => {}
                _ = shutdown.wait_for(|s| *s) => return,
            }
            match advance_all(&self.store).await {
                Ok(0) => {}
                Ok(_) => wake.notify_waiters(),
                Err(e) => tracing::warn!("refinement sweep-up: {e}"),
            }
        }
    }
}

/// Each run's status by lattice point; `None` if a run has no (readable) lattice key.
fn statuses(cells: &[OutcomeCell]) -> Option<BTreeMap<PointId, Status>> {
    cells
        .iter()
        .map(|c| {
            let id = PointId::parse(c.point_key.as_deref()?)?;
            Some((id, status(c)))
        })
        .collect()
}

/// How refinement sees a run.
pub fn status(c: &OutcomeCell) -> Status {
    match (c.state, &c.class) {
        (RunState::Succeeded, Some(class)) => {
            // Results from before the classifier assessed settling count as settled.
            Status::Class { class: class.clone(), settled: c.settled.unwrap_or(true) }
        }
        (RunState::Succeeded | RunState::Failed, _) => Status::Failed,
        (RunState::Cancelled, _) => Status::Cancelled,
        (RunState::Pending | RunState::Running, _) => Status::Open,
    }
}

fn new_run(
    spec: &RefineSpec,
    axes: &[Axis],
    base: &Scenario,
    point: &refinement::NewPoint,
    index: usize,
) -> Result<NewRun, String> {
    let values = spec.values(axes, &point.id).ok_or("point outside the lattice")?;
    let mut scenario = base.clone();
    for (axis, &v) in axes.iter().zip(&values) {
        accrete_runner::axes::apply(&mut scenario, &axis.name, v)
            .map_err(|e| format!("{} = {v}: {}: {}", axis.name, e.field, e.problem))?;
    }
    scenario.validate().map_err(|e| format!("{}: {}", e.field, e.problem))?;
    Ok(NewRun {
        point_index: u32::try_from(index).map_err(|_| "too many points")?,
        params_json: params_json(axes, &values).to_string(),
        scenario_json: serde_json::to_string(&scenario).map_err(|e| e.to_string())?,
        scenario_hash: accrete_runner::scenario_hash(&scenario),
        level: point.level,
        point_key: Some(point.id.key()),
    })
}
