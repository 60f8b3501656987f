//! Designs: every set of evaluations a study asks for, numbered `0..len`, each
//! index mapped to the values of the design's columns and the parameters to
//! evaluate. The driver needs nothing else to evaluate, chunk, shard and resume
//! any of them.

use analysis::Saltelli;
use analysis::oat::factors;
use solver_core::{Param, Params};
use study_spec::{SobolInput, Study};

/// A numbered set of evaluations.
pub trait Design: Sync {
    /// How many evaluations.
    fn len(&self) -> u64;
    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Evaluation `index`: the values of the design's columns and the parameters.
    fn point(&self, index: u64) -> (Vec<f64>, Params);
}

/// The study's grid points or samples (`Study::config`).
pub struct Grid<'a>(pub &'a Study);

impl Design for Grid<'_> {
    fn len(&self) -> u64 {
        self.0.len()
    }

    fn point(&self, index: u64) -> (Vec<f64>, Params) {
        let c = self.0.config(index);
        (c.axis_values, c.params)
    }
}

/// The Saltelli design of a Sobol analysis: evaluation `k` is slot `k % (d + 2)` of
/// design row `k / (d + 2)`; its columns are the inputs' values.
pub struct SaltelliDesign {
    base: Params,
    inputs: Vec<SobolInput>,
    design: Saltelli,
}

impl SaltelliDesign {
    /// The design of `samples` rows over `inputs` about `base`.
    pub fn new(
        base: Params,
        inputs: &[SobolInput],
        samples: u64,
    ) -> Result<Self, analysis::DesignError> {
        Ok(Self { base, inputs: inputs.to_vec(), design: Saltelli::new(samples, inputs.len())? })
    }

    /// Evaluations per design row.
    pub fn width(&self) -> u64 {
        self.inputs.len() as u64 + 2
    }
}

impl Design for SaltelliDesign {
    fn len(&self) -> u64 {
        self.design.len()
    }

    fn point(&self, index: u64) -> (Vec<f64>, Params) {
        let d = self.inputs.len();
        let (mut buf, mut u) = (vec![0.0; 2 * d], vec![0.0; d]);
        self.design.point(index, &mut buf, &mut u);
        let mut p = self.base;
        let values: Vec<f64> = self
            .inputs
            .iter()
            .zip(&u)
            .map(|(i, &t)| {
                let v = i.lo + (i.hi - i.lo) * t;
                p.set(i.param, v);
                v
            })
            .collect();
        (values, p)
    }
}

/// The points of a one-at-a-time analysis: the baseline, then each parameter times
/// `1 + step` and `1 - step` in turn; its columns are the parameters' values.
pub struct OatDesign {
    base: Params,
    params: Vec<Param>,
    factors: [f64; 2],
}

impl OatDesign {
    /// The design of `params` about `base` with relative `step`.
    pub fn new(base: Params, params: &[Param], step: f64) -> Self {
        Self { base, params: params.to_vec(), factors: factors(step) }
    }
}

impl Design for OatDesign {
    fn len(&self) -> u64 {
        1 + 2 * self.params.len() as u64
    }

    fn point(&self, index: u64) -> (Vec<f64>, Params) {
        let mut p = self.base;
        if index > 0 {
            let k = ((index - 1) / 2) as usize;
            let q = self.params[k];
            p.set(q, p.get(q) * self.factors[((index - 1) % 2) as usize]);
        }
        (self.params.iter().map(|&q| p.get(q)).collect(), p)
    }
}
