//! The outcome map of a sweep as a figure: a grid over two sweep axes, one cell per grid
//! point coloured by its outcome class (or by a quantity such as Q on the viridis map, with
//! a colour bar), with failed, not yet computed and unsettled points marked, axis labels, a
//! legend and a title. SVG (vector, for papers) or PNG, from 320 × 240 pixels up.
//!
//! This module owns the figure's description ([`OutcomeMapFigure`]) and its rendering;
//! [`palette`] the class colours, [`scale`] the colour scales of quantities, [`layout`]
//! where everything goes (type, ticks and legend scale with the size), and `draw` the
//! drawing of a laid-out figure with plotters.

mod draw;
mod layout;
pub mod palette;
pub mod scale;

use plotters::prelude::*;

pub use layout::{
    layout, text_width, Align, BarTick, ColourBar, Layout, LegendEntry, LegendPlace, Mark, MarkRing, Rect, TextBox,
    NO_VALUE_LABEL, NO_VALUE_RGB,
};
pub use palette::{
    class_colour, class_style, fallback_colour, ClassStyle, CLASS_STYLES, FAILED, FALLBACK, PALETTE, PENDING,
    STATE_STYLES,
};
pub use scale::{cell_colour, ColourScale, Colouring, ScaleLimits};

use crate::{OutputError, Result};

/// One axis of the map: its label (with units) and its values, in grid order.
#[derive(Clone, Debug, PartialEq)]
pub struct MapAxis {
    /// Axis label, with units.
    pub label: String,
    /// The swept values, one column (or row) of cells each.
    pub values: Vec<f64>,
    /// Label every n-th value (a refined axis labels the values of its initial grid);
    /// 0 picks a stride that fits.
    pub tick_stride: usize,
    /// The axis's scale: between two neighbouring values (which are drawn one cell apart)
    /// a value lies in proportion to its logarithm (`true`) or to itself.
    pub log: bool,
}

impl MapAxis {
    /// Where value `v` lies along the axis, in value indices: `i` at `values[i]` (the
    /// centre of that column or row of cells), fractional between two neighbouring values,
    /// interpolated in the axis's scale; `None` outside the values (or not finite).
    pub fn position(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        let close = |a: f64| a == v || (a - v).abs() <= 1e-9 * a.abs().max(v.abs());
        if let Some(i) = self.values.iter().position(|&a| close(a)) {
            return Some(i as f64);
        }
        let f = |x: f64| if self.log { x.ln() } else { x };
        self.values.windows(2).enumerate().find_map(|(i, w)| {
            let (a, b) = (w[0], w[1]);
            let inside = a.min(b) < v && v < a.max(b) && (!self.log || a.min(b) > 0.0);
            inside.then(|| i as f64 + (f(v) - f(a)) / (f(b) - f(a)))
        })
    }

    /// The smallest and the largest value.
    pub fn range(&self) -> (f64, f64) {
        self.values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)))
    }
}

/// What is known about one grid point.
#[derive(Clone, Debug, PartialEq)]
pub enum PointState {
    /// A result: its class, and whether the bodies had settled by the end of the run.
    Done {
        /// The outcome class's name, as results store it (`OutcomeClass::as_str`).
        class: String,
        /// Whether the outcome had settled (unsettled cells are marked with a ring).
        settled: bool,
    },
    /// The run failed: no outcome (a black cell with a white ×).
    Failed,
    /// Pending, running or cancelled: no result.
    Pending,
}

/// The cell of one grid point.
#[derive(Clone, Debug, PartialEq)]
pub struct MapCell {
    /// Index of the point's value along x.
    pub ix: usize,
    /// Index of its value along y; 0 for a one-axis map.
    pub iy: usize,
    /// What is known about the point.
    pub state: PointState,
    /// Sides of its box in index units along x and y, centred on the point: 1 on a regular
    /// grid; on a refined map the cell of a coarser level covers the finer points' places
    /// along each refined axis (an axis that is not refined keeps 1), and those are drawn
    /// over it.
    pub span: [u32; 2],
    /// The point's value of the quantity a [`Colouring::Scale`] colours by (ignored when
    /// colouring by class).
    pub value: Option<f64>,
}

/// A whole figure.
#[derive(Clone, Debug)]
pub struct OutcomeMapFigure {
    /// First line of the caption.
    pub title: String,
    /// Second line, e.g. the values of the axes held fixed.
    pub subtitle: String,
    /// The horizontal axis.
    pub x: MapAxis,
    /// `None` for a map over one axis (a single row).
    pub y: Option<MapAxis>,
    /// The cells of the grid points; a point without one is left blank.
    pub cells: Vec<MapCell>,
    /// Boundaries between classes, as line segments in index space (a point's centre at
    /// `(ix + 0.5, iy + 0.5)`).
    pub boundaries: Vec<[(f64, f64); 2]>,
    /// Figure width in pixels, [`MIN_WIDTH`] to 4000.
    pub width: u32,
    /// Figure height in pixels, [`MIN_HEIGHT`] to 4000.
    pub height: u32,
    /// What the cells' colours show.
    pub colouring: Colouring,
    /// Reference points to ring, in axis values `[x, y]` (`y` is ignored on a map over one
    /// axis); each must lie within both axes' values.
    pub marks: Vec<[f64; 2]>,
    /// The legend text of the marks (one entry, when there are marks).
    pub mark_label: String,
}

/// The legend text of marks when none is given.
pub const DEFAULT_MARK_LABEL: &str = "marked points";

impl OutcomeMapFigure {
    /// Where mark `m` lies in value indices (`[x, y]`, y 0 on a one-axis map); `None` if it
    /// is outside an axis's values.
    pub fn mark_position(&self, m: [f64; 2]) -> Option<[f64; 2]> {
        let x = self.x.position(m[0])?;
        let y = match &self.y {
            Some(y) => y.position(m[1])?,
            None => 0.0,
        };
        Some([x, y])
    }

    fn check(&self) -> Result<()> {
        if !(MIN_WIDTH..=4000).contains(&self.width) || !(MIN_HEIGHT..=4000).contains(&self.height) {
            return Err(OutputError::Invalid(format!(
                "figure must be {MIN_WIDTH} to 4000 × {MIN_HEIGHT} to 4000 pixels"
            )));
        }
        let ny = self.y.as_ref().map_or(1, |y| y.values.len());
        if self.x.values.is_empty() || ny == 0 {
            return Err(OutputError::Invalid("an outcome map needs at least one value per axis".into()));
        }
        if let Some(c) = self.cells.iter().find(|c| c.ix >= self.x.values.len() || c.iy >= ny) {
            return Err(OutputError::Invalid(format!("cell ({}, {}) is outside the grid", c.ix, c.iy)));
        }
        if let Some(m) = self.marks.iter().find(|m| self.mark_position(**m).is_none()) {
            return Err(OutputError::Invalid(format!("mark ({}, {}) is outside the axes' values", m[0], m[1])));
        }
        Ok(())
    }
}

/// The figure as an SVG document.
pub fn render_outcome_map_svg(fig: &OutcomeMapFigure) -> Result<String> {
    let lay = layout(fig)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (fig.width, fig.height)).into_drawing_area();
        draw::draw(&root, fig, &lay, draw::SVG_TEXT_DROP, false)
            .map_err(|e| OutputError::draw("outcome map (SVG)", e))?;
        root.present().map_err(|e| OutputError::draw("outcome map (SVG)", e))?;
    }
    Ok(svg)
}

/// The figure as PNG bytes.
pub fn render_outcome_map_png(fig: &OutcomeMapFigure) -> Result<Vec<u8>> {
    let lay = layout(fig)?;
    let (w, h) = (fig.width, fig.height);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw::draw(&root, fig, &lay, draw::PNG_TEXT_DROP, true)
            .map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
        root.present().map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
    }
    let mut png = Vec::new();
    use image::ImageEncoder as _;
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
    Ok(png)
}

/// The smallest figure accepted: below a paper column (85 mm at 100 dpi is 340 × 255),
/// where the layout still fits title, ticks and legend.
pub const MIN_WIDTH: u32 = 320;
/// See [`MIN_WIDTH`].
pub const MIN_HEIGHT: u32 = 240;

/// Tick label of an axis value: at most four significant digits, no trailing zeros, so
/// that 0.30000000000000004 from a linear range reads 0.3.
pub fn format_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((s.as_str(), "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return format!("{m}e{e}");
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Every how many of `n` values to label, with labels `label` pixels long on an axis of
/// `span` pixels: a multiple of the axis's own stride (refined axes label their coarse
/// values), so that labels are at least `label` apart.
pub fn tick_stride(n: usize, label: u32, span: u32, axis_stride: usize) -> usize {
    let base = axis_stride.max(1);
    let per_value = span as f64 / n.max(1) as f64;
    let needed = (label as f64 / per_value).ceil().max(1.0) as usize;
    needed.div_ceil(base) * base
}
