//! A run's files, written one way for `accrete run` and for the service's workers:
//! `result.json` (with its schema version, the units of its fields and whether it stopped
//! early), the time series as CSV, the figures (final density images, energy plot), and
//! the final snapshot with the fragment of every particle. [`Collector`] gathers what they
//! are drawn from while the run steps.

use std::path::Path;

use accrete_output::{
    ImageOptions, OutputError, OwnedSnapshot, PlasticState, PlotOptions, TimeSample, TimeSeries, View,
};
use accrete_sph::scenario::MaterialSpec;
use accrete_sph::{Branch, Particles, Scenario, Simulation};
use serde::Serialize;
use serde_json::{json, Value};

use crate::RunResult;

/// Version of the `result.json` layout; raised when a field changes meaning or moves.
/// 2: `schema_version`, `units` and `stopped_early` added; `spin_period` is null for a
/// fragment that does not spin.
/// 3: `outcome.evidence.shape` (the union's waist and interpenetration) added, the class
/// `unresolved` for collisions still approaching, and a group is split only when the pull
/// failed *and* the union has a waist.
pub const RESULT_SCHEMA_VERSION: u32 = 3;

/// Why a run ended before its end time.
#[derive(Clone, Debug, Serialize)]
pub struct StoppedEarly {
    /// The signal that asked for the stop (`SIGTERM`, `SIGINT`).
    pub signal: String,
    /// Simulated time reached [s], against the time the run was meant to reach.
    pub time: f64,
    /// The end time it was meant to reach [s].
    pub planned_time: Option<f64>,
}

/// `result.json`: the run result with its schema version, the units of its fields, and
/// whether it stopped early (then it describes the state reached, not the planned end).
pub fn result_document(result: &RunResult, stopped: Option<&StoppedEarly>) -> serde_json::Result<Value> {
    let mut doc = serde_json::Map::new();
    doc.insert("schema_version".into(), json!(RESULT_SCHEMA_VERSION));
    doc.insert("units".into(), units());
    doc.insert("stopped_early".into(), serde_json::to_value(stopped)?);
    if let Value::Object(mut fields) = serde_json::to_value(result)? {
        doc.append(&mut fields);
    }
    Ok(Value::Object(doc))
}

/// Units of the result's fields, by JSON path (`[]`: every element). SI throughout.
fn units() -> Value {
    let mut units = json!({
        "scenario": "SI: m, s, kg, Pa, kg/m^3",
        "q": "1 (ratio of kinetic energies)",
        "largest_remnant_mass_fraction": "1",
        "largest_remnant_density": "kg/m^3",
        "restitution": "1",
        "impact_speed": "m/s",
        "remnants[].compaction": "1 (bulk density / initial density)",
        "diagnostics.wall_seconds": "s",
        "diagnostics.particle_steps_per_second": "1/s",
        "diagnostics.contact_time": "s",
        "diagnostics.final_time": "s",
        "diagnostics.mass_drift": "1",
        "diagnostics.momentum_drift": "kg m/s",
        "diagnostics.angular_momentum_drift": "kg m^2/s",
        "diagnostics.energy": "J",
        "diagnostics.density_min": "kg/m^3",
        "diagnostics.density_max": "kg/m^3",
        "diagnostics.stage_timings": "s",
        "outcome.evidence.shape.separation": "m",
        "outcome.evidence.shape.neck_area": "m^2",
        "outcome.evidence.shape.neck_position": "m",
        "outcome.evidence.shape.largest_sections": "m^2",
        "outcome.evidence.shape.neck_radius": "m",
        "outcome.evidence.shape.section_radius": "m",
        "outcome.evidence.shape.waist_depth": "m",
        "outcome.evidence.shape.waist_depth_spacings": "1 (lattice spacings)",
        "outcome.evidence.shape.interpenetration": "1 (mass fraction)",
        "stopped_early.time": "s",
        "stopped_early.planned_time": "s",
    });
    let per_body = [
        ("mass", "kg"),
        ("mass_by_body", "kg"),
        ("mean_density", "kg/m^3"),
        ("bulk_density", "kg/m^3"),
        ("min_density", "kg/m^3"),
        ("max_density", "kg/m^3"),
    ];
    let fragment_only = [
        ("mean_porosity", "1"),
        ("position", "m"),
        ("velocity", "m/s"),
        ("angular_momentum", "kg m^2/s"),
        ("angular_velocity", "rad/s"),
        ("spin_period", "s"),
        ("semi_axes", "m"),
    ];
    let map = units.as_object_mut().expect("an object");
    for (field, unit) in per_body.iter().chain(&fragment_only) {
        map.insert(format!("fragments[].{field}"), json!(unit));
    }
    for (field, unit) in per_body {
        map.insert(format!("remnants[].{field}"), json!(unit));
    }
    units
}

/// Porosity is 1 − ρ/ρ_s; `None` for a solid (non-porous) material.
pub fn solid_density(scenario: &Scenario) -> Option<f64> {
    match &scenario.material {
        MaterialSpec::Sirono(m) => Some(m.solid_density),
        MaterialSpec::Elastic(_) => None,
    }
}

/// One row of the time series from a step's diagnostics.
pub fn time_sample(d: &accrete_sph::Diagnostics) -> TimeSample {
    TimeSample {
        step: d.step,
        time: d.time,
        dt: d.dt,
        kinetic_energy: d.kinetic_energy,
        density_min: d.density_min,
        density_max: d.density_max,
        momentum: d.momentum,
        angular_momentum: d.angular_momentum,
    }
}

/// `p` at `time` with smoothing length `h` as an output snapshot (copies: the kernel
/// re-sorts its arrays, and a final state must outlive the simulation).
pub fn particles_snapshot(p: &Particles, time: f64, h: f64, solid_density: Option<f64>) -> OwnedSnapshot {
    OwnedSnapshot {
        time,
        position: p.position.iter().map(|v| [v.x, v.y, v.z]).collect(),
        velocity: p.velocity.iter().map(|v| [v.x, v.y, v.z]).collect(),
        density: p.density.clone(),
        porosity: match solid_density {
            Some(rs) => p.density.iter().map(|d| 1.0 - d / rs).collect(),
            None => vec![0.0; p.len()],
        },
        pressure: p.pressure.clone(),
        stress_norm: p.deviatoric_stress.iter().map(|s| s.norm()).collect(),
        plastic_state: p
            .branch
            .iter()
            .map(|b| match b {
                Branch::Elastic => PlasticState::Elastic,
                Branch::Compaction => PlasticState::Compaction,
                Branch::Tension => PlasticState::Tension,
            })
            .collect(),
        body: p.body.clone(),
        id: p.id.clone(),
        mass: p.mass.clone(),
        smoothing_length: vec![h; p.len()],
        fragment: Vec::new(),
    }
}

/// The simulation's state now as an output snapshot.
pub fn snapshot_of(sim: &Simulation, solid_density: Option<f64>) -> OwnedSnapshot {
    particles_snapshot(sim.particles(), sim.time(), sim.smoothing_length(), solid_density)
}

/// Give every particle of the final state its fragment, numbered as `result.json` lists
/// the fragments (most massive first; ties in the analysis's canonical group order).
pub fn label_fragments(state: &mut OwnedSnapshot, result: &RunResult) {
    let linking_length = result.analysis.linking_length();
    if !(linking_length > 0.0 && linking_length.is_finite()) {
        return;
    }
    let positions: Vec<nalgebra::Vector3<f64>> = state.position.iter().map(|p| nalgebra::Vector3::from(*p)).collect();
    let groups = accrete_analysis::friends_of_friends(&positions, linking_length);
    let mass =
        |members: &[u32]| members.iter().map(|&i| state.mass.get(i as usize).copied().unwrap_or(1.0)).sum::<f64>();
    let mut order: Vec<usize> = (0..groups.members.len()).collect();
    order.sort_by(|&a, &b| mass(&groups.members[b]).total_cmp(&mass(&groups.members[a])));
    let mut rank = vec![0u32; groups.members.len()];
    for (r, &g) in order.iter().enumerate() {
        rank[g] = r as u32;
    }
    state.fragment = groups.label.iter().map(|&g| rank[g as usize]).collect();
}

/// Collects what the files are drawn from while a run steps: the energy series (thinned to
/// about 2000 samples) and a copy of the final state.
pub struct Collector {
    /// The time series so far.
    pub series: Option<TimeSeries>,
    interval: f64,
    solid_density: Option<f64>,
    /// The state after the last step, once the run has ended.
    pub final_state: Option<OwnedSnapshot>,
    /// The lattice spacing [m].
    pub spacing: f64,
}

impl Collector {
    /// A collector for a run of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        Collector {
            series: None,
            interval: scenario.t_end / 2000.0,
            solid_density: solid_density(scenario),
            final_state: None,
            spacing: 0.0,
        }
    }

    /// Call after every step; `last` when the run ends with this step.
    pub fn on_step(&mut self, sim: &Simulation, last: bool) {
        let ts = self.series.get_or_insert_with(|| {
            let initial = sim.initial_diagnostics();
            let mut ts = TimeSeries::new(initial.kinetic_energy, self.interval);
            ts.record(time_sample(initial));
            ts
        });
        if self.spacing == 0.0 {
            self.spacing = sim.spacing();
        }
        ts.contact_time = sim.contact_time();
        if last {
            ts.record_final(time_sample(sim.diagnostics()));
            self.final_state = Some(snapshot_of(sim, self.solid_density));
        } else {
            ts.record(time_sample(sim.diagnostics()));
        }
    }
}

/// How the figures are drawn.
pub struct FigureOptions {
    /// The run's name in the titles.
    pub name: String,
    /// The view of `final_density.png` (the other axis views are drawn beside it).
    pub view: View,
    /// A fixed colour range [kg/m³]; `None`: from the initial density up to the 99.5 %
    /// quantile, so a few extreme particles at the contact do not wash out the remnants.
    pub density_range: Option<(f64, f64)>,
    /// The material's initial density [kg/m³].
    pub initial_density: f64,
}

/// Write the time series and the figures of a finished run into `dir`; returns the names
/// written: `timeseries.csv`, `energy.png` and `.svg` (with at least two samples),
/// `final_density.png` and `.svg` in the chosen view, `final_density_{x,y,z}.png` in the
/// other axis views.
pub fn write_figures(dir: &Path, c: &Collector, opts: &FigureOptions) -> Result<Vec<String>, OutputError> {
    let mut files = vec![];
    if let Some(ts) = &c.series {
        ts.write_csv(&dir.join("timeseries.csv"))?;
        files.push("timeseries.csv".to_string());
        if ts.samples.len() >= 2 {
            let plot = PlotOptions { title: format!("{}: kinetic energy and Q(t)", opts.name), ..Default::default() };
            accrete_output::render_energy_png(&dir.join("energy.png"), ts, &plot)?;
            accrete_output::render_energy_svg(&dir.join("energy.svg"), ts, &plot)?;
            files.push("energy.png".to_string());
            files.push("energy.svg".to_string());
        }
    }
    let Some(state) = &c.final_state else { return Ok(files) };
    let (lo, hi) = opts.density_range.unwrap_or_else(|| {
        let mut sorted = state.density.clone();
        sorted.sort_by(f64::total_cmp);
        let quantile = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        (quantile(0.005).min(opts.initial_density), quantile(0.995).max(opts.initial_density * 1.1))
    });
    let subtitle = match c.series.as_ref().and_then(|s| s.contact_time) {
        Some(tc) => format!("t − t_contact = {:.3} s", state.time - tc),
        None => format!("t = {:.3} s (no contact)", state.time),
    };
    let mut views = vec![(opts.view, "final_density.png".to_string())];
    for (v, axis) in [(View::Z, "z"), (View::Y, "y"), (View::X, "x")] {
        if v != opts.view {
            views.push((v, format!("final_density_{axis}.png")));
        }
    }
    for (view, file) in views {
        let image = ImageOptions {
            title: format!("{}: density", opts.name),
            subtitle: subtitle.clone(),
            view,
            particle_radius: 0.5 * c.spacing,
            density_range: Some((lo, hi)),
            ..Default::default()
        };
        accrete_output::render_density_png(&dir.join(&file), &state.view(), &image)?;
        if file == "final_density.png" {
            accrete_output::render_density_svg(&dir.join("final_density.svg"), &state.view(), &image)?;
            files.push(file);
            files.push("final_density.svg".to_string());
        } else {
            files.push(file);
        }
    }
    Ok(files)
}

/// The final state as a VTK XML document (binary data arrays), with its fragment array
/// when [`label_fragments`] gave one.
pub fn final_vtu(c: &Collector) -> Option<Result<String, OutputError>> {
    c.final_state.as_ref().map(|state| accrete_output::vtu::vtu_string(&state.view(), accrete_output::Encoding::Binary))
}
