//! # solver-core
//!
//! The physics of cabsweep: the plane 5-degree-of-freedom vibratory roller model
//! of `docs/model.md` (seat, cab, cab pitch, body, body pitch), solved in the
//! frequency domain.
//!
//! - [`params`]: the 37 parameters by their docs/model.md names, validation, warnings.
//! - [`law`]: an element's complex dynamic stiffness (docs/model.md section 11).
//! - [`model`]: the element table and M, K, C assembled from it.
//! - [`frf`]: transfer functions H(w) of the road and drum inputs (direct solve,
//!   and an independent state-space route).
//! - [`modes`]: natural frequencies, damping ratios, dominant coordinates.
//! - [`peaks`]: refined resonant peaks of a curve in a band.
//! - [`iso2631`]: the Wk, We and Wd weightings of ISO 2631-1 Annex A.
//! - [`exposure`]: a driver's day (random road, weighted rms, A(8); sections 12-13).
//! - [`expint`]: the exponential integral E1 of a complex argument, scaled.
//! - [`quadrature`]: adaptive Gauss-Kronrod on the frequency axis, with the
//!   weights of an oscillating factor.
//! - [`travel`]: static sag and the deflection of the seat and the cab mounts
//!   (section 14).
//! - [`metrics`]: everything a sweep reports for one configuration (reference route),
//!   as numbers: their names are the results' (study-spec's `Metric`).
//! - [`measured`]: a measured record's weighted rms, VDV and Welch spectrum;
//!   [`predicted`]: what the model predicts for each kind of measurement (section 15).
//! - [`drum`], [`fallbacks`]: the drum's operating point and the sweep's fallback
//!   counts, small types the modules above share.
//! - [`fast`]: the same metrics by the sweep's route; [`batch`] is its batched FRF
//!   kernel, [`qep`] and [`eigen`] its two stack eigensolvers (Rayleigh functional
//!   iteration on the quadratic eigenproblem, and Francis QR where that cannot
//!   vouch for its result).
//!
//! Invariants: no IO, no printing, no global state; depends on faer, num-complex,
//! pulp, rustfft and thiserror only (no serde, rayon, polars or indicatif).

pub mod batch;
pub mod drum;
pub mod eigen;
pub mod expint;
pub mod exposure;
pub mod fallbacks;
pub mod fast;
pub mod frf;
pub mod isa;
pub mod iso2631;
pub mod law;
pub mod measured;
pub mod metrics;
pub mod model;
pub mod modes;
pub mod params;
pub mod peaks;
pub mod predicted;
pub mod qep;
pub mod quadrature;
pub mod residues;
pub mod travel;

#[cfg(test)]
mod testing;

pub use drum::DrumPoint;
pub use fallbacks::Fallbacks;
pub use metrics::{EvalError, Excitation, Metrics, SearchOptions, evaluate};
pub use model::{Dof, Input, Model};
pub use params::{Param, ParamError, ParamKind, Params, Warning};
pub use peaks::{Band, Extremum};
