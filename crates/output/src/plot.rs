//! Time-series figure: kinetic energy (centre-of-mass frame) and Q(t) against time.
//!
//! Two stacked panels sharing the time axis: E_kin in joules on a linear axis (how the
//! energy is lost), and Q(t) = E_kin(t)/E_kin(start) on a logarithmic axis, because the
//! study's outcomes range from Q ≈ 1 down to Q < 0.003. First contact is marked.

use std::path::Path;

use plotters::prelude::*;

use crate::colour::{decimals_for, nice_step};
use crate::font::{ensure_registered, FAMILY};
use crate::timeseries::TimeSeries;
use crate::{OutputError, Result};

/// Size and caption of the plot.
#[derive(Clone, Debug)]
pub struct PlotOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Title above the two panels; empty for none.
    pub title: String,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions { width: 1000, height: 800, title: String::new() }
    }
}

const ENERGY_COLOUR: RGBColor = RGBColor(31, 119, 180);
const Q_COLOUR: RGBColor = RGBColor(214, 39, 40);
const CONTACT_COLOUR: RGBColor = RGBColor(120, 120, 120);

/// Render the energy and Q(t) panels of `series` to a PNG at `path`.
pub fn render_energy_png(path: &Path, series: &TimeSeries, opts: &PlotOptions) -> Result<()> {
    draw_energy(|| BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area(), path, series, opts)
}

/// The same figure as an SVG (vector) at `path`.
pub fn render_energy_svg(path: &Path, series: &TimeSeries, opts: &PlotOptions) -> Result<()> {
    draw_energy(|| SVGBackend::new(path, (opts.width, opts.height)).into_drawing_area(), path, series, opts)
}

/// (time, E_kin, Q) of a sample.
type Point = (f64, f64, f64);

/// The ranges both panels share or need: time (with the step and decimals of its labels),
/// energy, Q (log) and first contact when it is on the time axis.
struct Ranges {
    t0: f64,
    t1: f64,
    t_step: f64,
    t_dec: usize,
    e_max: f64,
    q_lo: f64,
    q_hi: f64,
    contact: Option<f64>,
}

impl Ranges {
    fn of(pts: &[Point], series: &TimeSeries) -> Self {
        let (t0, t1) = (pts[0].0, pts[pts.len() - 1].0);
        let t1 = if t1 > t0 { t1 } else { t0 + 1e-9 };
        let t0 = time_axis_start(t0, t1, series.contact_time);
        let e_max = pts.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-30) * 1.08;
        let qs: Vec<f64> = pts.iter().map(|p| p.2).filter(|q| q.is_finite() && *q > 0.0).collect();
        let q_min = qs.iter().copied().fold(1.0, f64::min);
        // At least one decade, bottom on a power of ten so the log axis reads cleanly.
        // (slightly below it, so the bottom decade's tick is inside the range and labelled).
        let q_lo = 0.98 * 10f64.powf((q_min.log10() - 0.05).floor().min(-1.0));
        let q_hi = qs.iter().copied().fold(1.0, f64::max) * 1.5;
        let t_step = nice_step(t1 - t0, 8);
        Ranges {
            t0,
            t1,
            t_step,
            t_dec: decimals_for(t_step),
            e_max,
            q_lo,
            q_hi,
            contact: series.contact_time.filter(|tc| (t0..=t1).contains(tc)),
        }
    }

    /// How many time labels.
    fn t_labels(&self) -> usize {
        ((self.t1 - self.t0) / self.t_step) as usize + 1
    }
}

type Area<DB> = DrawingArea<DB, plotters::coord::Shift>;

fn draw_energy<DB: DrawingBackend>(
    make_root: impl FnOnce() -> Area<DB>,
    path: &Path,
    series: &TimeSeries,
    opts: &PlotOptions,
) -> Result<()> {
    let pts: Vec<Point> = series
        .samples
        .iter()
        .filter(|s| s.time.is_finite() && s.kinetic_energy.is_finite())
        .map(|s| (s.time, s.kinetic_energy, series.q(s)))
        .collect();
    if pts.len() < 2 {
        return Err(OutputError::Invalid("a time-series plot needs at least two samples".into()));
    }
    ensure_registered();
    let draw_err = |e: &dyn std::fmt::Display| OutputError::draw(path, e);
    let r = Ranges::of(&pts, series);
    let root = make_root();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let root =
        if opts.title.is_empty() { root } else { root.titled(&opts.title, (FAMILY, 26)).map_err(|e| draw_err(&e))? };
    let (upper, lower) = root.split_vertically(root.dim_in_pixel().1 / 2);
    energy_panel(&upper, &pts, &r).map_err(|e| draw_err(&e))?;
    q_panel(&lower, &pts, &r).map_err(|e| draw_err(&e))?;
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

type PanelResult<DB> = std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn label_font() -> FontDesc<'static> {
    (FAMILY, 19).into_font()
}

fn tick_font() -> FontDesc<'static> {
    (FAMILY, 16).into_font()
}

/// The upper panel: E_kin(t) on a linear axis, first contact dashed.
fn energy_panel<DB: DrawingBackend>(area: &Area<DB>, pts: &[Point], r: &Ranges) -> PanelResult<DB> {
    let mut top = ChartBuilder::on(area)
        .margin(16)
        .margin_right(36)
        .margin_bottom(4)
        .x_label_area_size(36)
        .y_label_area_size(95)
        .build_cartesian_2d(r.t0..r.t1, 0.0..r.e_max)?;
    let t_dec = r.t_dec;
    top.configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(r.t_labels())
        .x_label_formatter(&|t| format!("{t:.t_dec$}"))
        .y_label_formatter(&|e| format_energy(*e))
        .y_desc("kinetic energy, CoM frame [J]")
        .axis_desc_style(label_font())
        .label_style(tick_font())
        .draw()?;
    top.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), ENERGY_COLOUR.stroke_width(2)))?
        .label("E_kin(t)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], ENERGY_COLOUR.stroke_width(2)));
    if let Some(tc) = r.contact {
        top.draw_series(DashedLineSeries::new(vec![(tc, 0.0), (tc, r.e_max)], 6, 4, CONTACT_COLOUR.stroke_width(1)))?
            .label("first contact")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], CONTACT_COLOUR.stroke_width(1)));
    }
    top.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font(tick_font())
        .draw()
}

/// The lower panel: Q(t) on a log axis with Q(end) marked, first contact dashed.
fn q_panel<DB: DrawingBackend>(area: &Area<DB>, pts: &[Point], r: &Ranges) -> PanelResult<DB> {
    let (q_lo, q_hi) = (r.q_lo, r.q_hi);
    let mut bottom = ChartBuilder::on(area)
        .margin(16)
        .margin_right(36)
        .margin_top(4)
        .x_label_area_size(58)
        .y_label_area_size(95)
        .build_cartesian_2d(
            r.t0..r.t1,
            (q_lo..q_hi).log_scale().with_key_points(log_ticks(q_lo, q_hi)).with_light_points(log_minor(q_lo, q_hi)),
        )?;
    let t_dec = r.t_dec;
    bottom
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(r.t_labels())
        .x_label_formatter(&|t| format!("{t:.t_dec$}"))
        .y_label_formatter(&|q| format_q(*q))
        .x_desc("simulated time [s]")
        .y_desc("Q(t) = E_kin(t) / E_kin(0)")
        .axis_desc_style(label_font())
        .label_style(tick_font())
        .draw()?;
    bottom
        .draw_series(LineSeries::new(
            pts.iter().filter(|p| p.2.is_finite() && p.2 > 0.0).map(|p| (p.0, p.2.max(q_lo))),
            Q_COLOUR.stroke_width(2),
        ))?
        .label("Q(t)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], Q_COLOUR.stroke_width(2)));
    if let Some(tc) = r.contact {
        bottom.draw_series(DashedLineSeries::new(
            vec![(tc, q_lo), (tc, q_hi)],
            6,
            4,
            CONTACT_COLOUR.stroke_width(1),
        ))?;
    }
    let q_end = pts[pts.len() - 1].2;
    if q_end.is_finite() {
        bottom
            .draw_series(std::iter::once(Circle::new((r.t1, q_end.max(q_lo)), 4, Q_COLOUR.filled())))?
            .label(format!("Q(end) = {}", format_q_value(q_end)))
            .legend(|(x, y)| Circle::new((x + 12, y), 4, Q_COLOUR.filled()));
    }
    bottom
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font(tick_font())
        .draw()
}

/// Labelled ticks inside [lo, hi]: 1, 2 and 5 of each decade up to four decades (the
/// usual Q range 0.1–1 spans three powers of ten once padded, and decades alone left it
/// with two labels), then decades, and 1, 2, 3, 5, 7 within a single decade.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mantissas: &[f64] = match b - a {
        ..=1 => &[1.0, 2.0, 3.0, 5.0, 7.0],
        2..=4 => &[1.0, 2.0, 5.0],
        _ => &[1.0],
    };
    (a..=b)
        .flat_map(|e| mantissas.iter().map(move |m| m * 10f64.powi(e)))
        .filter(|v| (lo * (1.0 - 1e-9)..=hi * (1.0 + 1e-9)).contains(v))
        .collect()
}

/// 1…9 × each decade, for the light grid lines.
fn log_minor(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (a..=b).flat_map(|e| (1..10).map(move |m| m as f64 * 10f64.powi(e))).filter(|v| (lo..=hi).contains(v)).collect()
}

fn format_energy(e: f64) -> String {
    if e == 0.0 {
        "0".into()
    } else if (1e-2..1e5).contains(&e.abs()) {
        let dec = if e.abs() >= 100.0 {
            0
        } else if e.abs() >= 1.0 {
            1
        } else {
            3
        };
        format!("{e:.dec$}")
    } else {
        format!("{e:.1e}")
    }
}

/// Log-axis tick labels: 1, 0.5, 0.01 …, 1e-4 and below in exponent form.
fn format_q(q: f64) -> String {
    if q >= 1e-3 {
        let dec = (-(q.log10() + 1e-9).floor()).max(0.0) as usize;
        format!("{q:.dec$}")
    } else {
        format!("{q:.0e}")
    }
}

fn format_q_value(q: f64) -> String {
    if q >= 0.01 {
        format!("{q:.3}")
    } else {
        format!("{q:.2e}")
    }
}

/// Where the time axis starts: at the first sample, or a little before it when first
/// contact is at (or within 3 % of) the start, so that its line is not drawn on the axis.
pub fn time_axis_start(t0: f64, t1: f64, contact: Option<f64>) -> f64 {
    let pad = 0.03 * (t1 - t0);
    match contact {
        Some(tc) if (t0..t0 + pad).contains(&tc) => tc - pad,
        _ => t0,
    }
}

#[cfg(test)]
mod tests {

    /// Issue 19, item 7: first contact at the first sample was drawn on the y axis.
    #[test]
    fn first_contact_at_the_start_is_off_the_axis() {
        assert!(super::time_axis_start(0.0, 0.1, Some(0.0)) < 0.0);
        assert!(super::time_axis_start(0.0, 0.1, Some(0.001)) < 0.0);
        assert_eq!(super::time_axis_start(0.0, 0.1, Some(0.05)), 0.0, "a contact well inside leaves the axis alone");
        assert_eq!(super::time_axis_start(0.0, 0.1, None), 0.0);
    }

    use super::log_ticks;

    /// The Q axis of the study's runs (Q from ~1 down to 0.5, 0.1, 0.003 or 1e-5, padded as
    /// `render_energy_png` pads it) gets at least four labelled ticks, all inside the range.
    #[test]
    fn q_axis_has_enough_ticks() {
        for (lo, hi) in [(0.098, 1.5), (0.0098, 1.5), (0.00098, 1.5), (0.98e-5, 1.5)] {
            let t = log_ticks(lo, hi);
            assert!(t.len() >= 4, "{lo}..{hi}: {t:?}");
            assert!(t.iter().all(|v| (lo..=hi).contains(v)), "{lo}..{hi}: {t:?}");
        }
    }
}
