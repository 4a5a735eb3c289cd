//! The SVG figures of a run: a stack of panels over one time axis, with the ground break and
//! the landings marked on each panel and the airborne phases shaded.
//!
//! - [`axis`]: the axis ranges, ticks and tick labels (linear and log);
//! - [`figure`]: the figure itself, its panels, lines, markers and legends, written as SVG;
//! - [`saff`] and [`whole_body`]: what is plotted for each kind of run.
//!
//! Labels are written as SVG `<text>` elements and laid out with plotters' built-in size
//! estimate, so no font is needed to build the program or to write the figure: the SVG viewer
//! renders the text with its own sans-serif font.

mod axis;
mod figure;
mod saff;
mod whole_body;

pub use saff::plot_saff;
pub use whole_body::plot_whole_body;
