//! Colour scales: what the cells' colours show ([`Colouring`]): the class, or a quantity on
//! the viridis map over the values shown (as the dashboard's "colour by"), and the colour
//! of each cell under it.

use super::palette::{class_colour, FAILED, PENDING};
use super::{MapCell, OutcomeMapFigure, PointState, NO_VALUE_RGB};
use crate::colour::viridis;

/// What the cells' colours show.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Colouring {
    /// The outcome class, in the [`PALETTE`](super::PALETTE), with a legend of the classes present.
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
    /// Logarithmic scale (only positive values have a colour).
    pub log: bool,
    /// Fixed limits (M₁/M: 0 to 1); `None`: the smallest to the largest value shown.
    pub range: Option<(f64, f64)>,
}

/// The limits of a scale over the values shown, in scale units (log₁₀ of the value on a
/// log scale). A single value spans one unit from it, as on the dashboard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleLimits {
    /// The lower limit, in scale units.
    pub lo: f64,
    /// The upper limit, in scale units (above `lo`).
    pub hi: f64,
    /// Whether scale units are log₁₀ of the value.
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

/// The colour of a cell: its class, or its value on the scale (`limits`); failed and not
/// computed points as in the class figure, computed points without a value white.
pub fn cell_colour(fig: &OutcomeMapFigure, limits: Option<&ScaleLimits>, c: &MapCell) -> [u8; 3] {
    match (&c.state, &fig.colouring) {
        (PointState::Failed, _) => FAILED.rgb,
        (PointState::Pending, _) => PENDING.rgb,
        (PointState::Done { class, .. }, Colouring::Class) => class_colour(class),
        (PointState::Done { .. }, Colouring::Scale(scale)) => match (limits, c.value) {
            (Some(l), Some(v)) if scale.has_value(Some(v)) => l.colour(v),
            _ => NO_VALUE_RGB,
        },
    }
}
