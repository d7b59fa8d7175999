//! The outcome map of a sweep as a figure: a grid over two sweep axes, one cell per grid
//! point coloured by its outcome class, with failed, not yet computed and unsettled points
//! marked, axis labels, a legend and a title. SVG (vector, for papers) or PNG.
//!
//! The class colours are the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal
//! Design"), which stays distinguishable under the common colour-vision deficiencies.
//! [`PALETTE`] is the one table of them: the service hands it to the dashboard, so the
//! browser and the figures agree.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::{ensure_registered, FAMILY};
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

fn fallback_colour(class: &str) -> [u8; 3] {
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
    /// Side of its square in index units, centred on the point: 1 on a regular grid; on
    /// a refined map the cell of a coarser level covers the finer points' places, and
    /// those are drawn over it.
    pub span: u32,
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
}

impl OutcomeMapFigure {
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
        Ok(())
    }
}

/// The figure as an SVG document.
pub fn render_outcome_map_svg(fig: &OutcomeMapFigure) -> Result<String> {
    fig.check()?;
    ensure_registered();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (fig.width, fig.height)).into_drawing_area();
        draw(&root, fig).map_err(|e| OutputError::draw("outcome map (SVG)", e))?;
        root.present().map_err(|e| OutputError::draw("outcome map (SVG)", e))?;
    }
    Ok(svg)
}

/// The figure as PNG bytes.
pub fn render_outcome_map_png(fig: &OutcomeMapFigure) -> Result<Vec<u8>> {
    fig.check()?;
    ensure_registered();
    let (w, h) = (fig.width, fig.height);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, fig).map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
        root.present().map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
    }
    let mut png = Vec::new();
    use image::ImageEncoder as _;
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| OutputError::draw("outcome map (PNG)", e))?;
    Ok(png)
}

/// The smallest figure whose map, labels and legend all fit (at 400 × 300 the legend band
/// left the map no room).
pub const MIN_WIDTH: u32 = 640;
/// See [`MIN_WIDTH`].
pub const MIN_HEIGHT: u32 = 480;
const TITLE_BAND: u32 = 86;
const LEGEND_BAND: u32 = 250;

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

/// Legend entries for the cells present, in palette order, unknown classes after.
fn legend(cells: &[MapCell]) -> (Vec<(String, [u8; 3])>, bool) {
    let mut keys: Vec<(usize, String, [u8; 3])> = Vec::new();
    let mut unsettled = false;
    for c in cells {
        let (rank, label, colour) = match &c.state {
            PointState::Done { class, settled } => {
                unsettled |= !settled;
                match class_style(class) {
                    Some(s) => (PALETTE.iter().position(|p| p == s).unwrap_or(0), s.label.to_string(), s.rgb),
                    None => (PALETTE.len(), class.replace('_', " "), fallback_colour(class)),
                }
            }
            PointState::Failed => (PALETTE.len() - 2, "failed".to_string(), PALETTE[PALETTE.len() - 2].rgb),
            PointState::Pending => {
                let p = PALETTE[PALETTE.len() - 1];
                (PALETTE.len() - 1, p.label.to_string(), p.rgb)
            }
        };
        if !keys.iter().any(|(_, l, _)| *l == label) {
            keys.push((rank, label, colour));
        }
    }
    keys.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
    (keys.into_iter().map(|(_, l, c)| (l, c)).collect(), unsettled)
}

/// The largest font size up to `size` at which `text` is at most `room` pixels wide.
fn fitting_size<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str, size: u32, room: u32) -> u32 {
    (10..=size)
        .rev()
        .find(|&s| {
            root.estimate_text_size(text, &TextStyle::from((FAMILY, s).into_font())).is_ok_and(|(w, _)| w <= room)
        })
        .unwrap_or(10)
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

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &OutcomeMapFigure,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE_BAND);
    let (plot_area, legend_area) = body.split_horizontally(fig.width.saturating_sub(LEGEND_BAND));

    // Centred by anchor (not by measured width), so SVG viewers with another sans-serif
    // font still centre the lines.
    let centred = |font: FontDesc<'static>| TextStyle::from(font).pos(Pos::new(HPos::Center, VPos::Top));
    let mid = fig.width as i32 / 2;
    // Titles shrink to fit the width (a long sweep name was clipped at 640 px).
    let room = fig.width.saturating_sub(24);
    let title_size = fitting_size(root, &fig.title, 26, room);
    top.draw(&Text::new(fig.title.clone(), (mid, 16), centred((FAMILY, title_size).into_font())))?;
    let subtitle_size = fitting_size(root, &fig.subtitle, 17, room);
    top.draw(&Text::new(
        fig.subtitle.clone(),
        (mid, 54),
        centred((FAMILY, subtitle_size).into_font()).color(&RGBColor(70, 70, 70)),
    ))?;

    // Cells are unit squares in index space, [ix, ix + 1] × [iy, iy + 1]; the axis values
    // are drawn as labels at the cell centres (the grid need not be evenly spaced).
    let nx = fig.x.values.len();
    let ny = fig.y.as_ref().map_or(1, |y| y.values.len());
    let y_area = if fig.y.is_some() { 96 } else { 24 };
    // A single row is drawn with square cells (at most), not stretched to the full height.
    let (pw, ph) = plot_area.dim_in_pixel();
    let spare = match fig.y {
        Some(_) => 0,
        None => {
            let cell = pw.saturating_sub(y_area + 36) / nx as u32;
            ph.saturating_sub(64 + 8 + 18 + cell)
        }
    };
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(18)
        .margin_top(8)
        .margin_bottom(18 + spare)
        .x_label_area_size(64)
        .y_label_area_size(y_area)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)?;
    let y_label = fig.y.as_ref().map_or("", |y| y.label.as_str());
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(fig.x.label.as_str())
        .y_desc(y_label)
        .axis_desc_style((FAMILY, 19).into_font())
        .x_labels(0)
        .y_labels(0)
        .x_label_formatter(&|_| String::new())
        .y_label_formatter(&|_| String::new())
        .draw()?;
    let tick_font = (FAMILY, 16).into_font();
    // Labels every `stride` values, so that they never run together: at least the widest
    // label (plus a gap) apart along x, and a line apart along y.
    let widest = |axis: &MapAxis| {
        axis.values
            .iter()
            .map(|v| {
                root.estimate_text_size(&format_value(*v), &TextStyle::from(tick_font.clone())).map_or(40, |(w, _)| w)
            })
            .max()
    };
    let (x0, _) = chart.backend_coord(&(0.0, 0.0));
    let (x1, y1) = chart.backend_coord(&(nx as f64, ny as f64));
    let (_, y0) = chart.backend_coord(&(0.0, 0.0));
    let x_span = x1.abs_diff(x0).max(1);
    let y_span = y0.abs_diff(y1).max(1);
    let x_stride = tick_stride(nx, widest(&fig.x).unwrap_or(0) + 12, x_span, fig.x.tick_stride);
    for (i, v) in fig.x.values.iter().enumerate().step_by(x_stride) {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        root.draw(&PathElement::new(vec![(px, py), (px, py + 4)], BLACK.stroke_width(1)))?;
        let style = TextStyle::from(tick_font.clone()).pos(Pos::new(HPos::Center, VPos::Top));
        root.draw(&Text::new(format_value(*v), (px, py + 12), style))?;
    }
    if let Some(y) = &fig.y {
        for (j, v) in y.values.iter().enumerate().step_by(tick_stride(ny, 22, y_span, y.tick_stride)) {
            let (px, py) = chart.backend_coord(&(0.0, j as f64 + 0.5));
            root.draw(&PathElement::new(vec![(px - 4, py), (px, py)], BLACK.stroke_width(1)))?;
            let style = TextStyle::from(tick_font.clone()).pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(format_value(*v), (px - 10, py), style))?;
        }
    }

    let square = |c: &MapCell| {
        let (x, y, h) = (c.ix as f64 + 0.5, c.iy as f64 + 0.5, c.span.max(1) as f64 / 2.0);
        let y_top = if fig.y.is_some() { (y + h).min(ny as f64) } else { 1.0 };
        let y_bottom = if fig.y.is_some() { (y - h).max(0.0) } else { 0.0 };
        [((x - h).max(0.0), y_top), ((x + h).min(nx as f64), y_bottom)]
    };
    // Coarse cells first: finer points are drawn over the part of them they refine.
    let mut order: Vec<&MapCell> = fig.cells.iter().collect();
    order.sort_by_key(|c| std::cmp::Reverse(c.span));
    chart.draw_series(order.iter().map(|c| {
        let colour = match &c.state {
            PointState::Done { class, .. } => rgb(class_colour(class)),
            PointState::Failed => rgb(PALETTE[PALETTE.len() - 2].rgb),
            PointState::Pending => rgb(PALETTE[PALETTE.len() - 1].rgb),
        };
        Rectangle::new(square(c), colour.filled())
    }))?;
    // White gaps between cells, so neighbours of one class still read as separate points.
    let gap = if fig.cells.iter().any(|c| c.span > 1) { 1 } else { 2 };
    chart.draw_series(order.iter().map(|c| Rectangle::new(square(c), WHITE.stroke_width(gap))))?;
    chart.draw_series(fig.boundaries.iter().map(|s| PathElement::new(vec![s[0], s[1]], BLACK.stroke_width(3))))?;
    // Marks: × on failed points, a ring on unsettled ones.
    let cell_px = {
        let a = chart.backend_coord(&(0.0, 0.0));
        let b = chart.backend_coord(&(1.0, 1.0));
        (a.0 - b.0).abs().min((a.1 - b.1).abs())
    };
    for c in &fig.cells {
        let r = (cell_px * c.span.max(1) as i32 / 6).clamp(3, 18);
        let at = (c.ix as f64 + 0.5, c.iy as f64 + 0.5);
        match &c.state {
            PointState::Failed => {
                let s = WHITE.stroke_width(3);
                chart.plotting_area().draw(
                    &(EmptyElement::at(at)
                        + PathElement::new(vec![(-r, -r), (r, r)], s)
                        + PathElement::new(vec![(-r, r), (r, -r)], s)),
                )?;
            }
            PointState::Done { settled: false, .. } => {
                chart.plotting_area().draw(
                    &(EmptyElement::at(at)
                        + Circle::new((0, 0), r, WHITE.filled())
                        + Circle::new((0, 0), r, BLACK.stroke_width(2))),
                )?;
            }
            _ => {}
        }
    }

    // Legend: a swatch and a label per class present.
    let (entries, unsettled) = legend(&fig.cells);
    let font = (FAMILY, 17).into_font();
    legend_area.draw(&Text::new("outcome", (16, 12), (FAMILY, 19).into_font()))?;
    let mut y = 46;
    for (text, colour) in &entries {
        legend_area.draw(&Rectangle::new([(16, y), (44, y + 20)], rgb(*colour).filled()))?;
        legend_area.draw(&Rectangle::new([(16, y), (44, y + 20)], RGBColor(120, 120, 120).stroke_width(1)))?;
        if text == "failed" {
            let s = WHITE.stroke_width(2);
            legend_area.draw(&PathElement::new(vec![(24, y + 4), (36, y + 16)], s))?;
            legend_area.draw(&PathElement::new(vec![(24, y + 16), (36, y + 4)], s))?;
        }
        legend_area.draw(&Text::new(text.clone(), (54, y + 1), font.clone()))?;
        y += 30;
    }
    if unsettled {
        legend_area.draw(&Circle::new((30, y + 10), 7, WHITE.filled()))?;
        legend_area.draw(&Circle::new((30, y + 10), 7, BLACK.stroke_width(2)))?;
        legend_area.draw(&Text::new("not settled at the end", (54, y + 1), font.clone()))?;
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

    fn figure(cells: Vec<MapCell>, nx: usize, ny: Option<usize>) -> OutcomeMapFigure {
        let axis = |n: usize, label: &str| MapAxis {
            label: label.into(),
            values: (0..n).map(|k| k as f64 * 10.0).collect(),
            tick_stride: 0,
        };
        OutcomeMapFigure {
            title: "test map".into(),
            subtitle: "sub".into(),
            x: axis(nx, "v [m/s]"),
            y: ny.map(|n| axis(n, "b [m]")),
            cells,
            boundaries: Vec::new(),
            width: 1100,
            height: 760,
        }
    }

    fn done(ix: usize, iy: usize, class: &str, settled: bool) -> MapCell {
        MapCell { ix, iy, state: PointState::Done { class: class.into(), settled }, span: 1 }
    }

    /// Columns of pixels of exactly `c` inside the plot (left of the legend band).
    fn columns_of(img: &image::RgbImage, c: [u8; 3]) -> Vec<u32> {
        let plot_right = img.width() - LEGEND_BAND;
        (0..plot_right).filter(|&x| (0..img.height()).any(|y| img.get_pixel(x, y).0 == c)).collect()
    }

    /// Issue 19, item 6: at the smallest size a long title shrinks to fit (it was clipped at
    /// both edges), and labels of many values are spaced so that they do not run together.
    #[test]
    fn the_smallest_figure_fits_its_title_and_labels() {
        let mut fig = figure((0..20).map(|i| done(i, 0, "sticking", true)).collect(), 20, Some(1));
        fig.title = "study series 1 at low resolution: speed × impact parameter, 1000 particles".into();
        (fig.width, fig.height) = (MIN_WIDTH, MIN_HEIGHT);
        let png = render_outcome_map_png(&fig).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        let inked = |x: u32| (0..50).any(|y| img.get_pixel(x, y).0 != [255, 255, 255]);
        let columns: Vec<u32> = (0..img.width()).filter(|&x| inked(x)).collect();
        assert!(!columns.is_empty(), "a title is drawn");
        assert!(columns[0] > 4 && *columns.last().unwrap() < img.width() - 5, "title within the figure: {columns:?}");
        // 20 labels 50 px wide on 300 px: every 4th, 60 px apart.
        assert_eq!(tick_stride(20, 50, 300, 0), 4);
        assert_eq!(tick_stride(20, 50, 300, 3), 6, "a multiple of a refined axis's stride");
        assert_eq!(tick_stride(3, 50, 900, 0), 1);
        fig.width = 400;
        assert!(render_outcome_map_png(&fig).is_err(), "below the smallest size that works");
    }

    /// Opened as an image: two cells side by side fill the plot's width in equal halves, in
    /// their class colours, with no empty column of the grid left over.
    #[test]
    fn png_cells_tile_the_plot() {
        let fig = figure(vec![done(0, 0, "sticking", true), done(1, 0, "fragmentation", false)], 2, None);
        let png = render_outcome_map_png(&fig).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (1100, 760));
        let a = columns_of(&img, class_colour("sticking"));
        let b = columns_of(&img, class_colour("fragmentation"));
        let (a0, a1, b0, b1) = (a[0], *a.last().unwrap(), b[0], *b.last().unwrap());
        assert!(a1 < b0 && b0 - a1 <= 4, "cells are adjacent: {a0}..{a1} then {b0}..{b1}");
        let (wa, wb) = (a1 - a0, b1 - b0);
        assert!(wa.abs_diff(wb) <= 3, "equal widths {wa} and {wb}");
        // The plot spans 1100 − 250 (legend) − 24 (no y labels) − 2 × 18 (margins) pixels.
        assert!(wa + wb > 760, "the two cells fill the plot: {wa} + {wb}");
        // The centre of the unsettled cell is its white ring's inside; the settled one's is its colour.
        let centre = |x0: u32, x1: u32, c: [u8; 3]| {
            let x = (x0 + x1) / 2;
            let rows: Vec<u32> = (0..img.height()).filter(|&y| img.get_pixel(x0 + 2, y).0 == c).collect();
            img.get_pixel(x, (rows[0] + rows[rows.len() - 1]) / 2).0
        };
        assert_eq!(centre(a0, a1, class_colour("sticking")), class_colour("sticking"));
        assert_eq!(centre(b0, b1, class_colour("fragmentation")), [255, 255, 255], "the unsettled cell is ringed");
    }

    #[test]
    fn svg_has_labels_legend_and_colours() {
        let cells = vec![
            done(0, 0, "sticking", true),
            done(1, 0, "bouncing", true),
            MapCell { ix: 0, iy: 1, state: PointState::Failed, span: 1 },
            MapCell { ix: 1, iy: 1, state: PointState::Pending, span: 1 },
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

    #[test]
    fn tick_values_read_cleanly() {
        assert_eq!(format_value(0.30000000000000004), "0.3");
        assert_eq!(format_value(20.0), "20");
        assert_eq!(format_value(600.0), "600");
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(1.5e-5), "1.5e-5");
        assert_eq!(format_value(123456.0), "1.235e5");
    }
}
