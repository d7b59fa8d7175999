//! Where everything of an outcome-map figure goes, in figure pixels, before anything is
//! drawn: fonts, margins, tick labels and the legend scale with the figure, and every text
//! is measured with the embedded font, so that at 340 × 255 (a paper column) as at
//! 1200 × 900 titles fit, tick labels keep apart and the legend stays off the plot.
//! [`layout`] returns the boxes; the renderer draws exactly them, and tests check them.

use plotters::style::{FontDesc, FontFamily, FontStyle};

use super::{
    class_style, fallback_colour, format_value, tick_stride, ColourScale, Colouring, MapAxis, MapCell,
    OutcomeMapFigure, PointState, ScaleLimits, PALETTE,
};
use crate::colour::ticks as nice_ticks;
use crate::font::{ensure_registered, FAMILY};
use crate::Result;

/// A box in figure pixels, `[x0, x1) × [y0, y1)`, y downwards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    pub fn new(x0: i32, y0: i32, x1: i32, y1: i32) -> Self {
        Rect { x0, y0, x1, y1 }
    }

    pub fn width(&self) -> i32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> i32 {
        self.y1 - self.y0
    }

    /// Whether the two boxes share a pixel (touching edges do not).
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    /// Whether `other` lies wholly inside this box.
    pub fn contains(&self, other: &Rect) -> bool {
        other.x0 >= self.x0 && other.x1 <= self.x1 && other.y0 >= self.y0 && other.y1 <= self.y1
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Rect) -> Rect {
        Rect::new(self.x0.min(other.x0), self.y0.min(other.y0), self.x1.max(other.x1), self.y1.max(other.y1))
    }

    pub fn translate(&self, dx: i32, dy: i32) -> Rect {
        Rect::new(self.x0 + dx, self.y0 + dy, self.x1 + dx, self.y1 + dy)
    }
}

/// How a text line is anchored in its box (SVG viewers with another font keep the anchor).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    Left,
    Centre,
    Right,
}

/// One line of text: its box is the measured advance width by one font size (the ink of
/// DejaVu Sans, ascenders and descenders included, lies inside it); `vertical` lines read
/// bottom to top, the box then being one font size wide.
#[derive(Clone, Debug, PartialEq)]
pub struct TextBox {
    pub text: String,
    /// Font size in pixels.
    pub size: u32,
    pub rect: Rect,
    pub align: Align,
    pub vertical: bool,
    pub rgb: [u8; 3],
}

impl TextBox {
    fn translate(&mut self, dx: i32, dy: i32) {
        self.rect = self.rect.translate(dx, dy);
    }
}

/// What is drawn on a legend swatch besides its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    None,
    /// A white ×, as on failed cells.
    Cross,
    /// A white disc with a black ring, as on unsettled cells (the swatch is not filled).
    Ring,
    /// An open black ring with a white halo, as on marked points (the swatch is not filled).
    Target,
}

/// A legend line: swatch and text.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    pub swatch: Rect,
    pub rgb: [u8; 3],
    pub mark: Mark,
    pub text: TextBox,
    /// Further lines of a text too long for one (the marks' label), below `text`.
    pub more: Vec<TextBox>,
}

/// The ring of a marked point: its centre in figure pixels (the middle of that pixel), the
/// radius of the middle of its black line and the line's width; a white halo
/// [`MarkRing::HALO`] pixels wide lines it on either side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MarkRing {
    pub centre: (i32, i32),
    pub radius: i32,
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

/// A tick of the colour bar: the mark (a line from `from` to `to`) and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct BarTick {
    pub value: f64,
    pub from: (i32, i32),
    pub to: (i32, i32),
    pub label: TextBox,
}

/// The colour bar of a figure coloured by a quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourBar {
    /// The quantity and its unit (one or two lines).
    pub label: Vec<TextBox>,
    pub bar: Rect,
    /// Low values at the left (horizontal bar) or the bottom (vertical bar).
    pub horizontal: bool,
    pub ticks: Vec<BarTick>,
    /// `None` when no point has a value yet.
    pub limits: Option<ScaleLimits>,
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
    pub width: u32,
    pub height: u32,
    /// One or two lines each.
    pub title: Vec<TextBox>,
    pub subtitle: Vec<TextBox>,
    /// The cells' area; the axis lines and tick marks are just outside it.
    pub plot: Rect,
    /// Length of the axis tick marks, outside the plot.
    pub tick_len: i32,
    /// Labelled values: index into the axis's values, and the label.
    pub x_ticks: Vec<(usize, TextBox)>,
    pub y_ticks: Vec<(usize, TextBox)>,
    pub x_desc: Vec<TextBox>,
    /// Empty for a map over one axis.
    pub y_desc: Vec<TextBox>,
    pub legend_place: LegendPlace,
    /// Everything of the legend (title, entries, colour bar) lies in this box.
    pub legend: Rect,
    pub legend_title: Option<TextBox>,
    pub entries: Vec<LegendEntry>,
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

/// Font sizes and spacing for a figure size: the 1100 × 760 default keeps the sizes it has
/// always had; smaller figures shrink towards 10 px type (about 7 pt at 100 dpi), larger
/// ones grow.
struct Metrics {
    u: f64,
    title: u32,
    sub: u32,
    desc: u32,
    tick: u32,
    legend: u32,
    pad: i32,
}

/// The smallest font size used anywhere.
const MIN_FONT: u32 = 10;

impl Metrics {
    fn of(w: u32, h: u32) -> Self {
        let u = (w as f64 / 1100.0).min(h as f64 / 760.0);
        let size = |a: f64, b: f64| ((a + b * u).round() as u32).max(MIN_FONT);
        Metrics {
            u,
            title: size(10.0, 16.0),
            sub: size(8.0, 9.0),
            desc: size(9.0, 10.0),
            tick: size(8.0, 8.0),
            legend: size(8.0, 9.0),
            pad: (4.0 + 10.0 * u).round() as i32,
        }
    }
}

fn frac(size: u32, f: f64) -> i32 {
    (size as f64 * f).round() as i32
}

/// Width of `text` at `size` pixels in the embedded font: the advance, and a pixel for
/// the anti-aliased edge of the last glyph.
pub fn text_width(text: &str, size: u32) -> i32 {
    ensure_registered();
    FontDesc::new(FontFamily::Name(FAMILY), size as f64, FontStyle::Normal)
        .box_size(text)
        .map_or((text.chars().count() as u32 * size * 7 / 10) as i32, |(w, _)| w as i32 + 1)
}

fn text_box(text: &str, size: u32, x: i32, top: i32, align: Align) -> TextBox {
    let w = text_width(text, size);
    let x0 = match align {
        Align::Left => x,
        Align::Centre => x - w / 2,
        Align::Right => x - w,
    };
    TextBox {
        text: text.to_string(),
        size,
        rect: Rect::new(x0, top, x0 + w, top + size as i32),
        align,
        vertical: false,
        rgb: [0, 0, 0],
    }
}

/// A line reading bottom to top, its box's left edge at `left`, centred on `y`.
fn vertical_box(text: &str, size: u32, left: i32, y: i32) -> TextBox {
    let w = text_width(text, size);
    TextBox {
        text: text.to_string(),
        size,
        rect: Rect::new(left, y - w / 2, left + size as i32, y - w / 2 + w),
        align: Align::Centre,
        vertical: true,
        rgb: [0, 0, 0],
    }
}

/// Greedy word wrap of `text` into at most `lines` lines of at most `room` pixels; `None`
/// if a word does not fit or more lines are needed. Separators (`·`) at a line's ends are
/// dropped.
fn wrap(text: &str, size: u32, room: i32, lines: usize) -> Option<Vec<String>> {
    // Lists such as the subtitle's break between their items where they can.
    const ITEMS: &str = "   ·   ";
    if text.contains(ITEMS) {
        if let Some(l) = wrap_at(text, ITEMS, size, room, lines) {
            return Some(l);
        }
    }
    wrap_at(text, " ", size, room, lines)
}

fn wrap_at(text: &str, separator: &str, size: u32, room: i32, lines: usize) -> Option<Vec<String>> {
    let mut out: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split(separator) {
        let candidate = if current.is_empty() { word.to_string() } else { format!("{current}{separator}{word}") };
        if text_width(candidate.trim(), size) <= room {
            current = candidate;
        } else if current.trim().is_empty() {
            return None;
        } else {
            out.push(std::mem::replace(&mut current, word.to_string()));
            if text_width(word, size) > room {
                return None;
            }
        }
    }
    out.push(current);
    let out: Vec<String> = out
        .iter()
        .map(|l| l.trim().trim_end_matches('·').trim_start_matches('·').trim().to_string())
        .filter(|l| !l.is_empty())
        .collect();
    (out.len() <= lines).then_some(out)
}

/// `text` cut to at most `room` pixels, with an ellipsis where it was cut.
fn ellipsize(text: &str, size: u32, room: i32) -> String {
    if text_width(text, size) <= room {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    for n in (0..chars.len()).rev() {
        let s: String = chars[..n].iter().collect::<String>().trim_end().to_string() + "…";
        if text_width(&s, size) <= room {
            return s;
        }
    }
    String::new()
}

/// The lines and size for `text` in `room` pixels: one line, shrinking to 80 % of `max`;
/// else up to `max_lines` lines from `max` down to `min`; else `max_lines` lines at `min`,
/// the last cut with an ellipsis.
fn fit(text: &str, max: u32, min: u32, room: i32, max_lines: usize) -> (u32, Vec<String>) {
    if text.trim().is_empty() {
        return (max, Vec::new());
    }
    let min = min.min(max);
    for lines in 1..=max_lines {
        let lowest = if lines < max_lines { ((max as f64 * 0.8) as u32).max(min) } else { min };
        for size in (lowest..=max).rev() {
            if let Some(l) = wrap(text, size, room, lines) {
                return (size, l);
            }
        }
    }
    // Greedy lines at the smallest size (a word too long for a line on its own), the
    // first ones kept and the last cut with an ellipsis.
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split(' ') {
        let candidate = if current.is_empty() { word.to_string() } else { format!("{current} {word}") };
        if text_width(candidate.trim(), min) <= room || current.trim().is_empty() {
            current = candidate;
        } else {
            lines.push(std::mem::replace(&mut current, word.to_string()));
        }
    }
    lines.push(current);
    if lines.len() > max_lines {
        let rest = lines[max_lines - 1..].join(" ");
        lines.truncate(max_lines - 1);
        lines.push(format!("{}…", rest.trim()));
    }
    (min, lines.iter().map(|l| ellipsize(l.trim(), min, room)).collect())
}

/// Lines stacked downwards from `top`, centred on `x`, `pitch` apart; returns the boxes and
/// the bottom of the last.
fn stack_lines(lines: &[String], size: u32, x: i32, top: i32, align: Align) -> (Vec<TextBox>, i32) {
    let pitch = frac(size, 1.2);
    let boxes: Vec<TextBox> =
        lines.iter().enumerate().map(|(k, l)| text_box(l, size, x, top + k as i32 * pitch, align)).collect();
    let bottom = boxes.last().map_or(top, |b| b.rect.y1);
    (boxes, bottom)
}

/// The legend's parts, placed relative to (0, 0), and their bounding box.
#[derive(Clone, Debug, Default)]
struct LegendParts {
    title: Option<TextBox>,
    entries: Vec<LegendEntry>,
    bar: Option<ColourBar>,
    bounds: Rect,
}

impl LegendParts {
    fn translate(&mut self, dx: i32, dy: i32) {
        if let Some(t) = &mut self.title {
            t.translate(dx, dy);
        }
        for e in &mut self.entries {
            e.swatch = e.swatch.translate(dx, dy);
            e.text.translate(dx, dy);
            for t in &mut e.more {
                t.translate(dx, dy);
            }
        }
        if let Some(b) = &mut self.bar {
            b.bar = b.bar.translate(dx, dy);
            for l in &mut b.label {
                l.translate(dx, dy);
            }
            for t in &mut b.ticks {
                t.from = (t.from.0 + dx, t.from.1 + dy);
                t.to = (t.to.0 + dx, t.to.1 + dy);
                t.label.translate(dx, dy);
            }
        }
        self.bounds = self.bounds.translate(dx, dy);
    }

    fn recompute_bounds(&mut self) {
        let mut b: Option<Rect> = None;
        let mut add = |r: Rect| b = Some(b.map_or(r, |b| b.union(&r)));
        if let Some(t) = &self.title {
            add(t.rect);
        }
        for e in &self.entries {
            add(e.swatch);
            add(e.text.rect);
            for t in &e.more {
                add(t.rect);
            }
        }
        if let Some(bar) = &self.bar {
            add(bar.bar);
            for l in &bar.label {
                add(l.rect);
            }
            for t in &bar.ticks {
                add(Rect::new(
                    t.from.0.min(t.to.0),
                    t.from.1.min(t.to.1),
                    t.from.0.max(t.to.0) + 1,
                    t.from.1.max(t.to.1) + 1,
                ));
                add(t.label.rect);
            }
        }
        self.bounds = b.unwrap_or_default();
    }
}

/// One legend line at (0, 0): a swatch 1.4 × 0.8 font sizes, then the text.
fn entry(text: &str, rgb: [u8; 3], mark: Mark, size: u32) -> LegendEntry {
    let (sw, sh) = (frac(size, 1.4), frac(size, 0.8));
    let y = frac(size, 0.1);
    LegendEntry {
        swatch: Rect::new(0, y, sw, y + sh),
        rgb,
        mark,
        text: text_box(text, size, sw + frac(size, 0.45), 0, Align::Left),
        more: Vec::new(),
    }
}

/// The entry of the figure's marks at (0, 0): the ring and its label, which wraps onto a
/// second line, then shrinks, and is cut with an ellipsis as the last resort to keep within
/// `room` pixels (swatch included).
fn mark_entry(label: &str, size: u32, room: i32) -> LegendEntry {
    let mut e = entry("", MARK_SWATCH_RGB, Mark::Target, size);
    // Square, as wide as the others and taller (it reaches a fifth of a line above and
    // below its line; entries are at least 1.2 lines apart), for a ring with an open middle.
    let side = e.swatch.width();
    let top = (size as i32 - side) / 2;
    e.swatch = Rect::new(e.swatch.x0, top, e.swatch.x1, top + side);
    let left = e.text.rect.x0;
    // At the legend's size on one or two lines if it can, else smaller or cut.
    let room = (room - left).max(size as i32);
    let (mut ls, mut lines) = fit(label, size, size, room, 2);
    if lines.last().is_some_and(|l| l.ends_with('…')) {
        (ls, lines) = fit(label, size, MIN_FONT, room, 2);
    }
    let (mut boxes, _) = stack_lines(&lines, ls, left, 0, Align::Left);
    if boxes.is_empty() {
        return e;
    }
    e.text = boxes.remove(0);
    e.more = boxes;
    e
}

fn translate_entry(mut e: LegendEntry, dx: i32, dy: i32) -> LegendEntry {
    e.swatch = e.swatch.translate(dx, dy);
    e.text.translate(dx, dy);
    for t in &mut e.more {
        t.translate(dx, dy);
    }
    e
}

/// How far below an entry's top the next entry goes.
fn entry_step(e: &LegendEntry, pitch: i32) -> i32 {
    e.more.last().map_or(pitch, |t| t.rect.y1 - e.text.rect.y0 + pitch - e.text.size as i32)
}

/// The entries for the class colouring: classes present in palette order, failed and not
/// computed points, then the ring of unsettled points.
fn class_entries(cells: &[MapCell], size: u32) -> Vec<LegendEntry> {
    let mut keys: Vec<(usize, String, [u8; 3], Mark)> = Vec::new();
    let mut unsettled = false;
    let failed = PALETTE[PALETTE.len() - 2];
    let pending = PALETTE[PALETTE.len() - 1];
    for c in cells {
        let (rank, label, colour, mark) = match &c.state {
            PointState::Done { class, settled } => {
                unsettled |= !settled;
                match class_style(class) {
                    Some(s) => {
                        (PALETTE.iter().position(|p| p == s).unwrap_or(0), s.label.to_string(), s.rgb, Mark::None)
                    }
                    None => (PALETTE.len(), class.replace('_', " "), fallback_colour(class), Mark::None),
                }
            }
            PointState::Failed => (PALETTE.len() - 2, failed.label.to_string(), failed.rgb, Mark::Cross),
            PointState::Pending => (PALETTE.len() - 1, pending.label.to_string(), pending.rgb, Mark::None),
        };
        if !keys.iter().any(|(_, l, ..)| *l == label) {
            keys.push((rank, label, colour, mark));
        }
    }
    keys.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
    let mut out: Vec<LegendEntry> = keys.into_iter().map(|(_, l, c, m)| entry(&l, c, m, size)).collect();
    if unsettled {
        out.push(entry(UNSETTLED_LABEL, [255, 255, 255], Mark::Ring, size));
    }
    out
}

/// The grey behind the marks' ring in the legend (it stands for any cell's colour).
const MARK_SWATCH_RGB: [u8; 3] = [150, 150, 150];

const UNSETTLED_LABEL: &str = "not settled at the end";
/// Legend text of computed points without a value of the colouring's quantity.
pub const NO_VALUE_LABEL: &str = "no value";
/// Colour of computed points without a value (as on the dashboard).
pub const NO_VALUE_RGB: [u8; 3] = [255, 255, 255];

/// The entries beside a colour bar: the states of points that have no colour of the scale.
fn state_entries(cells: &[MapCell], scale: &ColourScale, size: u32) -> Vec<LegendEntry> {
    let failed = PALETTE[PALETTE.len() - 2];
    let pending = PALETTE[PALETTE.len() - 1];
    let mut out = Vec::new();
    if cells.iter().any(|c| c.state == PointState::Failed) {
        out.push(entry(failed.label, failed.rgb, Mark::Cross, size));
    }
    if cells.iter().any(|c| c.state == PointState::Pending) {
        out.push(entry(pending.label, pending.rgb, Mark::None, size));
    }
    if cells.iter().any(|c| matches!(c.state, PointState::Done { .. }) && !scale.has_value(c.value)) {
        out.push(entry(NO_VALUE_LABEL, NO_VALUE_RGB, Mark::None, size));
    }
    if cells.iter().any(|c| matches!(c.state, PointState::Done { settled: false, .. })) {
        out.push(entry(UNSETTLED_LABEL, [255, 255, 255], Mark::Ring, size));
    }
    out
}

/// Candidate tick values of a colour scale, ascending: powers of ten (then 1-2-5 steps)
/// on a log scale, nice steps on a linear one; the two ends when nothing nicer lies inside.
fn bar_tick_values(limits: &ScaleLimits) -> Vec<f64> {
    let (lo, hi) = (limits.lo, limits.hi);
    let eps = 1e-9 * (hi - lo).abs().max(1e-12);
    let inside = |v: f64| {
        let f = if limits.log { v.log10() } else { v };
        f >= lo - eps && f <= hi + eps
    };
    let mut values: Vec<f64> = Vec::new();
    if limits.log {
        for mantissas in [&[1.0][..], &[1.0, 2.0, 5.0][..]] {
            values = (lo.floor() as i32..=hi.ceil() as i32)
                .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
                .filter(|v| inside(*v))
                .collect();
            if values.len() >= 2 {
                break;
            }
        }
        if values.len() < 2 {
            values =
                nice_ticks(10f64.powf(lo), 10f64.powf(hi), 3).into_iter().filter(|v| *v > 0.0 && inside(*v)).collect();
        }
    } else {
        values = nice_ticks(lo, hi, 5).into_iter().filter(|v| inside(*v)).collect();
    }
    if values.len() < 2 {
        let back = |f: f64| if limits.log { 10f64.powf(f) } else { f };
        values = vec![back(lo), back(hi)];
    }
    values
}

/// The tick labels of a bar of `len` pixels (position from the low end, text): every n-th
/// candidate, with the smallest n at which neighbouring labels keep apart along the bar.
fn thin_ticks(values: &[f64], limits: &ScaleLimits, len: i32, size: u32, horizontal: bool) -> Vec<(f64, i32, String)> {
    let at = |v: f64| (limits.position(v).clamp(0.0, 1.0) * len as f64).round() as i32;
    let labelled: Vec<(f64, i32, String)> = values.iter().map(|v| (*v, at(*v), format_value(*v))).collect();
    let extent = |s: &str| if horizontal { text_width(s, size) } else { size as i32 };
    let gap = frac(size, if horizontal { 0.8 } else { 0.3 });
    for stride in 1..=labelled.len().max(1) {
        let kept: Vec<&(f64, i32, String)> = labelled.iter().step_by(stride).collect();
        let ok = kept.windows(2).all(|p| p[1].1 - p[0].1 >= (extent(&p[0].2) + extent(&p[1].2)) / 2 + gap);
        if ok {
            return kept.into_iter().cloned().collect();
        }
    }
    labelled.into_iter().take(1).collect()
}

/// A colour bar at (0, 0): label lines above a bar of `len` pixels with its tick labels
/// (below a horizontal bar, right of a vertical one).
fn colour_bar(
    scale: &ColourScale,
    limits: Option<ScaleLimits>,
    size: u32,
    label_room: i32,
    len: i32,
    horizontal: bool,
) -> ColourBar {
    let (label_size, lines) = fit(&scale.label, size, MIN_FONT, label_room, 2);
    let (label, label_bottom) = stack_lines(&lines, label_size, 0, 0, Align::Left);
    let thick = frac(size, 0.9);
    let tick_len = frac(size, 0.35).max(3);
    let mut ticks = Vec::new();
    let bar;
    if horizontal {
        let top = label_bottom + frac(size, 0.3);
        // Room for a half label left of the bar's low end.
        let values = limits.as_ref().map(bar_tick_values).unwrap_or_default();
        let thinned = limits.as_ref().map(|l| thin_ticks(&values, l, len, size, true)).unwrap_or_default();
        let left = thinned.iter().map(|(_, p, s)| text_width(s, size) / 2 - p).max().unwrap_or(0).max(0);
        bar = Rect::new(left, top, left + len, top + thick);
        for (v, p, s) in thinned {
            let x = bar.x0 + p.min(len - 1);
            let from = (x, bar.y1);
            let to = (x, bar.y1 + tick_len);
            ticks.push(BarTick {
                value: v,
                from,
                to,
                label: text_box(&s, size, x, to.1 + frac(size, 0.15), Align::Centre),
            });
        }
    } else {
        // The top label, then half a tick label of room above the bar's high end.
        let top = label_bottom + frac(size, 0.3) + size as i32 / 2 + 1;
        bar = Rect::new(0, top, thick, top + len);
        let values = limits.as_ref().map(bar_tick_values).unwrap_or_default();
        let thinned = limits.as_ref().map(|l| thin_ticks(&values, l, len, size, false)).unwrap_or_default();
        for (v, p, s) in thinned {
            let y = bar.y1 - 1 - p.min(len - 1);
            let from = (bar.x1, y);
            let to = (bar.x1 + tick_len, y);
            let mut t = text_box(&s, size, to.0 + frac(size, 0.3), 0, Align::Left);
            t.translate(0, y - size as i32 / 2);
            ticks.push(BarTick { value: v, from, to, label: t });
        }
    }
    ColourBar { label, bar, horizontal, ticks, limits }
}

/// The legend as a column (right of the plot) of about `avail_h` pixels (the plot's height),
/// `max_h` at most (to the figure's bottom): class entries move closer together, down to
/// 1.2 lines apart, where they would not fit.
fn legend_column(fig: &OutcomeMapFigure, m: &Metrics, avail_h: i32, max_h: i32, max_w: i32) -> LegendParts {
    let s = m.legend;
    let pitch = frac(s, 1.45);
    let mut parts = LegendParts::default();
    match &fig.colouring {
        Colouring::Class => {
            let title = text_box("outcome", m.desc, 0, 0, Align::Left);
            let mut y = title.rect.y1 + frac(s, 0.6);
            parts.title = Some(title);
            let mut entries = class_entries(&fig.cells, s);
            push_mark_entry(fig, &mut entries, s, max_w);
            let extra: i32 = entries.iter().map(|e| entry_step(e, 0)).sum();
            let gaps = (entries.len() as i32 - 1).max(1);
            let pitch = ((max_h - y - extra - s as i32) / gaps).clamp(frac(s, 1.2), pitch);
            for e in entries {
                let step = entry_step(&e, pitch);
                parts.entries.push(translate_entry(e, 0, y));
                y += step;
            }
        }
        Colouring::Scale(scale) => {
            let limits = scale.limits(fig.cells.iter().filter_map(done_value));
            let mut entries = state_entries(&fig.cells, scale, s);
            push_mark_entry(fig, &mut entries, s, max_w);
            let entries_h = entries.iter().map(|e| entry_step(e, pitch)).sum::<i32>();
            // Label (two lines at most, as wide as the entries below it), bar, then the entries.
            let label_room = entries.iter().map(|e| e.text.rect.x1).max().unwrap_or(0).max(max_w);
            let label_h = 2 * frac(s, 1.2) + frac(s, 0.3) + s as i32;
            let len = (avail_h - label_h - entries_h - frac(s, 0.8)).clamp(frac(s, 4.0), frac(s, 16.0));
            let bar = colour_bar(scale, limits, s, label_room, len, false);
            let mut y = bar.bar.y1 + s as i32 / 2 + frac(s, 0.8);
            for e in entries {
                let step = entry_step(&e, pitch);
                parts.entries.push(translate_entry(e, 0, y));
                y += step;
            }
            parts.bar = Some(bar);
        }
    }
    parts.recompute_bounds();
    parts
}

/// The legend as rows (below the plot) across `avail_w` pixels; `None` if a part is wider.
fn legend_rows(fig: &OutcomeMapFigure, m: &Metrics, avail_w: i32) -> Option<LegendParts> {
    let s = m.legend;
    let mut blocks: Vec<LegendParts> = Vec::new();
    match &fig.colouring {
        Colouring::Class => {
            let mut entries = class_entries(&fig.cells, s);
            push_mark_entry(fig, &mut entries, s, avail_w);
            for e in entries {
                let mut p = LegendParts { entries: vec![e], ..Default::default() };
                p.recompute_bounds();
                blocks.push(p);
            }
        }
        Colouring::Scale(scale) => {
            let limits = scale.limits(fig.cells.iter().filter_map(done_value));
            let len = (avail_w / 2).clamp(frac(s, 8.0).min(avail_w - frac(s, 3.0)), frac(s, 22.0));
            let mut p =
                LegendParts { bar: Some(colour_bar(scale, limits, s, avail_w, len, true)), ..Default::default() };
            p.recompute_bounds();
            blocks.push(p);
            let mut entries = state_entries(&fig.cells, scale, s);
            push_mark_entry(fig, &mut entries, s, avail_w);
            for e in entries {
                let mut p = LegendParts { entries: vec![e], ..Default::default() };
                p.recompute_bounds();
                blocks.push(p);
            }
        }
    }
    let (gap, row_gap) = (frac(s, 1.2), frac(s, 0.45));
    let (mut x, mut y, mut row_h) = (0, 0, 0);
    let mut all = LegendParts::default();
    for mut b in blocks {
        let (bw, bh) = (b.bounds.width(), b.bounds.height());
        if bw > avail_w {
            return None;
        }
        if x > 0 && x + bw > avail_w {
            (x, y, row_h) = (0, y + row_h + row_gap, 0);
        }
        b.translate(x - b.bounds.x0, y - b.bounds.y0);
        x += bw + gap;
        row_h = row_h.max(bh);
        all.entries.append(&mut b.entries);
        if b.bar.is_some() {
            all.bar = b.bar;
        }
    }
    all.recompute_bounds();
    Some(all)
}

/// The marks' entry after the others, when the figure has marks: its label gets the room
/// of the widest other entry, or `room` if that is more.
fn push_mark_entry(fig: &OutcomeMapFigure, entries: &mut Vec<LegendEntry>, size: u32, room: i32) {
    if fig.marks.is_empty() {
        return;
    }
    let widest = entries.iter().map(|e| e.text.rect.x1).max().unwrap_or(0);
    entries.push(mark_entry(&fig.mark_label, size, widest.max(room)));
}

/// The value of a computed cell (others have none).
fn done_value(c: &MapCell) -> Option<f64> {
    match c.state {
        PointState::Done { .. } => c.value,
        _ => None,
    }
}

/// Widest label of an axis's values at `size`.
fn widest_label(axis: &MapAxis, size: u32) -> i32 {
    axis.values.iter().map(|v| text_width(&format_value(*v), size)).max().unwrap_or(0)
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

fn layout_at(fig: &OutcomeMapFigure, place: LegendPlace) -> Option<(Layout, bool)> {
    let (w, h) = (fig.width as i32, fig.height as i32);
    let m = Metrics::of(fig.width, fig.height);
    let pad = m.pad;
    let nx = fig.x.values.len();
    let ny = fig.y.as_ref().map_or(1, |y| y.values.len());

    // Title and subtitle: centred, wrapped or shrunk to the width, cut as the last resort.
    let room = w - 2 * pad;
    let (ts, title_lines) = fit(&fig.title, m.title, MIN_FONT, room, 2);
    let (title, mut top) = stack_lines(&title_lines, ts, w / 2, pad, Align::Centre);
    let (ss, sub_lines) = fit(&fig.subtitle, m.sub, MIN_FONT, room, 2);
    let (mut subtitle, sub_bottom) = stack_lines(&sub_lines, ss, w / 2, top + frac(ts, 0.3), Align::Centre);
    for t in &mut subtitle {
        t.rgb = [70, 70, 70];
    }
    if !subtitle.is_empty() {
        top = sub_bottom;
    }
    // Half a tick label of room above the top row's label.
    let plot_y0 = top + frac(m.tick, 0.9).max(m.tick as i32 / 2 + 2);

    // Below the plot: tick marks, tick labels, the x label (one line), the legend rows.
    let tick_len = (3.0 + 3.0 * m.u).round() as i32;
    let x_tick_top = tick_len + frac(m.tick, 0.3);
    let x_desc_top = x_tick_top + m.tick as i32 + frac(m.desc, 0.4);
    let below = x_desc_top + m.desc as i32;
    let rows = match place {
        LegendPlace::Bottom => Some(legend_rows(fig, &m, w - 2 * pad)?),
        LegendPlace::Right => None,
    };
    let rows_h = rows.as_ref().map_or(0, |r| r.bounds.height() + frac(m.legend, 0.8));
    let mut plot_y1 = h - pad - rows_h - below;
    let avail_h = plot_y1 - plot_y0;

    // Left of the plot: the y label (one or two lines), tick labels, tick marks.
    let y_widest = fig.y.as_ref().map_or(0, |y| widest_label(y, m.tick));
    let (yds, y_lines) = match &fig.y {
        Some(y) => fit(&y.label, m.desc, MIN_FONT, avail_h.max(1), 2),
        None => (m.desc, Vec::new()),
    };
    let y_desc_w = if y_lines.is_empty() { 0 } else { y_lines.len() as i32 * frac(yds, 1.2) - frac(yds, 0.2) };
    let x_first = fig.x.values.first().map_or(0, |v| text_width(&format_value(*v), m.tick));
    let x_last = fig.x.values.last().map_or(0, |v| text_width(&format_value(*v), m.tick));
    let plot_x0 = if fig.y.is_some() {
        pad + y_desc_w + frac(m.desc, 0.5) + y_widest + frac(m.tick, 0.3) + tick_len + 1
    } else {
        pad + x_first / 2
    };

    // Right of the plot: the legend column, or the margin.
    let column = match place {
        LegendPlace::Right => {
            Some(legend_column(fig, &m, avail_h, h - pad - plot_y0, (w / 4).max(frac(m.legend, 8.0))))
        }
        LegendPlace::Bottom => None,
    };
    let right_reserved = column.as_ref().map_or(pad, |c| c.bounds.width() + frac(m.legend, 1.2) + pad);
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
    let plot = Rect::new(plot_x0, plot_y0, plot_x1.max(plot_x0 + 1), plot_y1.max(plot_y0 + 1));
    let (pw, ph) = (plot.width() as f64, plot.height() as f64);

    // Tick labels: every `stride` values, a multiple of the axis's own stride, so that labels
    // keep apart (measured widths along x, a line and a half along y).
    let x_stride = tick_stride(
        nx,
        (x_first.max(widest_label(&fig.x, m.tick)) + frac(m.tick, 0.8)) as u32,
        pw as u32,
        fig.x.tick_stride,
    );
    let x_limit = match &column {
        Some(c) => w - pad - c.bounds.width() - frac(m.legend, 0.6),
        None => w - pad,
    };
    let mut x_ticks = Vec::new();
    for (i, v) in fig.x.values.iter().enumerate().step_by(x_stride) {
        let cx = plot.x0 + ((i as f64 + 0.5) * pw / nx as f64).round() as i32;
        let mut t = text_box(&format_value(*v), m.tick, cx, plot.y1 + x_tick_top, Align::Centre);
        // Labels at the ends are moved inwards rather than cut.
        let shift = (pad - t.rect.x0).max(0) - (t.rect.x1 - x_limit).max(0);
        t.translate(shift, 0);
        x_ticks.push((i, t));
    }
    let mut y_ticks = Vec::new();
    if let Some(y) = &fig.y {
        let stride = tick_stride(ny, frac(m.tick, 1.5) as u32, ph as u32, y.tick_stride);
        for (j, v) in y.values.iter().enumerate().step_by(stride) {
            let cy = plot.y1 - ((j as f64 + 0.5) * ph / ny as f64).round() as i32;
            let cy = cy.clamp(plot.y0 + m.tick as i32 / 2, plot.y1 - m.tick as i32 / 2);
            let t = text_box(
                &format_value(*v),
                m.tick,
                plot.x0 - 1 - tick_len - frac(m.tick, 0.3),
                cy - m.tick as i32 / 2,
                Align::Right,
            );
            y_ticks.push((j, t));
        }
    }

    // Axis labels: x centred under the plot (one line, shrunk or cut to the room beside
    // the legend), y centred beside it.
    let cx = (plot.x0 + plot.x1) / 2;
    let x_room = 2 * (cx - pad).min(x_limit - cx);
    let (xds, x_lines) = fit(&fig.x.label, m.desc, MIN_FONT, x_room, 1);
    let (x_desc, _) = stack_lines(&x_lines, xds, cx, plot.y1 + x_desc_top, Align::Centre);
    let cy = (plot.y0 + plot.y1) / 2;
    let y_desc: Vec<TextBox> =
        y_lines.iter().enumerate().map(|(k, l)| vertical_box(l, yds, pad + k as i32 * frac(yds, 1.2), cy)).collect();

    // The legend in its place.
    let parts = match (column, rows) {
        (Some(mut c), _) => {
            let dx = w - pad - c.bounds.width() - c.bounds.x0;
            c.translate(dx, plot.y0 - c.bounds.y0);
            c
        }
        (None, Some(mut r)) => {
            let bottom = x_desc.last().map_or(plot.y1 + below, |t| t.rect.y1);
            let dx = pad + ((w - 2 * pad) - r.bounds.width()) / 2;
            r.translate(dx - r.bounds.x0, bottom + frac(m.legend, 0.8) - r.bounds.y0);
            r
        }
        (None, None) => unreachable!("a legend is a column or rows"),
    };

    // A one-axis map leaves height over: the row, its labels and the legend go to the middle
    // of what is below the title.
    let (mut plot, mut x_ticks, mut x_desc, mut parts) = (plot, x_ticks, x_desc, parts);
    if fig.y.is_none() {
        let bottom = x_desc.last().map_or(plot.y1, |t| t.rect.y1).max(parts.bounds.y1);
        let dy = ((h - pad - bottom) / 2).max(0);
        plot = plot.translate(0, dy);
        for (_, t) in &mut x_ticks {
            t.translate(0, dy);
        }
        for t in &mut x_desc {
            t.translate(0, dy);
        }
        parts.translate(0, dy);
    }

    let lay = Layout {
        width: fig.width,
        height: fig.height,
        title,
        subtitle,
        plot,
        tick_len,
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
