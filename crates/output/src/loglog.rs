//! Log–log scatter plot with connected, labelled series: error against cost figures for
//! the convergence benchmark (`accrete bench convergence`).

use std::path::Path;

use plotters::prelude::*;

use crate::font::{ensure_registered, FAMILY};
use crate::{OutputError, Result};

/// One series: points (x, y, point label), drawn in the given order and joined by a line.
#[derive(Clone, Debug)]
pub struct LogLogSeries {
    /// Legend text of the series.
    pub label: String,
    /// (x, y, text written beside the point); points with x or y not positive and finite
    /// are left out.
    pub points: Vec<(f64, f64, String)>,
}

/// Size, title and axis labels of a log–log plot.
#[derive(Clone, Debug)]
pub struct LogLogOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Title above the plot; empty for none.
    pub title: String,
    /// Label of the horizontal axis, with units.
    pub x_label: String,
    /// Label of the vertical axis, with units.
    pub y_label: String,
}

impl Default for LogLogOptions {
    fn default() -> Self {
        LogLogOptions { width: 1000, height: 750, title: String::new(), x_label: String::new(), y_label: String::new() }
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Range [lo, hi] widened to whole decades.
fn decades(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo.is_finite() && hi > 0.0).then(|| (10f64.powf(lo.log10().floor()), 10f64.powf((hi.log10() + 1e-9).ceil())))
}

/// Draw `series` on log–log axes to a PNG at `path`. Non-positive or non-finite points are
/// skipped; at least one point must remain.
pub fn render_loglog_png(path: &Path, series: &[LogLogSeries], opts: &LogLogOptions) -> Result<()> {
    let ok = |x: f64, y: f64| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
    let all = || series.iter().flat_map(|s| s.points.iter()).filter(|p| ok(p.0, p.1));
    let (Some((x0, x1)), Some((y0, y1))) = (decades(all().map(|p| p.0)), decades(all().map(|p| p.1))) else {
        return Err(OutputError::Invalid("a log–log plot needs at least one positive point".into()));
    };
    ensure_registered();
    let draw_err = |e: &dyn std::fmt::Display| OutputError::draw(path, e);
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let root =
        if opts.title.is_empty() { root } else { root.titled(&opts.title, (FAMILY, 24)).map_err(|e| draw_err(&e))? };
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .margin_right(40)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| draw_err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_desc(opts.x_label.as_str())
        .y_desc(opts.y_label.as_str())
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .axis_desc_style((FAMILY, 19))
        .label_style((FAMILY, 16))
        .draw()
        .map_err(|e| draw_err(&e))?;
    for (k, s) in series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let pts: Vec<&(f64, f64, String)> = s.points.iter().filter(|p| ok(p.0, p.1)).collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))
            .map_err(|e| draw_err(&e))?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|p| {
                EmptyElement::at((p.0, p.1))
                    + Circle::new((0, 0), 4, colour.filled())
                    + Text::new(p.2.clone(), (6, -16), (FAMILY, 13).into_font().color(&colour))
            }))
            .map_err(|e| draw_err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font((FAMILY, 16))
        .draw()
        .map_err(|e| draw_err(&e))?;
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}
