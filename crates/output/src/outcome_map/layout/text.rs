//! Text of an outcome-map figure: font sizes for a figure size ([`Metrics`]), measured
//! text boxes, and fitting a title or a label into its room (wrapping, shrinking, cutting).

use plotters::style::{FontDesc, FontFamily, FontStyle};

use super::super::{format_value, MapAxis};
use super::Rect;
use crate::font::{ensure_registered, FAMILY};

/// How a text line is anchored in its box (SVG viewers with another font keep the anchor).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    /// The text starts at the box's left edge.
    Left,
    /// The text is centred in the box.
    Centre,
    /// The text ends at the box's right edge.
    Right,
}

/// One line of text: its box is the measured advance width by one font size (the ink of
/// DejaVu Sans, ascenders and descenders included, lies inside it); `vertical` lines read
/// bottom to top, the box then being one font size wide.
#[derive(Clone, Debug, PartialEq)]
pub struct TextBox {
    /// The line as drawn (cut with an ellipsis when it did not fit).
    pub text: String,
    /// Font size in pixels.
    pub size: u32,
    /// Its box in figure pixels.
    pub rect: Rect,
    /// How the text is anchored in the box.
    pub align: Align,
    /// Reads bottom to top (the y axis label).
    pub vertical: bool,
    /// Text colour.
    pub rgb: [u8; 3],
}

impl TextBox {
    pub(super) fn translate(&mut self, dx: i32, dy: i32) {
        self.rect = self.rect.translate(dx, dy);
    }
}

/// Font sizes and spacing for a figure size: the 1100 × 760 default keeps the sizes it has
/// always had; smaller figures shrink towards 10 px type (about 7 pt at 100 dpi), larger
/// ones grow.
pub(super) struct Metrics {
    pub(super) u: f64,
    pub(super) title: u32,
    pub(super) sub: u32,
    pub(super) desc: u32,
    pub(super) tick: u32,
    pub(super) legend: u32,
    pub(super) pad: i32,
}

/// The smallest font size used anywhere.
pub(super) const MIN_FONT: u32 = 10;

impl Metrics {
    pub(super) fn of(w: u32, h: u32) -> Self {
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

pub(super) fn frac(size: u32, f: f64) -> i32 {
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

pub(super) fn text_box(text: &str, size: u32, x: i32, top: i32, align: Align) -> TextBox {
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
pub(super) fn vertical_box(text: &str, size: u32, left: i32, y: i32) -> TextBox {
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
pub(super) fn wrap(text: &str, size: u32, room: i32, lines: usize) -> Option<Vec<String>> {
    // Lists such as the subtitle's break between their items where they can.
    const ITEMS: &str = "   ·   ";
    if text.contains(ITEMS) {
        if let Some(l) = wrap_at(text, ITEMS, size, room, lines) {
            return Some(l);
        }
    }
    wrap_at(text, " ", size, room, lines)
}

pub(super) fn wrap_at(text: &str, separator: &str, size: u32, room: i32, lines: usize) -> Option<Vec<String>> {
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
pub(super) fn ellipsize(text: &str, size: u32, room: i32) -> String {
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
pub(super) fn fit(text: &str, max: u32, min: u32, room: i32, max_lines: usize) -> (u32, Vec<String>) {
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
pub(super) fn stack_lines(lines: &[String], size: u32, x: i32, top: i32, align: Align) -> (Vec<TextBox>, i32) {
    let pitch = frac(size, 1.2);
    let boxes: Vec<TextBox> =
        lines.iter().enumerate().map(|(k, l)| text_box(l, size, x, top + k as i32 * pitch, align)).collect();
    let bottom = boxes.last().map_or(top, |b| b.rect.y1);
    (boxes, bottom)
}

/// Widest label of an axis's values at `size`.
pub(super) fn widest_label(axis: &MapAxis, size: u32) -> i32 {
    axis.values.iter().map(|v| text_width(&format_value(*v), size)).max().unwrap_or(0)
}
