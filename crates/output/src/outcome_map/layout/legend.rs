//! The legend of an outcome-map figure: the class entries (or the colour bar of a
//! quantity with the states beside it) and the marks' entry, as a column right of the
//! plot or as rows below it.

use super::super::{
    class_style, fallback_colour, format_value, ColourScale, Colouring, MapCell, OutcomeMapFigure, PointState,
    ScaleLimits, FAILED, PALETTE, PENDING,
};
use super::text::{fit, frac, stack_lines, text_box, text_width, Align, Metrics, TextBox, MIN_FONT};
use super::Rect;
use crate::colour::ticks as nice_ticks;

/// What is drawn on a legend swatch besides its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Nothing: the swatch is filled with its colour.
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
    /// The swatch's box.
    pub swatch: Rect,
    /// The swatch's colour.
    pub rgb: [u8; 3],
    /// What is drawn on the swatch.
    pub mark: Mark,
    /// The first line of the entry's text.
    pub text: TextBox,
    /// Further lines of a text too long for one (the marks' label), below `text`.
    pub more: Vec<TextBox>,
}

/// A tick of the colour bar: the mark (a line from `from` to `to`) and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct BarTick {
    /// The value of the quantity at the tick.
    pub value: f64,
    /// One end of the tick mark, in figure pixels.
    pub from: (i32, i32),
    /// The other end.
    pub to: (i32, i32),
    /// The value as written beside the tick.
    pub label: TextBox,
}

/// The colour bar of a figure coloured by a quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourBar {
    /// The quantity and its unit (one or two lines).
    pub label: Vec<TextBox>,
    /// The bar's box.
    pub bar: Rect,
    /// Low values at the left (horizontal bar) or the bottom (vertical bar).
    pub horizontal: bool,
    /// The labelled ticks.
    pub ticks: Vec<BarTick>,
    /// `None` when no point has a value yet.
    pub limits: Option<ScaleLimits>,
}

/// The legend's parts, placed relative to (0, 0), and their bounding box.
#[derive(Clone, Debug, Default)]
pub(super) struct LegendParts {
    pub(super) title: Option<TextBox>,
    pub(super) entries: Vec<LegendEntry>,
    pub(super) bar: Option<ColourBar>,
    pub(super) bounds: Rect,
}

impl LegendParts {
    pub(super) fn translate(&mut self, dx: i32, dy: i32) {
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

    pub(super) fn recompute_bounds(&mut self) {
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
pub(super) fn entry(text: &str, rgb: [u8; 3], mark: Mark, size: u32) -> LegendEntry {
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
pub(super) fn mark_entry(label: &str, size: u32, room: i32) -> LegendEntry {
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

pub(super) fn translate_entry(mut e: LegendEntry, dx: i32, dy: i32) -> LegendEntry {
    e.swatch = e.swatch.translate(dx, dy);
    e.text.translate(dx, dy);
    for t in &mut e.more {
        t.translate(dx, dy);
    }
    e
}

/// How far below an entry's top the next entry goes.
pub(super) fn entry_step(e: &LegendEntry, pitch: i32) -> i32 {
    e.more.last().map_or(pitch, |t| t.rect.y1 - e.text.rect.y0 + pitch - e.text.size as i32)
}

/// The entries for the class colouring: classes present in palette order, failed and not
/// computed points, then the ring of unsettled points.
pub(super) fn class_entries(cells: &[MapCell], size: u32) -> Vec<LegendEntry> {
    let mut keys: Vec<(usize, String, [u8; 3], Mark)> = Vec::new();
    let mut unsettled = false;
    let (failed, pending) = (FAILED, PENDING);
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
pub(super) const MARK_SWATCH_RGB: [u8; 3] = [150, 150, 150];

pub(super) const UNSETTLED_LABEL: &str = "not settled at the end";

/// Legend text of computed points without a value of the colouring's quantity.
pub const NO_VALUE_LABEL: &str = "no value";

/// Colour of computed points without a value (as on the dashboard).
pub const NO_VALUE_RGB: [u8; 3] = [255, 255, 255];

/// The entries beside a colour bar: the states of points that have no colour of the scale.
pub(super) fn state_entries(cells: &[MapCell], scale: &ColourScale, size: u32) -> Vec<LegendEntry> {
    let (failed, pending) = (FAILED, PENDING);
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
pub(super) fn bar_tick_values(limits: &ScaleLimits) -> Vec<f64> {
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
pub(super) fn thin_ticks(
    values: &[f64],
    limits: &ScaleLimits,
    len: i32,
    size: u32,
    horizontal: bool,
) -> Vec<(f64, i32, String)> {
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
pub(super) fn colour_bar(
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
pub(super) fn legend_column(fig: &OutcomeMapFigure, m: &Metrics, avail_h: i32, max_h: i32, max_w: i32) -> LegendParts {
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
pub(super) fn legend_rows(fig: &OutcomeMapFigure, m: &Metrics, avail_w: i32) -> Option<LegendParts> {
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
pub(super) fn push_mark_entry(fig: &OutcomeMapFigure, entries: &mut Vec<LegendEntry>, size: u32, room: i32) {
    if fig.marks.is_empty() {
        return;
    }
    let widest = entries.iter().map(|e| e.text.rect.x1).max().unwrap_or(0);
    entries.push(mark_entry(&fig.mark_label, size, widest.max(room)));
}

/// The value of a computed cell (others have none).
pub(super) fn done_value(c: &MapCell) -> Option<f64> {
    match c.state {
        PointState::Done { .. } => c.value,
        _ => None,
    }
}
