//! Files for people: what a planetary scientist opens after an accrete run.
//!
//! This crate owns the on-disk presentation formats and nothing else:
//! - [`vtu`]: VTK XML UnstructuredGrid snapshots (`.vtu`, one VTK_VERTEX cell per particle)
//!   and the `.pvd` collection that lets ParaView play them as a time series;
//! - [`image`]: PNG pictures of a particle state projected along a view direction,
//!   coloured by density in g/cm³ with a colour bar and a length scale bar;
//! - [`plot`]: PNG time-series plots of the kinetic energy and Q(t);
//! - [`timeseries`]: the per-step series behind the plot and its CSV form;
//! - [`outcome_map`]: a sweep's outcome map as an SVG or PNG figure, and the class palette.
//!
//! It depends on no simulation crate: callers hand in a [`Snapshot`] (borrowed plain
//! slices) or a [`TimeSeries`], so the kernel can change its memory layout freely.
//! Text in the figures uses an embedded DejaVu Sans (see `fonts/README.md`), so images
//! render identically on machines without system fonts.

pub mod colour;
mod font;
pub mod image;
pub mod loglog;
pub mod outcome_map;
pub mod plot;
pub mod snapshot;
pub mod timeseries;
pub mod vtu;

pub use image::{render_density_png, render_density_svg, ImageOptions, View};
pub use plot::{render_energy_png, render_energy_svg, PlotOptions};
pub use snapshot::{OwnedSnapshot, PlasticState, Snapshot};
pub use timeseries::{TimeSample, TimeSeries};
pub use vtu::{write_pvd, write_vtu, Encoding, SnapshotSeries};

use std::path::PathBuf;

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be created, written or moved into place.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The plotting backend or the PNG encoder failed.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The figure's file, or what the figure is when it is drawn in memory.
        path: PathBuf,
        /// The backend's error.
        message: String,
    },
    /// The input cannot be written or drawn (arrays of different lengths, a non-finite
    /// position, a figure size out of range, …); the text says what.
    #[error("invalid input: {0}")]
    Invalid(String),
}

impl OutputError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        OutputError::Io { path: path.into(), source }
    }

    pub(crate) fn draw(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        OutputError::Draw { path: path.into(), message: e.to_string() }
    }
}

/// The result of this crate's writers and renderers.
pub type Result<T> = std::result::Result<T, OutputError>;
