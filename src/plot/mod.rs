//! Pictures, PNG and SVG, with plotters: pure Rust, the font embedded (DejaVu Sans, its licence
//! in `assets/`), no system libraries.
//!
//! Three kinds of chart serve every picture: marks (lines, dots, crosses, stars, with interval
//! bars and reference lines) over two axes (`marks`), a heat map of a value over two axes
//! (`heatmap`), and bars by category (`bars`). Each is written as `NAME.png` and `NAME.svg`,
//! under a title and a subtitle line, on the one frame set-up of `chart`; the axes' ticks are
//! chosen in `axis`, the legends placed in `legend`. The pictures of each command are drawn
//! from those: `job` (simulate), `orders`, `rank`, `sensitivity`, `characterize`.

mod axis;
mod bars;
mod characterize;
mod chart;
mod colours;
mod glyphs;
mod heatmap;
mod job;
mod labels;
mod legend;
mod marks;
mod orders;
mod rank;
mod sensitivity;

use std::path::PathBuf;
use std::sync::Once;

use plotters::prelude::*;

pub use axis::{linear_ticks, log_ticks, spans_decades};
pub use bars::{Bar, BarChart};
pub use characterize::characterize_pictures;
pub use colours::Colour;
pub use glyphs::Mark;
pub use heatmap::{Cell, HeatMap};
pub use job::job_pictures;
pub use labels::{key_label, quantity, setting, words};
pub use marks::{Chart, Guide, Series};
pub use orders::order_pictures;
pub use rank::rank_pictures;
pub use sensitivity::sensitivity_pictures;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid font"));
    });
}

/// Why a picture could not be written (an I/O failure).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    pub path: PathBuf,
    pub message: String,
}

const SIZE: (u32, u32) = (1000, 640);
/// Height of the title and subtitle band above each picture (px).
const TITLE_BAND: u32 = 64;
