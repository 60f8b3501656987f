//! # analysis
//!
//! Designs and statistics over many evaluations of a model, with no physics and
//! no IO: what a sensitivity study or a space-filling sweep needs around the
//! solver.
//!
//! - [`design`]: points of a Sobol sequence and of a Latin hypercube in the unit
//!   cube, each computable from its index alone, so that threads, chunks and
//!   shards share no state and a design is reproducible from its seed.
//! - [`sobol_indices`]: the Saltelli design (matrices A, B and the A_B^(i) mixes
//!   from one 2d-dimensional Sobol sequence), first-order and total indices by
//!   Jansen's estimators, bootstrap percentile intervals.
//! - [`oat`]: one-at-a-time elasticities `d ln f / d ln p` by central differences.
//! - [`pareto`]: the non-dominated set of rows under several objectives to minimise.
//! - [`shares`]: the fewest parameters that explain a share of the variance.
//! - [`optimize`]: a constrained local search without derivatives (COBYLA), over
//!   variables scaled to their ranges, each point evaluated once, deterministic.
//! - [`robust`]: the keyed draws of production tolerances (a Latin hypercube per
//!   configuration and scenario), the normal quantile function, and a metric's
//!   worst, mean, quantiles and exceedance share over a configuration's cases.
//! - [`calibrate`]: a bounded nonlinear least-squares fit (MPFIT's Levenberg-Marquardt)
//!   and the uncertainty of its estimate: sigma, correlations, what is not identifiable.
//! - [`rng`]: SplitMix64, whose mix is the hash of the keyed designs and samples.
//!
//! The tests check each against an independent reference: the net property of
//! Sobol points, the closed-form Sobol indices of the Ishigami function, power
//! laws for the elasticities, and a brute-force dominance check for the fronts.

pub mod calibrate;
pub mod design;
pub mod oat;
pub mod optimize;
pub mod pareto;
pub mod rng;
pub mod robust;
pub mod shares;
pub mod sobol_indices;

pub use design::{DesignError, LatinHypercube, SobolSequence};
pub use sobol_indices::{Estimate, Jansen, Saltelli};
