//! Figures as SVG and PNG, drawn with plotters in one embedded font (no system fonts needed):
//! the paper's Figs. 6–10 and the energy, attitude-error and force plots of one run
//! ([`plot_run`]), and the stability map of a parameter sweep ([`plot_stability_map`],
//! [`plot_spectral_abscissa`]).

mod canvas;
mod font;
mod legend;
mod limbs;
mod lines;
mod map;
mod run;
mod stability;
mod table;
mod ticks;

pub use canvas::save;
pub use legend::{Entry, Key};
pub use lines::{COLORS, LineFigure, Panel, x_range};
pub use map::{Curve, MapFigure};
pub use run::plot_run;
pub use stability::{plot_spectral_abscissa, plot_stability_map};
pub use table::Table;
