//! Where everything of an outcome-map figure goes, in figure pixels, before anything is
//! drawn: fonts, margins, tick labels and the legend scale with the figure, and every text
//! is measured with the embedded font, so that at 340 × 255 (a paper column) as at
//! 1200 × 900 titles fit, tick labels keep apart and the legend stays off the plot.
//! [`layout`] returns the boxes; the renderer draws exactly them, and tests check them.
//!
//! `rect` is the pixel box, `text` measures and fits the texts, `legend` builds the legend;
//! this module places the title, the plot, the ticks, the axis labels and the legend.

mod legend;
mod rect;
mod text;

pub use legend::{BarTick, ColourBar, LegendEntry, Mark, NO_VALUE_LABEL, NO_VALUE_RGB};
pub use rect::Rect;
pub use text::{text_width, Align, TextBox};

use legend::{legend_column, legend_rows, LegendParts};
use text::{fit, frac, stack_lines, text_box, vertical_box, widest_label, Metrics, MIN_FONT};

use super::{format_value, tick_stride, MapCell, OutcomeMapFigure};
use crate::font::ensure_registered;
use crate::Result;

/// The ring of a marked point: its centre in figure pixels (the middle of that pixel), the
/// radius of the middle of its black line and the line's width; a white halo
/// [`MarkRing::HALO`] pixels wide lines it on either side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MarkRing {
    /// Centre pixel (x, y).
    pub centre: (i32, i32),
    /// Radius of the middle of the black line, in pixels.
    pub radius: i32,
    /// Width of the black line, in pixels.
    pub width: i32,
}

impl MarkRing {
    /// Width of the white halo either side of the black line, in pixels.
    pub const HALO: f64 = 1.5;

    /// The box of every pixel it may ink (halo and anti-aliasing included).
    pub fn bounds(&self) -> Rect {
        let e = self.reach();
        Rect::new(self.centre.0 - e, self.centre.1 - e, self.centre.0 + e + 1, self.centre.1 + e + 1)
    }

    /// How far from the centre its ink reaches.
    fn reach(&self) -> i32 {
        (self.radius as f64 + self.width as f64 / 2.0 + Self::HALO).ceil() as i32 + 1
    }
}

/// Where the legend went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendPlace {
    /// A column right of the plot.
    Right,
    /// Rows below the axis label.
    Bottom,
}

/// The geometry of a whole figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Figure width in pixels.
    pub width: u32,
    /// Figure height in pixels.
    pub height: u32,
    /// The title, in one or two lines.
    pub title: Vec<TextBox>,
    /// The subtitle, in one or two lines.
    pub subtitle: Vec<TextBox>,
    /// The cells' area; the axis lines and tick marks are just outside it.
    pub plot: Rect,
    /// Length of the axis tick marks, outside the plot.
    pub tick_len: i32,
    /// Labelled values: index into the axis's values, and the label.
    pub x_ticks: Vec<(usize, TextBox)>,
    /// The same along y; empty for a map over one axis.
    pub y_ticks: Vec<(usize, TextBox)>,
    /// The x axis label, in as many lines as it needs.
    pub x_desc: Vec<TextBox>,
    /// The y axis label (vertical text); empty for a map over one axis.
    pub y_desc: Vec<TextBox>,
    /// Whether the legend went right of the plot or below it.
    pub legend_place: LegendPlace,
    /// Everything of the legend (title, entries, colour bar) lies in this box.
    pub legend: Rect,
    /// The legend's heading, when it has one.
    pub legend_title: Option<TextBox>,
    /// The legend's lines: classes, states of points, marks.
    pub entries: Vec<LegendEntry>,
    /// The colour bar, when the cells are coloured by a quantity.
    pub colour_bar: Option<ColourBar>,
    /// Font size of the tick labels (marks on the cells scale with it).
    pub tick_size: u32,
    /// Values along x and y (1 for a map over one axis): the plot is that many cells.
    pub grid: (usize, usize),
    /// The rings of the figure's marks, in its order.
    pub marks: Vec<MarkRing>,
}

impl Layout {
    /// Every text line of the figure.
    pub fn texts(&self) -> Vec<&TextBox> {
        let mut all: Vec<&TextBox> = Vec::new();
        all.extend(&self.title);
        all.extend(&self.subtitle);
        all.extend(self.x_ticks.iter().map(|(_, t)| t));
        all.extend(self.y_ticks.iter().map(|(_, t)| t));
        all.extend(&self.x_desc);
        all.extend(&self.y_desc);
        all.extend(&self.legend_title);
        for e in &self.entries {
            all.push(&e.text);
            all.extend(&e.more);
        }
        if let Some(bar) = &self.colour_bar {
            all.extend(&bar.label);
            all.extend(bar.ticks.iter().map(|t| &t.label));
        }
        all
    }

    /// The figure as a box.
    pub fn frame(&self) -> Rect {
        Rect::new(0, 0, self.width as i32, self.height as i32)
    }

    /// Side of the smallest cell in pixels (a one-axis map's row is at most square).
    pub fn cell_px(&self) -> f64 {
        (self.plot.width() as f64 / self.grid.0 as f64).min(self.plot.height() as f64 / self.grid.1 as f64)
    }

    /// Pixel column of `x` in index space (cell `ix` spans `[ix, ix + 1]`, its value at
    /// `ix + 0.5`).
    pub fn px(&self, x: f64) -> i32 {
        self.plot.x0 + (x * self.plot.width() as f64 / self.grid.0 as f64).round() as i32
    }

    /// Pixel row of `y` in index space, upwards from the plot's bottom.
    pub fn py(&self, y: f64) -> i32 {
        self.plot.y1 - (y * self.plot.height() as f64 / self.grid.1 as f64).round() as i32
    }

    /// The pixels of a cell: its box of `span` index units centred on its value, cut at the
    /// plot's edges.
    pub fn cell_box(&self, c: &MapCell) -> Rect {
        let (nx, ny) = (self.grid.0 as f64, self.grid.1 as f64);
        let (x, y) = (c.ix as f64 + 0.5, c.iy as f64 + 0.5);
        let (hx, hy) = (c.span[0].max(1) as f64 / 2.0, c.span[1].max(1) as f64 / 2.0);
        Rect::new(
            self.px((x - hx).max(0.0)),
            self.py((y + hy).min(ny)),
            self.px((x + hx).min(nx)),
            self.py((y - hy).max(0.0)),
        )
    }

    /// Where a cell's value is drawn (its failed or unsettled mark goes there).
    pub fn cell_centre(&self, c: &MapCell) -> (i32, i32) {
        (self.px(c.ix as f64 + 0.5), self.py(c.iy as f64 + 0.5))
    }

    /// Where a point at `pos` (value indices, as [`OutcomeMapFigure::mark_position`]) is drawn.
    pub fn position_px(&self, pos: [f64; 2]) -> (i32, i32) {
        (self.px(pos[0] + 0.5), self.py(pos[1] + 0.5))
    }

    /// Radius of the × of a failed cell or the disc of an unsettled one: a sixth of the
    /// cell's smaller side, from 2 pixels to a tick label's size.
    pub fn state_mark_radius(&self, c: &MapCell, one_axis: bool) -> i32 {
        let side = if one_axis { c.span[0] } else { c.span[0].min(c.span[1]) }.max(1);
        ((self.cell_px() * side as f64 / 6.0).round() as i32).clamp(2, self.tick_size as i32)
    }
}

/// The figure's geometry: both legend places are laid out and the one that leaves the
/// larger cells is taken (a place where something does not fit only if neither fits).
pub fn layout(fig: &OutcomeMapFigure) -> Result<Layout> {
    fig.check()?;
    ensure_registered();
    let mut best: Option<(bool, f64, Layout)> = None;
    for place in [LegendPlace::Right, LegendPlace::Bottom] {
        let Some((lay, fits)) = layout_at(fig, place) else { continue };
        // A column legend is the usual figure: it wins unless rows leave 10 % larger cells.
        let bonus = if place == LegendPlace::Right { 1.1 } else { 1.0 };
        let score = lay.cell_px() * bonus;
        if best.as_ref().is_none_or(|(f, s, _)| (fits, score) > (*f, *s)) {
            best = Some((fits, score, lay));
        }
    }
    let best = best.map(|(.., l)| l);
    best.ok_or_else(|| crate::OutputError::Invalid("the figure is too small for its legend".into()))
}

/// The layout with the legend at `place`, and whether everything fits; `None` when the
/// legend rows do not fit at all.
fn layout_at(fig: &OutcomeMapFigure, place: LegendPlace) -> Option<(Layout, bool)> {
    let (w, h) = (fig.width as i32, fig.height as i32);
    let m = Metrics::of(fig.width, fig.height);
    let (nx, ny) = (fig.x.values.len(), fig.y.as_ref().map_or(1, |y| y.values.len()));
    let (title, subtitle, top) = titles(fig, &m);
    // Half a tick label of room above the top row's label.
    let plot_y0 = top + frac(m.tick, 0.9).max(m.tick as i32 / 2 + 2);
    let under = UnderPlot::of(&m);
    let rows = match place {
        LegendPlace::Bottom => Some(legend_rows(fig, &m, w - 2 * m.pad)?),
        LegendPlace::Right => None,
    };
    let rows_h = rows.as_ref().map_or(0, |r| r.bounds.height() + frac(m.legend, 0.8));
    let plot_y1 = h - m.pad - rows_h - under.below;
    let y_label = YLabel::fit(fig, &m, plot_y1 - plot_y0);
    let column = match place {
        LegendPlace::Right => {
            Some(legend_column(fig, &m, plot_y1 - plot_y0, h - m.pad - plot_y0, (w / 4).max(frac(m.legend, 8.0))))
        }
        LegendPlace::Bottom => None,
    };
    let plot = plot_box(fig, &m, [plot_y0, plot_y1], &under, &y_label, column.as_ref());
    // Tick labels along x end left of the legend column.
    let x_limit = match &column {
        Some(c) => w - m.pad - c.bounds.width() - frac(m.legend, 0.6),
        None => w - m.pad,
    };
    let mut x_ticks = x_ticks(fig, &m, plot, under.x_tick_top, x_limit);
    let y_ticks = y_ticks(fig, &m, plot, under.tick_len);
    let (mut x_desc, y_desc) = axis_labels(fig, &m, plot, &under, &y_label, x_limit);
    let mut parts = place_legend(fig, &m, plot, &under, &x_desc, column, rows);
    let mut plot = plot;
    if fig.y.is_none() {
        // A one-axis map leaves height over: the row, its labels and the legend go to the
        // middle of what is below the title.
        let bottom = x_desc.last().map_or(plot.y1, |t| t.rect.y1).max(parts.bounds.y1);
        let dy = ((h - m.pad - bottom) / 2).max(0);
        plot = plot.translate(0, dy);
        x_ticks.iter_mut().for_each(|(_, t)| t.translate(0, dy));
        x_desc.iter_mut().for_each(|t| t.translate(0, dy));
        parts.translate(0, dy);
    }
    let lay = Layout {
        width: fig.width,
        height: fig.height,
        title,
        subtitle,
        plot,
        tick_len: under.tick_len,
        x_ticks,
        y_ticks,
        x_desc,
        y_desc,
        legend_place: place,
        legend: parts.bounds,
        legend_title: parts.title,
        entries: parts.entries,
        colour_bar: parts.bar,
        tick_size: m.tick,
        grid: (nx, ny),
        marks: Vec::new(),
    };
    let lay = Layout { marks: mark_rings(fig, &lay), ..lay };
    let fits = lay.frame().contains(&lay.legend)
        && !lay.legend.overlaps(&lay.plot)
        && lay.plot.width() >= 2 * nx.min(8) as i32
        && lay.plot.height() >= 2 * ny.min(8) as i32
        && lay.texts().iter().all(|t| lay.frame().contains(&t.rect));
    Some((lay, fits))
}

/// Title and subtitle: centred, wrapped or shrunk to the width, cut as the last resort;
/// with the bottom of the last line.
fn titles(fig: &OutcomeMapFigure, m: &Metrics) -> (Vec<TextBox>, Vec<TextBox>, i32) {
    let w = fig.width as i32;
    let room = w - 2 * m.pad;
    let (ts, title_lines) = fit(&fig.title, m.title, MIN_FONT, room, 2);
    let (title, mut top) = stack_lines(&title_lines, ts, w / 2, m.pad, Align::Centre);
    let (ss, sub_lines) = fit(&fig.subtitle, m.sub, MIN_FONT, room, 2);
    let (mut subtitle, sub_bottom) = stack_lines(&sub_lines, ss, w / 2, top + frac(ts, 0.3), Align::Centre);
    for t in &mut subtitle {
        t.rgb = [70, 70, 70];
    }
    if !subtitle.is_empty() {
        top = sub_bottom;
    }
    (title, subtitle, top)
}

/// Below the plot, from its bottom edge: tick marks, tick labels, the x label (one line).
struct UnderPlot {
    tick_len: i32,
    x_tick_top: i32,
    x_desc_top: i32,
    /// Down to the bottom of the x label.
    below: i32,
}

impl UnderPlot {
    fn of(m: &Metrics) -> Self {
        let tick_len = (3.0 + 3.0 * m.u).round() as i32;
        let x_tick_top = tick_len + frac(m.tick, 0.3);
        let x_desc_top = x_tick_top + m.tick as i32 + frac(m.desc, 0.4);
        UnderPlot { tick_len, x_tick_top, x_desc_top, below: x_desc_top + m.desc as i32 }
    }
}

/// The y label (one or two lines, none on a one-axis map) fitted to the plot's height.
struct YLabel {
    size: u32,
    lines: Vec<String>,
    /// The width its lines take left of the tick labels.
    width: i32,
}

impl YLabel {
    fn fit(fig: &OutcomeMapFigure, m: &Metrics, avail_h: i32) -> Self {
        let (size, lines) = match &fig.y {
            Some(y) => fit(&y.label, m.desc, MIN_FONT, avail_h.max(1), 2),
            None => (m.desc, Vec::new()),
        };
        let width = if lines.is_empty() { 0 } else { lines.len() as i32 * frac(size, 1.2) - frac(size, 0.2) };
        YLabel { size, lines, width }
    }
}

/// The plot's box between `y0_y1`: left of it the y label, tick labels and tick marks;
/// right of it the legend column, or the margin.
fn plot_box(
    fig: &OutcomeMapFigure,
    m: &Metrics,
    [plot_y0, mut plot_y1]: [i32; 2],
    under: &UnderPlot,
    y_label: &YLabel,
    column: Option<&LegendParts>,
) -> Rect {
    let (w, pad, nx) = (fig.width as i32, m.pad, fig.x.values.len());
    let y_widest = fig.y.as_ref().map_or(0, |y| widest_label(y, m.tick));
    let x_first = fig.x.values.first().map_or(0, |v| text_width(&format_value(*v), m.tick));
    let x_last = fig.x.values.last().map_or(0, |v| text_width(&format_value(*v), m.tick));
    let plot_x0 = if fig.y.is_some() {
        pad + y_label.width + frac(m.desc, 0.5) + y_widest + frac(m.tick, 0.3) + under.tick_len + 1
    } else {
        pad + x_first / 2
    };
    let right_reserved = column.map_or(pad, |c| c.bounds.width() + frac(m.legend, 1.2) + pad);
    let mut plot_x1 = w - right_reserved;
    // A last label wider than its cell reaches past the plot: keep it off the legend and edge.
    let cw = (plot_x1 - plot_x0) as f64 / nx as f64;
    let overhang = (x_last as f64 / 2.0 - cw / 2.0).ceil().max(0.0) as i32;
    plot_x1 -= overhang;
    if fig.y.is_none() {
        // One row: square cells at most, the rest of the height left empty below.
        let cw = (plot_x1 - plot_x0) as f64 / nx as f64;
        plot_y1 = plot_y1.min(plot_y0 + cw.round().max(1.0) as i32);
    }
    Rect::new(plot_x0, plot_y0, plot_x1.max(plot_x0 + 1), plot_y1.max(plot_y0 + 1))
}

/// Tick labels along x: every `stride` values, a multiple of the axis's own stride, so
/// that measured labels keep apart; labels at the ends are moved inwards rather than cut.
fn x_ticks(fig: &OutcomeMapFigure, m: &Metrics, plot: Rect, x_tick_top: i32, x_limit: i32) -> Vec<(usize, TextBox)> {
    let nx = fig.x.values.len();
    let pw = plot.width() as f64;
    let x_first = fig.x.values.first().map_or(0, |v| text_width(&format_value(*v), m.tick));
    let label = (x_first.max(widest_label(&fig.x, m.tick)) + frac(m.tick, 0.8)) as u32;
    let x_stride = tick_stride(nx, label, pw as u32, fig.x.tick_stride);
    let mut ticks = Vec::new();
    for (i, v) in fig.x.values.iter().enumerate().step_by(x_stride) {
        let cx = plot.x0 + ((i as f64 + 0.5) * pw / nx as f64).round() as i32;
        let mut t = text_box(&format_value(*v), m.tick, cx, plot.y1 + x_tick_top, Align::Centre);
        let shift = (m.pad - t.rect.x0).max(0) - (t.rect.x1 - x_limit).max(0);
        t.translate(shift, 0);
        ticks.push((i, t));
    }
    ticks
}

/// Tick labels along y, a line and a half apart at least.
fn y_ticks(fig: &OutcomeMapFigure, m: &Metrics, plot: Rect, tick_len: i32) -> Vec<(usize, TextBox)> {
    let Some(y) = &fig.y else { return Vec::new() };
    let ny = y.values.len();
    let ph = plot.height() as f64;
    let stride = tick_stride(ny, frac(m.tick, 1.5) as u32, ph as u32, y.tick_stride);
    let mut ticks = Vec::new();
    for (j, v) in y.values.iter().enumerate().step_by(stride) {
        let cy = plot.y1 - ((j as f64 + 0.5) * ph / ny as f64).round() as i32;
        let cy = cy.clamp(plot.y0 + m.tick as i32 / 2, plot.y1 - m.tick as i32 / 2);
        let x = plot.x0 - 1 - tick_len - frac(m.tick, 0.3);
        ticks.push((j, text_box(&format_value(*v), m.tick, x, cy - m.tick as i32 / 2, Align::Right)));
    }
    ticks
}

/// Axis labels: x centred under the plot (one line, shrunk or cut to the room beside the
/// legend), y centred beside it.
fn axis_labels(
    fig: &OutcomeMapFigure,
    m: &Metrics,
    plot: Rect,
    under: &UnderPlot,
    y_label: &YLabel,
    x_limit: i32,
) -> (Vec<TextBox>, Vec<TextBox>) {
    let pad = m.pad;
    let cx = (plot.x0 + plot.x1) / 2;
    let x_room = 2 * (cx - pad).min(x_limit - cx);
    let (xds, x_lines) = fit(&fig.x.label, m.desc, MIN_FONT, x_room, 1);
    let (x_desc, _) = stack_lines(&x_lines, xds, cx, plot.y1 + under.x_desc_top, Align::Centre);
    let cy = (plot.y0 + plot.y1) / 2;
    let yds = y_label.size;
    let y_desc = y_label
        .lines
        .iter()
        .enumerate()
        .map(|(k, l)| vertical_box(l, yds, pad + k as i32 * frac(yds, 1.2), cy))
        .collect();
    (x_desc, y_desc)
}

/// The legend moved to its place: the column at the right edge level with the plot's
/// top, or the rows centred below the x label.
fn place_legend(
    fig: &OutcomeMapFigure,
    m: &Metrics,
    plot: Rect,
    under: &UnderPlot,
    x_desc: &[TextBox],
    column: Option<LegendParts>,
    rows: Option<LegendParts>,
) -> LegendParts {
    let (w, pad) = (fig.width as i32, m.pad);
    match (column, rows) {
        (Some(mut c), _) => {
            let dx = w - pad - c.bounds.width() - c.bounds.x0;
            c.translate(dx, plot.y0 - c.bounds.y0);
            c
        }
        (None, Some(mut r)) => {
            let bottom = x_desc.last().map_or(plot.y1 + under.below, |t| t.rect.y1);
            let dx = pad + ((w - 2 * pad) - r.bounds.width()) / 2;
            r.translate(dx - r.bounds.x0, bottom + frac(m.legend, 0.8) - r.bounds.y0);
            r
        }
        (None, None) => unreachable!("a legend is a column or rows"),
    }
}

/// The rings of the figure's marks on a laid-out plot. One radius for all: well outside the
/// largest disc of an unsettled cell (so a ring round such a point reads as a ring), at
/// least 0.8 tick label sizes; near the plot's edge a ring shrinks so that it reaches at
/// most a tick mark's length past the edge, never onto a tick label.
fn mark_rings(fig: &OutcomeMapFigure, lay: &Layout) -> Vec<MarkRing> {
    let s = lay.tick_size as i32;
    let width = frac(lay.tick_size, 0.25).max(2);
    let disc = fig.cells.iter().map(|c| lay.state_mark_radius(c, fig.y.is_none())).max().unwrap_or(2);
    let radius = (disc + width / 2 + 5).max(frac(lay.tick_size, 0.8)).min(2 * s);
    let p = lay.plot;
    fig.marks
        .iter()
        .filter_map(|m| fig.mark_position(*m))
        .map(|pos| {
            let centre = lay.position_px(pos);
            let edge = (centre.0 - p.x0).min(p.x1 - 1 - centre.0).min(centre.1 - p.y0).min(p.y1 - 1 - centre.1);
            let mut ring = MarkRing { centre, radius, width };
            let over = ring.reach() - edge - lay.tick_len;
            if over > 0 {
                ring.radius = (radius - over).max(width);
            }
            ring
        })
        .collect()
}
