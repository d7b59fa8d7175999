//! Outcome-map figures for the tests: a study-sized map, a crowded one, one over a single
//! axis, a refined one with marks, at every paper size and colouring.
#![allow(dead_code)] // each test file uses some of them

use accrete_output::outcome_map::*;

pub fn axis(values: Vec<f64>, label: &str) -> MapAxis {
    MapAxis { label: label.into(), values, tick_stride: 0, log: false }
}

pub fn figure(cells: Vec<MapCell>, nx: usize, ny: Option<usize>) -> OutcomeMapFigure {
    let values = |n: usize| (0..n).map(|k| k as f64 * 10.0).collect();
    OutcomeMapFigure {
        title: "test map".into(),
        subtitle: "sub".into(),
        x: axis(values(nx), "v [m/s]"),
        y: ny.map(|n| axis(values(n), "b [m]")),
        cells,
        boundaries: Vec::new(),
        width: 1100,
        height: 760,
        colouring: Colouring::Class,
        marks: Vec::new(),
        mark_label: DEFAULT_MARK_LABEL.into(),
    }
}

pub fn done(ix: usize, iy: usize, class: &str, settled: bool) -> MapCell {
    MapCell { ix, iy, state: PointState::Done { class: class.into(), settled }, span: [1, 1], value: None }
}

pub fn q_scale() -> ColourScale {
    ColourScale { label: "Q = E_kin,end / E_kin,start".into(), log: true, range: None }
}

/// A study-sized map: 9 speeds × 7 impact parameters, every state and a mix of classes,
/// Q from 10⁻³ to 0.8, a long sweep name and three fixed axes in the subtitle.
pub fn study(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
    // `erosion`: a class the palette does not know (drawn in a fallback colour).
    let classes = ["sticking", "at_rest_without_sticking", "bouncing", "fragmentation", "erosion", "unresolved"];
    let mut cells = Vec::new();
    for ix in 0..9 {
        for iy in 0..7 {
            let state = match (ix + 2 * iy) % 11 {
                3 => PointState::Failed,
                7 => PointState::Pending,
                k => PointState::Done { class: classes[k % classes.len()].into(), settled: k != 5 },
            };
            let q = 1e-3 * 800f64.powf((ix * 7 + iy) as f64 / 62.0);
            let value = (ix + iy != 4).then_some(q);
            cells.push(MapCell { ix, iy, state, span: [1, 1], value });
        }
    }
    OutcomeMapFigure {
        title: "Collision outcomes: study series 1 at low resolution, speed × impact parameter (sweep 12)".into(),
        subtitle: "sigma0 = 1000   ·   t0 = 50   ·   particles = 4000   ·   41 of 63 points computed".into(),
        x: MapAxis { log: true, ..axis(vec![0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0], "impact speed v [m/s]") },
        y: Some(axis((0..7).map(|k| k as f64 * 0.15).collect(), "impact parameter b [m]")),
        cells,
        boundaries: vec![[(2.5, 0.5), (2.5, 6.5)]],
        width,
        height,
        colouring,
        marks: Vec::new(),
        mark_label: DEFAULT_MARK_LABEL.into(),
    }
}

/// Many values with long labels, and a long y label (two lines at the small sizes).
pub fn crowded(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
    let cells = (0..40 * 30)
        .map(|k| {
            let mut c = done(k % 40, k / 40, if k % 3 == 0 { "bouncing" } else { "sticking" }, true);
            c.value = Some(1000.0 + k as f64);
            c
        })
        .collect();
    OutcomeMapFigure {
        title: "Collision outcomes: crowded (sweep 3)".into(),
        subtitle: "1200 of 1200 points computed".into(),
        x: axis((0..40).map(|k| 12345.0 + 1000.0 * k as f64).collect(), "compressive strength Σ₀ [Pa]"),
        y: Some(axis((0..30).map(|k| 1.5e-5 * (k + 1) as f64).collect(), "simulated time after contact t_end [s]")),
        cells,
        boundaries: Vec::new(),
        width,
        height,
        colouring,
        marks: Vec::new(),
        mark_label: DEFAULT_MARK_LABEL.into(),
    }
}

pub fn one_axis(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
    let mut fig = figure((0..20).map(|i| done(i, 0, "sticking", i % 4 != 0)).collect(), 20, None);
    for (k, c) in fig.cells.iter_mut().enumerate() {
        c.value = Some(0.05 * k as f64);
    }
    fig.title = "Collision outcomes: one axis with a long name for a narrow figure (sweep 4)".into();
    (fig.width, fig.height, fig.colouring) = (width, height, colouring);
    fig
}

/// The strength map as refinement leaves it: Σ₀ × T₀ from 200 to 2·10⁵ Pa on log axes
/// drawn at level 1 (13 × 13 values, 2 per initial step), the initial grid's 49 points
/// as cells of 2 × 2 under the refined points (some not computed yet), and the study's
/// five runs marked.
pub fn refined(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
    let initial: [f64; 7] = [200.0, 600.0, 2000.0, 6000.0, 20000.0, 60000.0, 200000.0];
    let values: Vec<f64> = (0..13)
        .map(|i| if i % 2 == 0 { initial[i / 2] } else { (initial[i / 2] * initial[i / 2 + 1]).sqrt() })
        .collect();
    let lattice = |label: &str| MapAxis { label: label.into(), values: values.clone(), tick_stride: 2, log: true };
    let classes = ["sticking", "bouncing", "fragmentation", "at_rest_without_sticking"];
    let mut cells = Vec::new();
    for ix in (0..13).step_by(2) {
        for iy in (0..13).step_by(2) {
            let mut c = done(ix, iy, classes[(ix / 2 + iy / 4) % 4], (ix + iy) % 6 != 0);
            c.span = [2, 2];
            c.value = Some(1e-3 * (1 + ix + 13 * iy) as f64);
            cells.push(c);
        }
    }
    for (ix, iy) in [(1, 0), (1, 1), (0, 1), (3, 4), (3, 5), (2, 5), (4, 5), (5, 6), (7, 8), (8, 7)] {
        let state =
            if ix == 3 { PointState::Pending } else { PointState::Done { class: "erosion".into(), settled: true } };
        cells.push(MapCell { ix, iy, state, span: [1, 1], value: Some(0.5) });
    }
    OutcomeMapFigure {
        title: "Collision outcomes: strength map: Σ₀ × T₀, head-on at 10 m/s (sweep 1)".into(),
        subtitle: "58 of 59 points computed".into(),
        x: lattice("compressive strength Σ₀ [Pa]"),
        y: Some(lattice("tensile strength T₀ [Pa]")),
        cells,
        boundaries: Vec::new(),
        width,
        height,
        colouring,
        marks: vec![[600.0, 6000.0], [600.0, 600.0], [6000.0, 6000.0], [60000.0, 6000.0], [60000.0, 60000.0]],
        mark_label: "study runs (Σ₀/T₀ as in the paper)".into(),
    }
}

/// Marks on the corners of the study map and a label of the longest length allowed.
pub fn study_marked(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
    let mut fig = study(colouring, width, height);
    fig.marks = vec![[0.1, 0.0], [50.0, 0.9], [0.1, 0.9], [50.0, 0.0], [0.7, 0.4]];
    fig.mark_label = "the runs of the study that this sweep reproduces, at their published values".into();
    assert!(fig.mark_label.chars().count() <= 80);
    fig
}

pub const PAPER_SIZES: [(u32, u32); 5] = [(MIN_WIDTH, MIN_HEIGHT), (340, 255), (400, 300), (640, 480), (1200, 900)];

pub fn colourings() -> Vec<Colouring> {
    vec![
        Colouring::Class,
        Colouring::Scale(q_scale()),
        Colouring::Scale(ColourScale { label: "remnant density ρ [kg/m³]".into(), log: false, range: None }),
        Colouring::Scale(ColourScale { label: "largest remnant M₁/M".into(), log: false, range: Some((0.0, 1.0)) }),
    ]
}

pub fn all_figures() -> Vec<OutcomeMapFigure> {
    let mut out = Vec::new();
    for (w, h) in PAPER_SIZES {
        for c in colourings() {
            out.push(study(c.clone(), w, h));
            out.push(crowded(c.clone(), w, h));
            out.push(refined(c.clone(), w, h));
            out.push(study_marked(c.clone(), w, h));
            let mut row = one_axis(c, w, h);
            row.marks = vec![[0.0, 0.0], [95.0, 0.0], [12.5, 0.0]];
            out.push(row);
        }
    }
    out
}
