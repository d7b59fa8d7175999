//! The outcome map of a sweep as a figure: a grid over two sweep axes, one cell per grid
//! point coloured by its outcome class (or by a quantity such as Q on the viridis map, with
//! a colour bar), with failed, not yet computed and unsettled points marked, axis labels, a
//! legend and a title. SVG (vector, for papers) or PNG, from 320 × 240 pixels up: the
//! [`layout`] scales type, ticks and legend with the size (see `outcome_map/layout.rs`).
//!
//! The class colours are the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal
//! Design"), which stays distinguishable under the common colour-vision deficiencies.
//! [`PALETTE`] is the one table of them: the service hands it to the dashboard, so the
//! browser and the figures agree.

mod layout;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

pub use layout::{
    layout, text_width, Align, BarTick, ColourBar, Layout, LegendEntry, LegendPlace, Mark, MarkRing, Rect, TextBox,
    NO_VALUE_LABEL, NO_VALUE_RGB,
};

use crate::colour::viridis;
use crate::font::FAMILY;
use crate::{OutputError, Result};

/// How one outcome class is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClassStyle {
    /// The class string (or its stem, see [`class_style`]).
    pub key: &'static str,
    /// Legend text.
    pub label: &'static str,
    pub rgb: [u8; 3],
}

/// Class colours, in legend order. `unsettled`, `failed` and `pending` are states of a
/// point rather than physics, and have their own entries so that every cell has a colour.
pub const PALETTE: &[ClassStyle] = &[
    ClassStyle { key: "sticking", label: "sticking", rgb: [0, 114, 178] },
    ClassStyle { key: "at_rest", label: "at rest, no sticking", rgb: [0, 158, 115] },
    ClassStyle { key: "bouncing", label: "bouncing", rgb: [230, 159, 0] },
    ClassStyle { key: "mass_transfer", label: "mass transfer", rgb: [86, 180, 233] },
    ClassStyle { key: "fragmentation", label: "fragmentation", rgb: [213, 94, 0] },
    ClassStyle { key: "erosion", label: "erosion", rgb: [204, 121, 167] },
    ClassStyle { key: "not_a_collision", label: "not a collision", rgb: [153, 153, 153] },
    ClassStyle { key: "unresolved", label: "collision not over", rgb: [196, 196, 196] },
    ClassStyle { key: "unsettled", label: "unsettled", rgb: [240, 228, 66] },
    ClassStyle { key: "failed", label: "failed", rgb: [0, 0, 0] },
    ClassStyle { key: "pending", label: "not computed (yet)", rgb: [235, 235, 235] },
];

/// Colours for class strings that are in no table entry (a classifier newer than this
/// table): two of the Okabe–Ito colours (shared with rarer classes above), chosen by a
/// byte sum so that a class keeps its colour across figures and in the browser
/// (`crates/service/ui/app.js` does the same).
pub const FALLBACK: [[u8; 3]; 2] = [[86, 180, 233], [204, 121, 167]];

/// The style of a class string: its own entry, else the entry it starts with
/// (`at_rest_without_sticking` → `at_rest`), else the one it ends with
/// (`partial_sticking` → `sticking`); `None` for an unknown class.
pub fn class_style(class: &str) -> Option<&'static ClassStyle> {
    PALETTE
        .iter()
        .find(|s| s.key == class)
        .or_else(|| PALETTE.iter().find(|s| class.starts_with(&format!("{}_", s.key))))
        .or_else(|| PALETTE.iter().find(|s| class.ends_with(&format!("_{}", s.key))))
}

/// The colour of a class string, with the [`FALLBACK`] for unknown ones.
pub fn class_colour(class: &str) -> [u8; 3] {
    class_style(class).map_or_else(|| fallback_colour(class), |s| s.rgb)
}

pub(crate) fn fallback_colour(class: &str) -> [u8; 3] {
    let sum: u32 = class.bytes().map(u32::from).sum();
    FALLBACK[(sum % FALLBACK.len() as u32) as usize]
}

/// One axis of the map: its label (with units) and its values, in grid order.
#[derive(Clone, Debug, PartialEq)]
pub struct MapAxis {
    pub label: String,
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
        class: String,
        settled: bool,
    },
    Failed,
    /// Pending, running or cancelled: no result.
    Pending,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MapCell {
    pub ix: usize,
    /// 0 for a one-axis map.
    pub iy: usize,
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

/// What the cells' colours show.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Colouring {
    /// The outcome class, in the [`PALETTE`], with a legend of the classes present.
    #[default]
    Class,
    /// A quantity on the viridis map, with a colour bar; failed and not computed points keep
    /// their class-figure colours, computed points without a value are white.
    Scale(ColourScale),
}

/// A continuous colour scale, as the dashboard's: viridis over the values shown (or a fixed
/// range), linear or logarithmic.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourScale {
    /// The quantity with its unit, on the colour bar.
    pub label: String,
    pub log: bool,
    /// Fixed limits (M₁/M: 0 to 1); `None`: the smallest to the largest value shown.
    pub range: Option<(f64, f64)>,
}

/// The limits of a scale over the values shown, in scale units (log₁₀ of the value on a
/// log scale). A single value spans one unit from it, as on the dashboard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleLimits {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl ColourScale {
    /// Whether a point's value can be drawn on this scale (finite, and positive on a log scale).
    pub fn has_value(&self, v: Option<f64>) -> bool {
        v.is_some_and(|v| v.is_finite() && (!self.log || v > 0.0))
    }

    /// The limits over `values` (those without a place on the scale are left out); `None`
    /// when none is left and the range is not fixed.
    pub fn limits(&self, values: impl IntoIterator<Item = f64>) -> Option<ScaleLimits> {
        let (lo, hi) = match self.range {
            Some(r) => r,
            None => values.into_iter().filter(|v| self.has_value(Some(*v))).fold(None, |acc, v| match acc {
                None => Some((v, v)),
                Some((lo, hi)) => Some((f64::min(lo, v), f64::max(hi, v))),
            })?,
        };
        let f = |v: f64| if self.log { v.log10() } else { v };
        let (lo, hi) = (f(lo), f(hi));
        Some(ScaleLimits { lo, hi: if hi > lo { hi } else { lo + 1.0 }, log: self.log })
    }
}

impl ScaleLimits {
    /// Where `v` lies between the limits, 0 to 1 inside them.
    pub fn position(&self, v: f64) -> f64 {
        let f = if self.log { v.log10() } else { v };
        (f - self.lo) / (self.hi - self.lo)
    }

    /// The colour of `v` (viridis of its position, clamped to the ends).
    pub fn colour(&self, v: f64) -> [u8; 3] {
        viridis(self.position(v))
    }
}

/// A whole figure.
#[derive(Clone, Debug)]
pub struct OutcomeMapFigure {
    pub title: String,
    /// Second line, e.g. the values of the axes held fixed.
    pub subtitle: String,
    pub x: MapAxis,
    /// `None` for a map over one axis (a single row).
    pub y: Option<MapAxis>,
    pub cells: Vec<MapCell>,
    /// Boundaries between classes, as line segments in index space (a point's centre at
    /// `(ix + 0.5, iy + 0.5)`).
    pub boundaries: Vec<[(f64, f64); 2]>,
    pub width: u32,
    pub height: u32,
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
        draw(&root, fig, &lay, SVG_TEXT_DROP, false).map_err(|e| OutputError::draw("outcome map (SVG)", e))?;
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
        draw(&root, fig, &lay, PNG_TEXT_DROP, true).map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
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

/// Where a text line's anchor goes below the top of its box, in font sizes: plotters puts
/// the bitmap font's baseline half a size below the anchor and the SVG baseline 0.76 em
/// (0.61 sizes) below it, so that in both the ink lies in the box (see [`TextBox`]).
const PNG_TEXT_DROP: f64 = 0.22;
const SVG_TEXT_DROP: f64 = 0.10;

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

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

/// The colour of a cell: its class, or its value on the scale (`limits`); failed and not
/// computed points as in the class figure, computed points without a value white.
pub fn cell_colour(fig: &OutcomeMapFigure, limits: Option<&ScaleLimits>, c: &MapCell) -> [u8; 3] {
    match (&c.state, &fig.colouring) {
        (PointState::Failed, _) => PALETTE[PALETTE.len() - 2].rgb,
        (PointState::Pending, _) => PALETTE[PALETTE.len() - 1].rgb,
        (PointState::Done { class, .. }, Colouring::Class) => class_colour(class),
        (PointState::Done { .. }, Colouring::Scale(scale)) => match (limits, c.value) {
            (Some(l), Some(v)) if scale.has_value(Some(v)) => l.colour(v),
            _ => NO_VALUE_RGB,
        },
    }
}

type DrawResult<DB> = std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A filled box of pixels `[x0, x1) × [y0, y1)` (as plotters fills, in PNG and SVG alike;
/// outlines include both corners).
fn fill<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: Rect, c: [u8; 3]) -> DrawResult<DB> {
    if r.x1 > r.x0 && r.y1 > r.y0 {
        root.draw(&Rectangle::new([(r.x0, r.y0), (r.x1, r.y1)], rgb(c).filled()))?;
    }
    Ok(())
}

fn line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: (i32, i32),
    b: (i32, i32),
    c: RGBColor,
    w: u32,
) -> DrawResult<DB> {
    root.draw(&PathElement::new(vec![a, b], c.stroke_width(w)))
}

/// An open black ring of line width `w` centred on radius `r` round the middle of pixel
/// `at`, lined by a white halo `halo` pixels wide either side, so that it shows on every cell
/// colour and leaves the colour inside it to be seen. Circles in an SVG; in a bitmap drawn
/// pixel by pixel with 4 × 4 samples (plotters' thick circles leave seams and blend a thin
/// halo away).
fn ring<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    r: i32,
    w: i32,
    halo: f64,
    raster: bool,
) -> DrawResult<DB> {
    let (r, w) = (r.max(1), w.max(1));
    if !raster {
        let outer = w as u32 + (2.0 * halo).round() as u32;
        root.draw(&Circle::new(at, r as u32, WHITE.stroke_width(outer)))?;
        return root.draw(&Circle::new(at, r as u32, BLACK.stroke_width(w as u32)));
    }
    const N: i32 = 4;
    let (cx, cy) = (at.0 as f64 + 0.5, at.1 as f64 + 0.5);
    let (radius, half) = (r as f64, w as f64 / 2.0);
    let reach = (radius + half + halo).ceil() as i32 + 1;
    for y in at.1 - reach..=at.1 + reach {
        for x in at.0 - reach..=at.0 + reach {
            let (mut black, mut inked) = (0, 0);
            for k in 0..N * N {
                let sx = x as f64 + ((k % N) as f64 + 0.5) / N as f64;
                let sy = y as f64 + ((k / N) as f64 + 0.5) / N as f64;
                let d = ((sx - cx).hypot(sy - cy) - radius).abs();
                black += i32::from(d <= half);
                inked += i32::from(d <= half + halo);
            }
            if inked > 0 {
                root.draw_pixel((x, y), &WHITE.mix(inked as f64 / (N * N) as f64))?;
            }
            if black > 0 {
                root.draw_pixel((x, y), &BLACK.mix(black as f64 / inked as f64))?;
            }
        }
    }
    Ok(())
}

fn draw_text<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &TextBox, drop: f64) -> DrawResult<DB> {
    let dy = (t.size as f64 * drop).round() as i32;
    let font = FontDesc::new(FontFamily::Name(FAMILY), t.size as f64, FontStyle::Normal);
    let (font, pos, h) = if t.vertical {
        (font.transform(FontTransform::Rotate270), (t.rect.x0 + dy, (t.rect.y0 + t.rect.y1) / 2), HPos::Center)
    } else {
        let (x, h) = match t.align {
            Align::Left => (t.rect.x0, HPos::Left),
            Align::Centre => ((t.rect.x0 + t.rect.x1) / 2, HPos::Center),
            Align::Right => (t.rect.x1, HPos::Right),
        };
        (font, (x, t.rect.y0 + dy), h)
    };
    let colour = rgb(t.rgb);
    let style = TextStyle::from(font).pos(Pos::new(h, VPos::Top)).color(&colour);
    root.draw(&Text::new(t.text.clone(), pos, style))
}

/// The figure; `raster` for a bitmap (marks' rings are then drawn pixel by pixel).
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &OutcomeMapFigure,
    lay: &Layout,
    drop: f64,
    raster: bool,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let p = lay.plot;
    let (px, py) = (|x: f64| lay.px(x), |y: f64| lay.py(y));
    let cell_px = lay.cell_px();
    let refined = fig.cells.iter().any(|c| c.span.iter().any(|&k| k > 1));
    // White gaps between cells, so neighbours of one colour still read as separate points
    // (none where cells are only a few pixels).
    let gap = if cell_px < 6.0 {
        0
    } else if refined || cell_px < 16.0 {
        1
    } else {
        2
    };
    let limits = lay.colour_bar.as_ref().and_then(|b| b.limits);
    // Coarse cells first: finer points are drawn over the part of them they refine.
    let mut order: Vec<&MapCell> = fig.cells.iter().collect();
    order.sort_by_key(|c| std::cmp::Reverse(c.span[0].max(1) as u64 * c.span[1].max(1) as u64));
    for c in &order {
        let r = lay.cell_box(c);
        fill(root, r, [255, 255, 255])?;
        let inner = Rect::new(r.x0 + gap / 2, r.y0 + gap / 2, r.x1 - (gap - gap / 2), r.y1 - (gap - gap / 2));
        fill(root, inner, cell_colour(fig, limits.as_ref(), c))?;
    }
    let s = lay.tick_size;
    let heavy = (s / 5).max(2);
    for b in &fig.boundaries {
        line(root, (px(b[0].0), py(b[0].1)), (px(b[1].0), py(b[1].1)), BLACK, heavy)?;
    }
    // Marks: × on failed points, a ring on unsettled ones.
    for c in &fig.cells {
        let r = lay.state_mark_radius(c, fig.y.is_none());
        let at = lay.cell_centre(c);
        match &c.state {
            PointState::Failed => {
                line(root, (at.0 - r, at.1 - r), (at.0 + r, at.1 + r), WHITE, heavy)?;
                line(root, (at.0 - r, at.1 + r), (at.0 + r, at.1 - r), WHITE, heavy)?;
            }
            PointState::Done { settled: false, .. } => {
                root.draw(&Circle::new(at, r, WHITE.filled()))?;
                root.draw(&Circle::new(at, r, BLACK.stroke_width((s / 8).max(1))))?;
            }
            _ => {}
        }
    }
    // Reference points (`marks`): open rings over everything on the plot.
    for m in &lay.marks {
        ring(root, m.centre, m.radius, m.width, MarkRing::HALO, raster)?;
    }

    // Axis lines and tick marks, just outside the plot.
    line(root, (p.x0 - 1, p.y1), (p.x1, p.y1), BLACK, 1)?;
    if fig.y.is_some() {
        line(root, (p.x0 - 1, p.y0), (p.x0 - 1, p.y1), BLACK, 1)?;
    }
    for (i, _) in &lay.x_ticks {
        let x = px(*i as f64 + 0.5);
        line(root, (x, p.y1), (x, p.y1 + lay.tick_len), BLACK, 1)?;
    }
    for (j, _) in &lay.y_ticks {
        let y = py(*j as f64 + 0.5);
        line(root, (p.x0 - 1 - lay.tick_len, y), (p.x0 - 1, y), BLACK, 1)?;
    }

    // Legend: swatches (marked like the cells) or the colour bar.
    let grey = RGBColor(120, 120, 120);
    for e in &lay.entries {
        let sw = e.swatch;
        let centre = ((sw.x0 + sw.x1) / 2, (sw.y0 + sw.y1) / 2);
        match e.mark {
            Mark::Target => {
                // On a grey swatch, so that the halo and the open middle show as on a cell.
                fill(root, sw, e.rgb)?;
                let w = (sw.height() / 10).max(2);
                ring(root, centre, sw.height() / 2 - w / 2 - 1, w, 1.0, raster)?;
            }
            Mark::Ring => {
                let r = sw.height() / 2;
                root.draw(&Circle::new(centre, r, WHITE.filled()))?;
                root.draw(&Circle::new(centre, r, BLACK.stroke_width((s / 8).max(1))))?;
            }
            mark => {
                fill(root, sw, e.rgb)?;
                root.draw(&Rectangle::new([(sw.x0, sw.y0), (sw.x1 - 1, sw.y1 - 1)], grey.stroke_width(1)))?;
                if mark == Mark::Cross {
                    let r = sw.height() / 3;
                    let w = (s / 8).max(1);
                    line(root, (centre.0 - r, centre.1 - r), (centre.0 + r, centre.1 + r), WHITE, w)?;
                    line(root, (centre.0 - r, centre.1 + r), (centre.0 + r, centre.1 - r), WHITE, w)?;
                }
            }
        }
    }
    if let Some(bar) = &lay.colour_bar {
        let b = bar.bar;
        if bar.horizontal {
            let n = (b.width() - 1).max(1) as f64;
            for x in b.x0..b.x1 {
                fill(root, Rect::new(x, b.y0, x + 1, b.y1), viridis((x - b.x0) as f64 / n))?;
            }
        } else {
            let n = (b.height() - 1).max(1) as f64;
            for y in b.y0..b.y1 {
                fill(root, Rect::new(b.x0, y, b.x1, y + 1), viridis((b.y1 - 1 - y) as f64 / n))?;
            }
        }
        root.draw(&Rectangle::new([(b.x0, b.y0), (b.x1 - 1, b.y1 - 1)], grey.stroke_width(1)))?;
        for t in &bar.ticks {
            line(root, t.from, t.to, BLACK, 1)?;
        }
    }
    for t in lay.texts() {
        draw_text(root, t, drop)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_strings_find_their_colours() {
        assert_eq!(class_colour("sticking"), [0, 114, 178]);
        assert_eq!(class_colour("at_rest_without_sticking"), class_colour("at_rest"));
        assert_eq!(class_colour("partial_sticking"), class_colour("sticking"));
        assert_eq!(class_colour("bouncing_with_mass_transfer"), class_colour("bouncing"));
        let unknown = class_colour("something_new");
        assert!(FALLBACK.contains(&unknown));
        assert_eq!(unknown, class_colour("something_new"), "stable");
    }

    #[test]
    fn palette_colours_are_distinct() {
        for (i, a) in PALETTE.iter().enumerate() {
            for b in &PALETTE[i + 1..] {
                assert_ne!(a.rgb, b.rgb, "{} and {} share a colour", a.key, b.key);
            }
        }
    }

    fn axis(values: Vec<f64>, label: &str) -> MapAxis {
        MapAxis { label: label.into(), values, tick_stride: 0, log: false }
    }

    fn figure(cells: Vec<MapCell>, nx: usize, ny: Option<usize>) -> OutcomeMapFigure {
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

    fn done(ix: usize, iy: usize, class: &str, settled: bool) -> MapCell {
        MapCell { ix, iy, state: PointState::Done { class: class.into(), settled }, span: [1, 1], value: None }
    }

    fn q_scale() -> ColourScale {
        ColourScale { label: "Q = E_kin,end / E_kin,start".into(), log: true, range: None }
    }

    /// A study-sized map: 9 speeds × 7 impact parameters, every state and a mix of classes,
    /// Q from 10⁻³ to 0.8, a long sweep name and three fixed axes in the subtitle.
    fn study(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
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
            x: MapAxis {
                log: true,
                ..axis(vec![0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0], "impact speed v [m/s]")
            },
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
    fn crowded(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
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

    fn one_axis(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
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
    fn refined(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
        let initial: [f64; 7] = [200.0, 600.0, 2000.0, 6000.0, 20000.0, 60000.0, 200000.0];
        let values: Vec<f64> = (0..13)
            .map(|i| if i % 2 == 0 { initial[i / 2] } else { (initial[i / 2] * initial[i / 2 + 1]).sqrt() })
            .collect();
        let lattice = |label: &str| MapAxis { label: label.into(), values: values.clone(), tick_stride: 2, log: true };
        let classes = ["sticking", "bouncing", "fragmentation", "at_rest"];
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
    fn study_marked(colouring: Colouring, width: u32, height: u32) -> OutcomeMapFigure {
        let mut fig = study(colouring, width, height);
        fig.marks = vec![[0.1, 0.0], [50.0, 0.9], [0.1, 0.9], [50.0, 0.0], [0.7, 0.4]];
        fig.mark_label = "the runs of the study that this sweep reproduces, at their published values".into();
        assert!(fig.mark_label.chars().count() <= 80);
        fig
    }

    const PAPER_SIZES: [(u32, u32); 5] = [(MIN_WIDTH, MIN_HEIGHT), (340, 255), (400, 300), (640, 480), (1200, 900)];

    fn colourings() -> Vec<Colouring> {
        vec![
            Colouring::Class,
            Colouring::Scale(q_scale()),
            Colouring::Scale(ColourScale { label: "remnant density ρ [kg/m³]".into(), log: false, range: None }),
            Colouring::Scale(ColourScale {
                label: "largest remnant M₁/M".into(), log: false, range: Some((0.0, 1.0))
            }),
        ]
    }

    fn all_figures() -> Vec<OutcomeMapFigure> {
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

    /// Issue 18 §5: at a paper column (340 × 255) up to 1200 × 900, nothing overlaps and
    /// nothing is cut: every text inside the figure, no two texts (tick labels included)
    /// sharing a pixel, none on the plot, the legend off the plot and inside the figure.
    #[test]
    fn layout_keeps_everything_apart_at_paper_sizes() {
        for fig in all_figures() {
            let lay = layout(&fig).unwrap();
            let what = format!("{} × {}, {:?}, {:?}", fig.width, fig.height, fig.title, fig.colouring);
            let frame = lay.frame();
            for t in &lay.title {
                assert!(frame.contains(&t.rect), "{what}: title {t:?} is cut");
            }
            let texts = lay.texts();
            for (i, a) in texts.iter().enumerate() {
                assert!(frame.contains(&a.rect), "{what}: {a:?} is outside the figure");
                assert!(!a.rect.overlaps(&lay.plot), "{what}: {a:?} is on the plot {:?}", lay.plot);
                assert!(a.size >= 10, "{what}: {a:?} is too small to read");
                for b in &texts[i + 1..] {
                    assert!(!a.rect.overlaps(&b.rect), "{what}: {a:?} overlaps {b:?}");
                }
            }
            for pair in lay.x_ticks.windows(2) {
                assert!(pair[0].1.rect.x1 < pair[1].1.rect.x0, "{what}: x tick labels touch: {pair:?}");
            }
            assert!(!lay.legend.overlaps(&lay.plot), "{what}: legend {:?} on the plot {:?}", lay.legend, lay.plot);
            assert!(frame.contains(&lay.legend), "{what}: legend {:?} cut", lay.legend);
            for e in &lay.entries {
                assert!(lay.legend.contains(&e.swatch) && lay.legend.contains(&e.text.rect), "{what}: {e:?}");
                assert!(e.more.iter().all(|t| lay.legend.contains(&t.rect)), "{what}: {e:?}");
                assert!(!e.swatch.overlaps(&lay.plot));
                for t in &texts {
                    assert!(!e.swatch.overlaps(&t.rect), "{what}: swatch {e:?} under {t:?}");
                }
            }
            if let Some(bar) = &lay.colour_bar {
                assert!(lay.legend.contains(&bar.bar) && !bar.bar.overlaps(&lay.plot), "{what}");
                assert!(!bar.ticks.is_empty(), "{what}: the colour bar has tick labels");
                for t in &texts {
                    assert!(!bar.bar.overlaps(&t.rect), "{what}: the colour bar is under {t:?}");
                }
            }
            // Marks: one ring each, inside the figure, under no text, with one legend entry.
            assert_eq!(lay.marks.len(), fig.marks.len(), "{what}");
            for m in &lay.marks {
                assert!(frame.contains(&m.bounds()) && !lay.legend.overlaps(&m.bounds()), "{what}: ring {m:?}");
                for t in &texts {
                    assert!(!m.bounds().overlaps(&t.rect), "{what}: ring {m:?} under {t:?}");
                }
            }
            let targets: Vec<&LegendEntry> = lay.entries.iter().filter(|e| e.mark == Mark::Target).collect();
            assert_eq!(targets.len(), usize::from(!fig.marks.is_empty()), "{what}");
            if let Some(e) = targets.first() {
                let text: Vec<&str> = std::iter::once(&e.text).chain(&e.more).map(|t| t.text.as_str()).collect();
                assert!(text.join(" ").starts_with(&fig.mark_label[..10]), "{what}: {text:?}");
            }
            // The map is still a map: labelled on both axes, cells of a few pixels at least.
            assert!(!lay.x_ticks.is_empty() && (fig.y.is_none() || !lay.y_ticks.is_empty()), "{what}");
            let rows = fig.y.as_ref().map_or(1, |y| y.values.len()) as i32;
            assert!(lay.plot.width() >= 80 && lay.plot.height() >= 10 * rows.min(6), "{what}: plot {:?}", lay.plot);
            assert!(!lay.x_desc.is_empty() && lay.title.len() <= 2, "{what}");
        }
    }

    /// The boxes are where the ink is: in the PNG every pixel that is not white lies on the
    /// plot (with its axis lines and tick marks), in a text box or in the legend.
    #[test]
    fn png_ink_stays_inside_the_layout_boxes() {
        for fig in all_figures().into_iter().step_by(2) {
            let lay = layout(&fig).unwrap();
            let img = image::load_from_memory(&render_outcome_map_png(&fig).unwrap()).unwrap().to_rgb8();
            assert_eq!(img.dimensions(), (fig.width, fig.height));
            let p = lay.plot;
            let mut allowed = vec![
                Rect::new(p.x0 - 2 - lay.tick_len, p.y0 - 1, p.x1 + 1, p.y1 + 1 + lay.tick_len),
                Rect::new(lay.legend.x0 - 1, lay.legend.y0 - 1, lay.legend.x1 + 1, lay.legend.y1 + 1),
            ];
            // A pixel of anti-aliasing along the line either side.
            allowed.extend(lay.marks.iter().map(MarkRing::bounds));
            allowed.extend(lay.texts().iter().map(|t| match t.vertical {
                false => Rect::new(t.rect.x0 - 1, t.rect.y0, t.rect.x1 + 1, t.rect.y1),
                true => Rect::new(t.rect.x0, t.rect.y0 - 1, t.rect.x1, t.rect.y1 + 1),
            }));
            let mut stray = Vec::new();
            for (x, y, px) in img.enumerate_pixels() {
                let at = Rect::new(x as i32, y as i32, x as i32 + 1, y as i32 + 1);
                if px.0 != [255, 255, 255] && !allowed.iter().any(|r| r.contains(&at)) {
                    stray.push((x, y));
                }
            }
            assert!(
                stray.is_empty(),
                "{} × {} {:?}: ink outside every box at {:?}",
                fig.width,
                fig.height,
                fig.title,
                &stray[..stray.len().min(20)]
            );
        }
    }

    /// Issue 19, item 6 (then at 640 × 480): a long title wraps or shrinks to fit, labels of
    /// many values thin out, and below the smallest size a figure is refused.
    #[test]
    fn titles_fit_and_labels_thin_out() {
        let mut fig = figure((0..20).map(|i| done(i, 0, "sticking", true)).collect(), 20, Some(1));
        fig.title = "study series 1 at low resolution: speed × impact parameter, 1000 particles".into();
        (fig.width, fig.height) = (340, 255);
        let lay = layout(&fig).unwrap();
        assert_eq!(lay.title.len(), 2, "wrapped: {:?}", lay.title);
        assert_eq!(lay.title.iter().map(|t| t.text.as_str()).collect::<Vec<_>>().join(" "), fig.title, "nothing cut");
        assert!(lay.x_ticks.len() < 20 && lay.x_ticks.len() >= 3, "{:?}", lay.x_ticks);
        let png = render_outcome_map_png(&fig).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        let inked = |x: u32| (0..lay.title[1].rect.y1 as u32).any(|y| img.get_pixel(x, y).0 != [255, 255, 255]);
        let columns: Vec<u32> = (0..img.width()).filter(|&x| inked(x)).collect();
        assert!(columns[0] > 4 && *columns.last().unwrap() < img.width() - 5, "title within the figure: {columns:?}");
        // A title too long for two lines ends in an ellipsis.
        fig.title = fig.title.repeat(4);
        let lay = layout(&fig).unwrap();
        assert_eq!(lay.title.len(), 2);
        assert!(lay.title[1].text.ends_with('…'), "{:?}", lay.title);
        // 20 labels 50 px wide on 300 px: every 4th, 60 px apart.
        assert_eq!(tick_stride(20, 50, 300, 0), 4);
        assert_eq!(tick_stride(20, 50, 300, 3), 6, "a multiple of a refined axis's stride");
        assert_eq!(tick_stride(3, 50, 900, 0), 1);
        fig.width = MIN_WIDTH - 1;
        assert!(render_outcome_map_png(&fig).is_err(), "below the smallest size");
    }

    /// Opened as an image: two cells side by side fill the plot's width in equal halves, in
    /// their class colours.
    #[test]
    fn png_cells_tile_the_plot() {
        let fig = figure(vec![done(0, 0, "sticking", true), done(1, 0, "fragmentation", false)], 2, None);
        let lay = layout(&fig).unwrap();
        let png = render_outcome_map_png(&fig).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (1100, 760));
        let columns_of = |c: [u8; 3]| -> Vec<u32> {
            (lay.plot.x0 as u32..lay.plot.x1 as u32)
                .filter(|&x| (lay.plot.y0 as u32..lay.plot.y1 as u32).any(|y| img.get_pixel(x, y).0 == c))
                .collect()
        };
        let a = columns_of(class_colour("sticking"));
        let b = columns_of(class_colour("fragmentation"));
        let (a0, a1, b0, b1) = (a[0], *a.last().unwrap(), b[0], *b.last().unwrap());
        assert!(a1 < b0 && b0 - a1 <= 4, "cells are adjacent: {a0}..{a1} then {b0}..{b1}");
        let (wa, wb) = (a1 - a0, b1 - b0);
        assert!(wa.abs_diff(wb) <= 3, "equal widths {wa} and {wb}");
        assert!(wa + wb + 8 >= lay.plot.width() as u32, "the two cells fill the plot: {wa} + {wb} of {:?}", lay.plot);
        assert!(lay.plot.width() > 700, "{:?}", lay.plot);
        // The centre of the unsettled cell is its white ring's inside; the settled one's is its colour.
        let centre = |x0: u32, x1: u32, c: [u8; 3]| {
            let x = (x0 + x1) / 2;
            let rows: Vec<u32> = (0..img.height()).filter(|&y| img.get_pixel(x0 + 2, y).0 == c).collect();
            img.get_pixel(x, (rows[0] + rows[rows.len() - 1]) / 2).0
        };
        assert_eq!(centre(a0, a1, class_colour("sticking")), class_colour("sticking"));
        assert_eq!(centre(b0, b1, class_colour("fragmentation")), [255, 255, 255], "the unsettled cell is ringed");
    }

    /// Marks go where their values are: at a cell's values on that cell's centre (a coarse
    /// cell of a refined map, drawn under finer ones, included), halfway in the logarithm
    /// between two values of a log axis halfway between their cells, halfway in the value
    /// on a linear axis; values outside an axis are refused.
    #[test]
    fn marks_land_where_their_values_are() {
        let centre = |r: Rect| ((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2);
        let near = |a: (i32, i32), b: (i32, i32)| (a.0 - b.0).abs() <= 1 && (a.1 - b.1).abs() <= 1;
        let mut fig = study(Colouring::Class, 1100, 760);
        let (x, y) = (fig.x.values.clone(), fig.y.as_ref().unwrap().values.clone());
        fig.marks = vec![[x[3], y[2]], [2f64.sqrt(), 0.225], [x[0], y[6]], [x[8], y[0]]];
        let lay = layout(&fig).unwrap();
        let cell = |ix: usize, iy: usize| fig.cells.iter().find(|c| (c.ix, c.iy) == (ix, iy)).unwrap();
        assert!(near(lay.marks[0].centre, centre(lay.cell_box(cell(3, 2)))), "{:?}", lay.marks[0]);
        assert_eq!(lay.marks[0].centre, lay.cell_centre(cell(3, 2)));
        // √2 is halfway in log between 1 and 2 (columns 3 and 4); 0.225 halfway between 0.15 and 0.3.
        let (a, b) = (lay.cell_centre(cell(3, 1)), lay.cell_centre(cell(4, 2)));
        let half = lay.marks[1].centre;
        assert!(
            (2 * half.0 - (a.0 + b.0)).abs() <= 2 && (2 * half.1 - (a.1 + b.1)).abs() <= 2,
            "{half:?}: {a:?} {b:?}"
        );
        assert!((fig.x.position(2f64.sqrt()).unwrap() - 3.5).abs() < 1e-12);
        assert!((fig.y.as_ref().unwrap().position(0.225).unwrap() - 1.5).abs() < 1e-12);
        // The corners' values are the corner cells' centres.
        assert_eq!(lay.marks[2].centre, lay.cell_centre(cell(0, 6)));
        assert_eq!(lay.marks[3].centre, lay.cell_centre(cell(8, 0)));

        // A refined map: the coarse point (600, 6000) is the centre of its 2 × 2 cell, a refined
        // one the centre of its own cell, and halfway in log between 600 and 1095 (the level-1
        // value after it) is halfway between their columns.
        let mut fig = refined(Colouring::Class, 1100, 760);
        let v = fig.x.values.clone();
        fig.marks = vec![[600.0, 6000.0], [v[3], v[5]], [(600.0 * v[3]).sqrt(), 6000.0]];
        let lay = layout(&fig).unwrap();
        let coarse = fig.cells.iter().find(|c| (c.ix, c.iy) == (2, 6)).unwrap();
        let box_ = lay.cell_box(coarse);
        assert_eq!(box_.width(), lay.px(3.5) - lay.px(1.5), "two columns wide");
        assert!(near(lay.marks[0].centre, centre(box_)), "{:?} in {box_:?}", lay.marks[0]);
        let fine = fig.cells.iter().find(|c| (c.ix, c.iy) == (3, 5)).unwrap();
        assert!(near(lay.marks[1].centre, centre(lay.cell_box(fine))), "{:?}", lay.marks[1]);
        let (a, b) = (lay.px(2.5), lay.px(3.5));
        assert!((2 * lay.marks[2].centre.0 - (a + b)).abs() <= 1, "{:?} between {a} and {b}", lay.marks[2]);
        // Spans are per axis: a cell coarse along x only is one row high.
        let wide = MapCell { span: [2, 1], ..coarse.clone() };
        assert_eq!(
            (lay.cell_box(&wide).width(), lay.cell_box(&wide).height()),
            (box_.width(), lay.py(6.0) - lay.py(7.0))
        );

        // Outside the values, or not a number: no place, and the figure is refused.
        assert_eq!(fig.x.position(199.0), None);
        assert_eq!(fig.x.position(f64::NAN), None);
        assert_eq!(fig.x.position(200_000.000_000_01), Some(12.0), "the ends, to rounding");
        assert_eq!(fig.x.range(), (200.0, 200_000.0));
        fig.marks.push([600.0, 3e5]);
        assert!(layout(&fig).is_err() && render_outcome_map_png(&fig).is_err());
    }

    /// In the PNG a mark is an open black ring with a white halo: the cell's colour at its
    /// centre and inside it, black on the ring, white just outside; the legend has one entry
    /// with the ring and the label (the default label when none is given).
    #[test]
    fn a_mark_is_a_ring_that_shows_the_cell_and_has_a_legend_entry() {
        for (w, h) in [(1100, 760), (340, 255)] {
            let mut fig = refined(Colouring::Class, w, h);
            fig.marks = vec![[20000.0, 600.0]];
            fig.mark_label = DEFAULT_MARK_LABEL.into();
            let lay = layout(&fig).unwrap();
            let m = lay.marks[0];
            let img = image::load_from_memory(&render_outcome_map_png(&fig).unwrap()).unwrap().to_rgb8();
            let at = |dx: i32, dy: i32| img.get_pixel((m.centre.0 + dx) as u32, (m.centre.1 + dy) as u32).0;
            let cell = fig.cells.iter().find(|c| (c.ix, c.iy) == (8, 2)).unwrap();
            let colour = cell_colour(&fig, None, cell);
            assert_eq!(at(0, 0), colour, "{w} × {h}: the cell's colour inside the ring");
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (r, out) = (m.radius, m.radius + m.width / 2 + 1);
                assert_eq!(at(dx * r, dy * r), [0, 0, 0], "{w} × {h}: black on the ring {m:?}");
                assert_eq!(at(dx * out, dy * out), [255, 255, 255], "{w} × {h}: the white halo {m:?}");
                let inside = m.radius - (m.width as f64 / 2.0 + MarkRing::HALO).ceil() as i32 - 1;
                assert_eq!(at(dx * inside, dy * inside), colour, "{w} × {h}: the colour inside {m:?}");
            }
            assert!(m.radius >= 6, "{w} × {h}: {m:?} is large enough to see");
            let e = lay.entries.last().unwrap();
            assert_eq!((e.mark, e.text.text.as_str()), (Mark::Target, DEFAULT_MARK_LABEL));
            let c = ((e.swatch.x0 + e.swatch.x1) / 2, (e.swatch.y0 + e.swatch.y1) / 2);
            let black = (0..e.swatch.height())
                .filter(|&dy| img.get_pixel(c.0 as u32, (e.swatch.y0 + dy) as u32).0 == [0, 0, 0])
                .count();
            assert!(black >= 2, "{w} × {h}: the legend's ring is drawn in {:?}", e.swatch);
            assert_eq!(img.get_pixel(c.0 as u32, c.1 as u32).0, e.rgb, "an open ring on the swatch's grey");
            assert_ne!(e.rgb, [255, 255, 255], "a swatch that shows the halo");
            let svg = render_outcome_map_svg(&fig).unwrap();
            assert!(svg.contains(DEFAULT_MARK_LABEL) && svg.contains("<circle"), "{w} × {h}");
        }
        // No marks, no entry.
        let lay = layout(&study(Colouring::Class, 1100, 760)).unwrap();
        assert!(lay.marks.is_empty() && lay.entries.iter().all(|e| e.mark != Mark::Target));
    }

    #[test]
    fn svg_has_labels_legend_and_colours() {
        let cells = vec![
            done(0, 0, "sticking", true),
            done(1, 0, "bouncing", true),
            MapCell { ix: 0, iy: 1, state: PointState::Failed, span: [1, 1], value: None },
            MapCell { ix: 1, iy: 1, state: PointState::Pending, span: [1, 1], value: None },
        ];
        let svg = render_outcome_map_svg(&figure(cells, 2, Some(2))).unwrap();
        for text in ["test map", "v [m/s]", "b [m]", "sticking", "bouncing", "failed", "not computed (yet)"] {
            assert!(svg.contains(text), "SVG lacks {text:?}");
        }
        for key in ["sticking", "bouncing"] {
            let c = class_colour(key);
            assert!(svg.to_uppercase().contains(&format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2])), "{key}");
        }
        let outside = figure(vec![done(2, 0, "sticking", true)], 2, None);
        assert!(render_outcome_map_svg(&outside).is_err(), "a cell outside the grid is refused");
    }

    /// Coloured by Q: cells in the viridis colour of their value on a log scale over the
    /// values shown (as the dashboard), a colour bar labelled with the quantity and ticked
    /// at powers of ten, failed and not computed points as in the class figure, computed
    /// points without a value white; no class legend.
    #[test]
    fn a_quantity_is_drawn_on_a_colour_bar() {
        let fig = study(Colouring::Scale(q_scale()), 1200, 900);
        let lay = layout(&fig).unwrap();
        let bar = lay.colour_bar.as_ref().expect("a colour bar");
        let limits = bar.limits.unwrap();
        assert!(
            limits.log && (limits.lo - (-3.0)).abs() < 1e-9 && (limits.hi - 800e-3f64.log10()).abs() < 1e-9,
            "{limits:?}"
        );
        let ticks: Vec<f64> = bar.ticks.iter().map(|t| t.value).collect();
        assert_eq!(ticks, [1e-3, 1e-2, 1e-1], "{ticks:?}");
        assert_eq!(
            bar.label.iter().map(|t| t.text.as_str()).collect::<Vec<_>>().join(" "),
            "Q = E_kin,end / E_kin,start"
        );
        let legend: Vec<&str> = lay.entries.iter().map(|e| e.text.text.as_str()).collect();
        assert_eq!(legend, ["failed", "not computed (yet)", NO_VALUE_LABEL, "not settled at the end"]);
        assert!(lay.legend_title.is_none(), "no class legend");

        let img = image::load_from_memory(&render_outcome_map_png(&fig).unwrap()).unwrap().to_rgb8();
        let count = |c: [u8; 3]| {
            let p = lay.plot;
            img.enumerate_pixels()
                .filter(|(x, y, px)| {
                    p.contains(&Rect::new(*x as i32, *y as i32, *x as i32 + 1, *y as i32 + 1)) && px.0 == c
                })
                .count()
        };
        for c in &fig.cells {
            let expected = cell_colour(&fig, Some(&limits), c);
            match (&c.state, c.value) {
                (PointState::Done { .. }, Some(v)) => assert_eq!(expected, viridis(limits.position(v))),
                (PointState::Done { .. }, None) => assert_eq!(expected, NO_VALUE_RGB),
                (PointState::Failed, _) => assert_eq!(expected, PALETTE[PALETTE.len() - 2].rgb),
                (PointState::Pending, _) => assert_eq!(expected, PALETTE[PALETTE.len() - 1].rgb),
            }
            if expected != NO_VALUE_RGB {
                assert!(count(expected) > 500, "cell {c:?} in {expected:?}");
            }
        }
        // The ends of the map are on the bar.
        let b = bar.bar;
        assert_eq!(img.get_pixel((b.x0 + b.x1) as u32 / 2, b.y1 as u32 - 2).0, viridis(1.0 / (b.height() - 1) as f64));
        let svg = render_outcome_map_svg(&fig).unwrap();
        assert!(svg.contains("E_kin,start") && svg.contains("0.001"), "the SVG has the bar's label and ticks");
        // Degenerate: one value spans one decade from it; no value at all, no ticks.
        let one = q_scale().limits([0.2, 0.2]).unwrap();
        assert!((one.hi - one.lo - 1.0).abs() < 1e-12 && one.position(0.2) == 0.0);
        assert!(q_scale().limits([0.0, f64::NAN]).is_none(), "no positive value on a log scale");
        let m1 = ColourScale { label: "M".into(), log: false, range: Some((0.0, 1.0)) };
        assert_eq!(m1.limits([]).unwrap().position(0.25), 0.25, "a fixed range needs no values");
    }

    #[test]
    fn tick_values_read_cleanly() {
        assert_eq!(format_value(0.30000000000000004), "0.3");
        assert_eq!(format_value(20.0), "20");
        assert_eq!(format_value(600.0), "600");
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(1.5e-5), "1.5e-5");
        assert_eq!(format_value(123456.0), "1.235e5");
    }

    /// With `ACCRETE_FIGURE_DIR` set, the study figure at every paper size and colouring
    /// goes there as PNG and SVG, to be looked at.
    #[test]
    fn sample_figures_for_looking_at() {
        let Some(dir) = std::env::var_os("ACCRETE_FIGURE_DIR") else { return };
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        for (k, fig) in all_figures().iter().enumerate() {
            let name = format!("{k:02}-{}x{}", fig.width, fig.height);
            std::fs::write(dir.join(format!("{name}.png")), render_outcome_map_png(fig).unwrap()).unwrap();
            std::fs::write(dir.join(format!("{name}.svg")), render_outcome_map_svg(fig).unwrap()).unwrap();
        }
    }
}
