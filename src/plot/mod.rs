//! SVG figures: the flight's time histories, ground track and altitude–downrange profile
//! ([`flight_figures`]), the Monte Carlo dispersion ([`montecarlo_figures`]) and the design
//! sweeps ([`sweep_figure`]), built from public pieces ([`Figure`], [`Panel`], [`Histogram`],
//! [`Guide`]) for anyone adding a figure.
//!
//! The SVG is written by hand rather than through a plotting crate: text is plain `<text>`
//! (no font needed to write it, so it works on machines with no fonts installed), every
//! series is a `<g class="series …">` so tests can count them, numbers are printed with one
//! decimal (the same input always gives the same bytes), and files are written atomically.
//! Axis labels carry their units; ticks fall on 1, 2 or 5 × 10ᵏ.

mod chart;
mod flight;
mod svg;
mod ticks;

pub use chart::{Figure, Guide, Histogram, Panel};
pub use flight::{flight_figures, great_circle_m, FLIGHT_FIGURES};
pub use ticks::Ticks;
