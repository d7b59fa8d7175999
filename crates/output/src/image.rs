//! PNG picture of a particle state: an orthographic projection along a view direction,
//! particles drawn far-to-near (painter's algorithm) and coloured by density in g/cm³,
//! with a colour bar, a length scale bar and a title, like the study's figures.

use std::path::Path;
use std::str::FromStr;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::colour::{decimals_for, nice_floor, nice_step, ticks, viridis};
use crate::font::{ensure_registered, FAMILY};
use crate::snapshot::Snapshot;
use crate::{OutputError, Result};

/// Direction the picture is taken from.
///
/// Axis views keep a right-handed screen with the two remaining axes in their natural
/// order: `z` shows x→ y↑ (seen from +z), `x` shows y→ z↑ (seen from +x), `y` shows
/// x→ z↑ (seen from −y), so the collision axis x stays horizontal in `z` and `y` views.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    /// Seen from +x: y to the right, z up.
    X,
    /// Seen from −y: x to the right, z up.
    Y,
    /// Seen from +z: x to the right, y up.
    Z,
    /// Seen from this direction (pointing from the scene towards the viewer); screen "up"
    /// is the projection of +z, or of +y when looking along z.
    Direction([f64; 3]),
}

impl View {
    /// Unit vectors (right, up, towards viewer).
    pub fn basis(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        match *self {
            View::Z => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
            View::X => ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
            View::Y => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
            View::Direction(d) => {
                let out = normalise(d).unwrap_or([0.0, 0.0, 1.0]);
                let hint = if out[2].abs() > 0.99 { [0.0, 1.0, 0.0] } else { [0.0, 0.0, 1.0] };
                let d = dot(hint, out);
                let up = normalise([hint[0] - d * out[0], hint[1] - d * out[1], hint[2] - d * out[2]])
                    .unwrap_or([0.0, 1.0, 0.0]);
                (cross(up, out), up, out)
            }
        }
    }

    /// Screen axis labels.
    fn axis_labels(&self) -> (&'static str, &'static str) {
        match self {
            View::Z => ("x [m]", "y [m]"),
            View::X => ("y [m]", "z [m]"),
            View::Y => ("x [m]", "z [m]"),
            View::Direction(_) => ("screen horizontal [m]", "screen vertical [m]"),
        }
    }

    /// Short description for captions, e.g. `view along z`.
    pub fn describe(&self) -> String {
        match self {
            View::X => "view along x".into(),
            View::Y => "view along y".into(),
            View::Z => "view along z".into(),
            View::Direction(d) => format!("view from ({:.2}, {:.2}, {:.2})", d[0], d[1], d[2]),
        }
    }
}

impl FromStr for View {
    type Err = String;

    /// `x`, `y`, `z`, or a direction `a,b,c`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" => Ok(View::X),
            "y" => Ok(View::Y),
            "z" => Ok(View::Z),
            other => {
                let parts: Vec<f64> = other
                    .split(',')
                    .map(|p| p.trim().parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| format!("view must be x, y, z or a direction a,b,c; got {s:?}"))?;
                match parts[..] {
                    [a, b, c] if normalise([a, b, c]).is_some() => Ok(View::Direction([a, b, c])),
                    _ => Err(format!("view direction must be three numbers, not all zero; got {s:?}")),
                }
            }
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn normalise(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(v, v).sqrt();
    (n.is_finite() && n > 0.0).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

/// What to draw and how.
#[derive(Clone, Debug)]
pub struct ImageOptions {
    /// Image width in pixels (at least 400).
    pub width: u32,
    /// Image height in pixels (at least 300).
    pub height: u32,
    /// First line of the caption (e.g. the scenario name).
    pub title: String,
    /// Second line (e.g. the time after contact); the view and particle count are added.
    pub subtitle: String,
    /// The direction the picture is taken from.
    pub view: View,
    /// Radius a particle is drawn with \[m\], normally half the lattice spacing.
    pub particle_radius: f64,
    /// Colour scale limits [kg/m³]; `None` uses the data range. Values beyond them take
    /// the end colours; the colour bar notes the data's full range.
    pub density_range: Option<(f64, f64)>,
    /// Fraction of particles that may fall outside the frame on each side of each axis
    /// (0 frames every particle). A small default keeps the bodies, not a few escaped
    /// particles, filling the picture.
    pub outlier_fraction: f64,
}

impl Default for ImageOptions {
    fn default() -> Self {
        ImageOptions {
            width: 1100,
            height: 860,
            title: String::new(),
            subtitle: String::new(),
            view: View::Z,
            particle_radius: 0.02,
            density_range: None,
            outlier_fraction: 0.002,
        }
    }
}

const TITLE_BAND: u32 = 78;
const COLOUR_BAND: u32 = 170;
const MARGIN: u32 = 18;
const X_LABEL_AREA: u32 = 58;
const Y_LABEL_AREA: u32 = 82;

/// Render `snap` to a PNG at `path`.
pub fn render_density_png(path: &Path, snap: &Snapshot, opts: &ImageOptions) -> Result<()> {
    check(snap, opts)?;
    ensure_registered();
    draw_density(BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area(), path, snap, opts)
}

/// Render `snap` as an SVG (vector figure, same layout as the PNG) at `path`.
pub fn render_density_svg(path: &Path, snap: &Snapshot, opts: &ImageOptions) -> Result<()> {
    check(snap, opts)?;
    ensure_registered();
    draw_density(SVGBackend::new(path, (opts.width, opts.height)).into_drawing_area(), path, snap, opts)
}

fn check(snap: &Snapshot, opts: &ImageOptions) -> Result<()> {
    snap.validate()?;
    if snap.is_empty() {
        return Err(OutputError::Invalid("cannot draw a snapshot without particles".into()));
    }
    if opts.width < 400 || opts.height < 300 {
        return Err(OutputError::Invalid("image must be at least 400 × 300 pixels".into()));
    }
    if !(opts.particle_radius > 0.0 && opts.particle_radius.is_finite()) {
        return Err(OutputError::Invalid("particle_radius must be > 0".into()));
    }
    Ok(())
}

fn draw_density<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    path: &Path,
    snap: &Snapshot,
    opts: &ImageOptions,
) -> Result<()> {
    let (lo, hi) = colour_limits(snap.density, opts.density_range);

    let (right, up, out) = opts.view.basis();
    let mut projected: Vec<(f64, f64, f64, usize)> =
        snap.position.iter().enumerate().map(|(k, p)| (dot(*p, right), dot(*p, up), dot(*p, out), k)).collect();
    // Farthest first, so nearer particles cover them.
    projected.sort_by(|a, b| a.2.total_cmp(&b.2));

    let draw_err = |e: &dyn std::fmt::Display| OutputError::draw(path, e);
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let (top, body) = root.split_vertically(TITLE_BAND);
    let (plot_area, bar_area) = body.split_horizontally(opts.width - COLOUR_BAND);

    let (u0, u1, v0, v1, scale) = frame(plot_area.dim_in_pixel(), &projected, opts);
    let inside = |u: f64, v: f64| (u0..=u1).contains(&u) && (v0..=v1).contains(&v);
    let outside = projected.iter().filter(|p| !inside(p.0, p.1)).count();

    let subtitle = subtitle(snap, opts, outside);
    draw_caption(&top, &opts.title, &subtitle).map_err(|e| draw_err(&e))?;

    let (xl, yl) = opts.view.axis_labels();
    let label_font = (FAMILY, 19).into_font();
    let tick_font = (FAMILY, 16).into_font();
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(u0..u1, v0..v1)
        .map_err(|e| draw_err(&e))?;
    let tick_step = nice_step((u1 - u0).min(v1 - v0), 6);
    let dec = decimals_for(tick_step);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xl)
        .y_desc(yl)
        .axis_desc_style(label_font)
        .label_style(tick_font)
        .x_labels(((u1 - u0) / tick_step) as usize + 1)
        .y_labels(((v1 - v0) / tick_step) as usize + 1)
        .x_label_formatter(&|x| format!("{x:.dec$}"))
        .y_label_formatter(&|y| format!("{y:.dec$}"))
        .draw()
        .map_err(|e| draw_err(&e))?;

    let r_px = (opts.particle_radius / scale).round().max(1.0) as i32;
    let outline = r_px >= 3;
    chart
        .draw_series(projected.iter().filter(|p| inside(p.0, p.1)).map(|&(u, v, _, k)| {
            let t = (snap.density[k] - lo) / (hi - lo);
            let [r, g, b] = viridis(t);
            let fill = RGBColor(r, g, b);
            // A darker rim separates overlapping particles and gives a sense of depth.
            let rim = RGBColor((r as f64 * 0.55) as u8, (g as f64 * 0.55) as u8, (b as f64 * 0.55) as u8);
            let rim_width = if outline { 1 } else { 0 };
            EmptyElement::at((u, v))
                + Circle::new((0, 0), r_px, fill.filled())
                + Circle::new((0, 0), r_px, rim.stroke_width(rim_width))
        }))
        .map_err(|e| draw_err(&e))?;

    draw_scale_bar(&chart, (u0, u1, v0, v1)).map_err(|e| draw_err(&e))?;
    let (dmin, dmax) = snap.density.iter().fold((f64::MAX, f64::MIN), |(a, b), &d| (a.min(d), b.max(d)));
    draw_colour_bar(&bar_area, (lo, hi), (dmin, dmax)).map_err(|e| draw_err(&e))?;
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

/// The data range shown, `(u0, u1, v0, v1)`, and metres per pixel, for a plot area of
/// `dims` pixels: equal metres per pixel on both axes, the shorter data range widened to
/// the box. The frame follows the bulk of the particles, so a few escaped ones do not
/// shrink the bodies to a dot; those left outside are counted in the caption.
fn frame(dims: (u32, u32), projected: &[(f64, f64, f64, usize)], opts: &ImageOptions) -> (f64, f64, f64, f64, f64) {
    let (pw, ph) = dims;
    let pw = pw.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1) as f64;
    let ph = ph.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1) as f64;
    let q = opts.outlier_fraction.clamp(0.0, 0.25);
    let (u0, u1) = robust_range(projected.iter().map(|p| p.0).collect(), q);
    let (v0, v1) = robust_range(projected.iter().map(|p| p.1).collect(), q);
    let pad = opts.particle_radius * 2.0 + 0.08 * (u1 - u0).max(v1 - v0);
    let scale = ((u1 - u0 + 2.0 * pad) / pw).max((v1 - v0 + 2.0 * pad) / ph); // m per pixel
    let (uc, vc) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
    let (u0, u1) = (uc - 0.5 * pw * scale, uc + 0.5 * pw * scale);
    let (v0, v1) = (vc - 0.5 * ph * scale, vc + 0.5 * ph * scale);
    (u0, u1, v0, v1, scale)
}

/// The caption's second line: the caller's subtitle, the view, the particle count and
/// how many particles lie outside the frame.
fn subtitle(snap: &Snapshot, opts: &ImageOptions, outside: usize) -> String {
    let mut parts = vec![];
    if !opts.subtitle.is_empty() {
        parts.push(opts.subtitle.clone());
    }
    parts.push(opts.view.describe());
    parts.push(format!("{} particles", snap.len()));
    if outside > 0 {
        parts.push(format!("{outside} outside the frame"));
    }
    parts.join("   ·   ")
}

/// The `q` and `1 − q` quantiles of `values` (non-empty).
fn robust_range(mut values: Vec<f64>, q: f64) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let k = ((n as f64 * q).floor() as usize).min((n - 1) / 2);
    (values[k], values[n - 1 - k])
}

/// Colour limits in kg/m³: the requested ones, or the data range widened to at least ±1 %
/// so that a uniform density still gets a readable scale.
fn colour_limits(density: &[f64], requested: Option<(f64, f64)>) -> (f64, f64) {
    let (lo, hi) = requested.unwrap_or_else(|| {
        let finite = density.iter().copied().filter(|d| d.is_finite());
        finite.fold((f64::MAX, f64::MIN), |(a, b), d| (a.min(d), b.max(d)))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let mid = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo)).max(0.01 * mid.abs()).max(1e-12);
    (mid - half, mid + half)
}

fn draw_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let centre = |size: f64, text: &str| (w as i32 - text_width(size, text)) / 2;
    if !title.is_empty() {
        area.draw(&Text::new(title.to_string(), (centre(27.0, title), 14), (FAMILY, 27).into_font()))?;
    }
    area.draw(&Text::new(
        subtitle.to_string(),
        (centre(18.0, subtitle), 50),
        (FAMILY, 18).into_font().color(&RGBColor(70, 70, 70)),
    ))?;
    Ok(())
}

/// Approximate pixel width of `text` in the embedded font.
fn text_width(size: f64, text: &str) -> i32 {
    (FAMILY, size).into_font().box_size(text).map(|(w, _)| w as i32).unwrap_or(0)
}

fn draw_scale_bar<DB: DrawingBackend>(
    chart: &ChartContext<
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    (u0, u1, v0, v1): (f64, f64, f64, f64),
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let len = nice_floor(0.22 * (u1 - u0));
    let x0 = u0 + 0.05 * (u1 - u0);
    let y = v0 + 0.05 * (v1 - v0);
    let tick = 0.012 * (v1 - v0);
    let area = chart.plotting_area();
    let style = BLACK.stroke_width(3);
    area.draw(&PathElement::new(vec![(x0, y), (x0 + len, y)], style))?;
    area.draw(&PathElement::new(vec![(x0, y - tick), (x0, y + tick)], style))?;
    area.draw(&PathElement::new(vec![(x0 + len, y - tick), (x0 + len, y + tick)], style))?;
    let label = if len >= 1.0 {
        format!("{} m", len)
    } else if len >= 0.01 {
        format!("{} cm", (len * 100.0).round())
    } else {
        format!("{} mm", (len * 1000.0).round())
    };
    let tw = text_width(17.0, &label);
    area.draw(&(EmptyElement::at((x0 + 0.5 * len, y)) + Text::new(label, (-tw / 2, -30), (FAMILY, 17).into_font())))?;
    Ok(())
}

fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (lo, hi): (f64, f64),
    (data_min, data_max): (f64, f64),
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (_, h) = area.dim_in_pixel();
    let (x0, x1) = (22, 52);
    let (y_top, y_bot) = (MARGIN as i32 + 28, h as i32 - MARGIN as i32 - X_LABEL_AREA as i32);
    let steps = (y_bot - y_top).max(1);
    for k in 0..steps {
        let t = 1.0 - (k as f64 + 0.5) / steps as f64;
        let [r, g, b] = viridis(t);
        area.draw(&Rectangle::new([(x0, y_top + k), (x1, y_top + k + 1)], RGBColor(r, g, b).filled()))?;
    }
    area.draw(&Rectangle::new([(x0, y_top), (x1, y_bot)], BLACK.stroke_width(1)))?;
    // The study's figures give density in g/cm³: kg/m³ / 1000.
    let (glo, ghi) = (lo / 1000.0, hi / 1000.0);
    let tick_values = ticks(glo, ghi, 6);
    let dec = if tick_values.len() > 1 { decimals_for(tick_values[1] - tick_values[0]) } else { 3 };
    let font = (FAMILY, 16).into_font();
    let (labels, note) = colour_bar_labels((lo, hi), (data_min, data_max), &tick_values, dec);
    for (t, text) in labels {
        let y = y_bot - (((t - glo) / (ghi - glo)) * (y_bot - y_top) as f64).round() as i32;
        area.draw(&PathElement::new(vec![(x1, y), (x1 + 6, y)], BLACK.stroke_width(1)))?;
        area.draw(&Text::new(text, (x1 + 10, y - 8), font.clone()))?;
    }
    area.draw(&Text::new("ρ [g/cm³]", (8, y_top - 30), (FAMILY, 19).into_font()))?;
    let small = (FAMILY, 14).into_font().color(&RGBColor(70, 70, 70));
    if let Some((first, second)) = note {
        area.draw(&Text::new(first, (8, y_bot + 14), small.clone()))?;
        area.draw(&Text::new(second, (8, y_bot + 32), small))?;
    }
    Ok(())
}

/// Labels of a colour bar (value in g/cm³, text) and its two-line note, if any.
pub type ColourBarLabels = (Vec<(f64, String)>, Option<(String, String)>);

/// The colour bar's labels (value in g/cm³, text) and its note. When the scale clips the
/// data, its ends are labelled with their values as "≥"/"≤" (a tick near an end gives way),
/// so the bar's top reads as what the note's maximum is clipped to, and the note gives the
/// data's range in g/cm³.
pub fn colour_bar_labels(
    (lo, hi): (f64, f64),
    (data_min, data_max): (f64, f64),
    ticks: &[f64],
    dec: usize,
) -> ColourBarLabels {
    let (glo, ghi) = (lo / 1000.0, hi / 1000.0);
    let clipped_low = data_min < lo * (1.0 - 1e-9);
    let clipped_high = data_max > hi * (1.0 + 1e-9);
    let near = |t: f64, end: f64| (t - end).abs() < 0.06 * (ghi - glo);
    let mut labels: Vec<(f64, String)> = ticks
        .iter()
        .filter(|&&t| !(clipped_high && near(t, ghi) || clipped_low && near(t, glo)))
        .map(|&t| (t, format!("{t:.dec$}")))
        .collect();
    if clipped_high {
        labels.push((ghi, format!("≥ {ghi:.3}")));
    }
    if clipped_low {
        labels.insert(0, (glo, format!("≤ {glo:.3}")));
    }
    let note = (clipped_low || clipped_high)
        .then(|| ("data reach (g/cm³):".to_string(), format!("{:.3} – {:.3}", data_min / 1000.0, data_max / 1000.0)));
    (labels, note)
}
