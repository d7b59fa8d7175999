//! Drawing a laid-out outcome map with plotters, on an SVG or a bitmap backend: cells,
//! boundaries, point marks, axes, legend and colour bar, then the text boxes of the layout.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use super::{
    cell_colour, Align, BarTick, Layout, MapCell, Mark, MarkRing, OutcomeMapFigure, PointState, Rect, TextBox,
};
use crate::colour::viridis;
use crate::font::FAMILY;

/// Where a text line's anchor goes below the top of its box, in font sizes: plotters puts
/// the bitmap font's baseline half a size below the anchor and the SVG baseline 0.76 em
/// (0.61 sizes) below it, so that in both the ink lies in the box (see [`TextBox`]).
pub(super) const PNG_TEXT_DROP: f64 = 0.22;
pub(super) const SVG_TEXT_DROP: f64 = 0.10;

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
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
pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &OutcomeMapFigure,
    lay: &Layout,
    drop: f64,
    raster: bool,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    draw_cells(root, fig, lay)?;
    draw_point_marks(root, fig, lay, raster)?;
    draw_axes(root, fig, lay)?;
    draw_legend_entries(root, lay, raster)?;
    if let Some(bar) = &lay.colour_bar {
        draw_colour_bar(root, bar.bar, bar.horizontal, &bar.ticks)?;
    }
    for t in lay.texts() {
        draw_text(root, t, drop)?;
    }
    Ok(())
}

/// Line width of class boundaries and of the crosses on failed points.
fn heavy_width(lay: &Layout) -> u32 {
    (lay.tick_size / 5).max(2)
}

/// The cells in their colours, coarse ones first, with white gaps between them.
fn draw_cells<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &OutcomeMapFigure,
    lay: &Layout,
) -> DrawResult<DB> {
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
    Ok(())
}

/// Class boundaries, × on failed points, a ring on unsettled ones, and the reference
/// points (`marks`) as open rings over everything on the plot.
fn draw_point_marks<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &OutcomeMapFigure,
    lay: &Layout,
    raster: bool,
) -> DrawResult<DB> {
    let (px, py) = (|x: f64| lay.px(x), |y: f64| lay.py(y));
    let s = lay.tick_size;
    let heavy = heavy_width(lay);
    for b in &fig.boundaries {
        line(root, (px(b[0].0), py(b[0].1)), (px(b[1].0), py(b[1].1)), BLACK, heavy)?;
    }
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
    for m in &lay.marks {
        ring(root, m.centre, m.radius, m.width, MarkRing::HALO, raster)?;
    }
    Ok(())
}

/// Axis lines and tick marks, just outside the plot.
fn draw_axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &OutcomeMapFigure,
    lay: &Layout,
) -> DrawResult<DB> {
    let p = lay.plot;
    line(root, (p.x0 - 1, p.y1), (p.x1, p.y1), BLACK, 1)?;
    if fig.y.is_some() {
        line(root, (p.x0 - 1, p.y0), (p.x0 - 1, p.y1), BLACK, 1)?;
    }
    for (i, _) in &lay.x_ticks {
        let x = lay.px(*i as f64 + 0.5);
        line(root, (x, p.y1), (x, p.y1 + lay.tick_len), BLACK, 1)?;
    }
    for (j, _) in &lay.y_ticks {
        let y = lay.py(*j as f64 + 0.5);
        line(root, (p.x0 - 1 - lay.tick_len, y), (p.x0 - 1, y), BLACK, 1)?;
    }
    Ok(())
}

/// The outline of legend swatches and of the colour bar.
const LEGEND_GREY: RGBColor = RGBColor(120, 120, 120);

/// The legend's swatches, marked like the cells they stand for.
fn draw_legend_entries<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lay: &Layout,
    raster: bool,
) -> DrawResult<DB> {
    let s = lay.tick_size;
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
                root.draw(&Rectangle::new([(sw.x0, sw.y0), (sw.x1 - 1, sw.y1 - 1)], LEGEND_GREY.stroke_width(1)))?;
                if mark == Mark::Cross {
                    let r = sw.height() / 3;
                    let w = (s / 8).max(1);
                    line(root, (centre.0 - r, centre.1 - r), (centre.0 + r, centre.1 + r), WHITE, w)?;
                    line(root, (centre.0 - r, centre.1 + r), (centre.0 + r, centre.1 - r), WHITE, w)?;
                }
            }
        }
    }
    Ok(())
}

/// The colour bar `b` in viridis, low to high along its length, with its ticks.
fn draw_colour_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    b: Rect,
    horizontal: bool,
    ticks: &[BarTick],
) -> DrawResult<DB> {
    if horizontal {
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
    root.draw(&Rectangle::new([(b.x0, b.y0), (b.x1 - 1, b.y1 - 1)], LEGEND_GREY.stroke_width(1)))?;
    for t in ticks {
        line(root, t.from, t.to, BLACK, 1)?;
    }
    Ok(())
}
