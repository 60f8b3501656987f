//! A constrained local search without derivatives: Powell's COBYLA (the `cobyla`
//! crate, a pure-Rust port of NLopt 2.7.1's) over variables scaled to `[0, 1]`
//! (linearly, or in `ln v`), with constraints `c_k(x) >= 0`.
//!
//! The caller's function is evaluated once per point, however often COBYLA asks for
//! the objective and each constraint there, in the order COBYLA visits the points:
//! a search is deterministic, bit for bit, for a deterministic function. Its result
//! is the best point it evaluated by this crate's own rule ([`Outcome::best`]), not
//! COBYLA's last: the feasible one of least objective, else the least infeasible.

use std::cell::RefCell;

/// A variable: its range, and whether it is searched in `ln v` (`lo > 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// The smallest value.
    pub lo: f64,
    /// The largest.
    pub hi: f64,
    /// Searched uniformly in `ln v`.
    pub log: bool,
}

impl Variable {
    /// The value at `u` in `[0, 1]` of the range.
    pub fn at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * u).exp().clamp(self.lo, self.hi)
        } else {
            (self.lo + (self.hi - self.lo) * u).clamp(self.lo, self.hi)
        }
    }

    /// Where `v` lies in the range, from 0 to 1 (clamped).
    pub fn unit(&self, v: f64) -> f64 {
        let u = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        if u.is_finite() { u.clamp(0.0, 1.0) } else { 0.0 }
    }
}

/// One local search.
#[derive(Clone, Debug)]
pub struct Search {
    /// The variables.
    pub variables: Vec<Variable>,
    /// Where it starts, in the variables' units (clamped into their ranges).
    pub start: Vec<f64>,
    /// The number of constraints the function returns.
    pub constraints: usize,
    /// Evaluations at most.
    pub max_evaluations: usize,
    /// Relative tolerance: on the objective's change, and on the step, as a
    /// fraction of each variable's range.
    pub tolerance: f64,
}

/// What the function says of a point: the objective, minimised, and the
/// constraints, each `>= 0` where it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    /// The objective.
    pub objective: f64,
    /// The constraints.
    pub constraints: Vec<f64>,
}

impl Value {
    /// The largest violation, 0 where every constraint holds.
    pub fn violation(&self) -> f64 {
        self.constraints.iter().fold(0.0, |v, &c| if c < 0.0 { v.max(-c) } else { v })
    }
}

/// How a search ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The index of the best point evaluated (in evaluation order): the feasible one
    /// of least objective, else the one of least violation; `None` when nothing was
    /// evaluated.
    pub best: Option<usize>,
    /// The points evaluated, in order, in the variables' units, with their values.
    pub points: Vec<(Vec<f64>, Value)>,
    /// Whether it met its tolerance (else it stopped at `max_evaluations`, or COBYLA
    /// gave up).
    pub converged: bool,
    /// How it ended, in words.
    pub status: String,
}

/// Runs `search` on `f`, which is called once per point COBYLA visits, and at most
/// `max_evaluations` times.
pub fn minimize(search: &Search, f: impl FnMut(&[f64]) -> Value) -> Outcome {
    let vars = &search.variables;
    let n = vars.len();
    let natural = |u: &[f64]| -> Vec<f64> { vars.iter().zip(u).map(|(v, &x)| v.at(x)).collect() };
    let points: RefCell<Vec<(Vec<f64>, Value)>> = RefCell::new(Vec::new());
    let units: RefCell<Vec<Vec<u64>>> = RefCell::new(Vec::new());
    let f = RefCell::new(f);
    // The value at unit point `u`: computed once, however often it is asked for.
    let value_at = |u: &[f64]| -> Value {
        let key: Vec<u64> = u.iter().map(|x| x.to_bits()).collect();
        if let Some(k) = units.borrow().iter().rposition(|p| *p == key) {
            return points.borrow()[k].1.clone();
        }
        // Past the budget COBYLA may still ask for a few points (it counts its calls
        // of the objective alone): they are not evaluated, and are the worst there is.
        if points.borrow().len() >= search.max_evaluations {
            return Value {
                objective: f64::MAX / 4.0,
                constraints: vec![-1e30; search.constraints],
            };
        }
        let x = natural(u);
        let mut v = (f.borrow_mut())(&x);
        // A value that is not a number is no use to a linear model: the point is the
        // worst there is, and infeasible.
        if !v.objective.is_finite() {
            v.objective = f64::MAX / 4.0;
        }
        for c in &mut v.constraints {
            if !c.is_finite() {
                *c = -1e30;
            }
        }
        units.borrow_mut().push(key);
        points.borrow_mut().push((x, v.clone()));
        v
    };
    let objective = |u: &[f64], _: &mut ()| value_at(u).objective;
    let constraint = |k: usize| move |u: &[f64], _: &mut ()| value_at(u).constraints[k];
    let closures: Vec<_> = (0..search.constraints).map(constraint).collect();
    let cons: Vec<&dyn cobyla::Func<()>> =
        closures.iter().map(|c| c as &dyn cobyla::Func<()>).collect();
    let start: Vec<f64> = vars.iter().zip(&search.start).map(|(v, &x)| v.unit(x)).collect();
    let stop = cobyla::StopTols {
        ftol_rel: search.tolerance,
        xtol_abs: vec![search.tolerance; n],
        ..cobyla::StopTols::default()
    };
    let result = cobyla::minimize(
        objective,
        &start,
        &vec![(0.0, 1.0); n],
        &cons,
        (),
        search.max_evaluations,
        cobyla::RhoBeg::All(0.25),
        Some(stop),
    );
    let (converged, status) = match result {
        Ok((s, _, _)) => {
            use cobyla::SuccessStatus::*;
            (matches!(s, Success | FtolReached | XtolReached), format!("{s:?}"))
        }
        // The steps have come down to round-off: as converged as it can be.
        Err((cobyla::FailStatus::RoundoffLimited, _, _)) => (true, "RoundoffLimited".to_owned()),
        Err((e, _, _)) => (false, format!("{e:?}")),
    };
    let points = points.into_inner();
    let best = best_of(&points);
    Outcome { best, points, converged, status }
}

/// The best of `points`: the feasible one of least objective, else the one of least
/// violation; the first of equals.
fn best_of(points: &[(Vec<f64>, Value)]) -> Option<usize> {
    let key = |v: &Value| {
        let violation = v.violation();
        if violation == 0.0 { (0.0, v.objective) } else { (violation, 0.0) }
    };
    (0..points.len()).reduce(|a, b| {
        let (ka, kb) = (key(&points[a].1), key(&points[b].1));
        if kb.0.total_cmp(&ka.0).then(kb.1.total_cmp(&ka.1)).is_lt() { b } else { a }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn search(variables: Vec<Variable>, start: Vec<f64>, constraints: usize) -> Search {
        Search { variables, start, constraints, max_evaluations: 2000, tolerance: 1e-9 }
    }

    const UNIT: Variable = Variable { lo: 0.0, hi: 1.0, log: false };

    #[test]
    fn an_interior_minimum_is_found_to_the_tolerance() {
        // (x - 0.3)^2 + 10 (y - 0.7)^2: the minimum (0.3, 0.7), a closed form; the
        // search stops within its tolerance of it (1e-9 of the range; 1e-6 asserted).
        let s = search(vec![UNIT, UNIT], vec![0.9, 0.1], 0);
        let o = minimize(&s, |x| Value {
            objective: (x[0] - 0.3).powi(2) + 10.0 * (x[1] - 0.7).powi(2),
            constraints: vec![],
        });
        let x = &o.points[o.best.unwrap()].0;
        assert!(o.converged, "{}", o.status);
        assert!((x[0] - 0.3).abs() < 1e-6 && (x[1] - 0.7).abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn an_active_constraint_holds_the_minimum_on_it() {
        // min -(x + y) with x + 2 y <= 1 on [0, 1]^2: the vertex (1, 0), where the
        // constraint and the bound x <= 1 meet (linear programming, by hand).
        let s = search(vec![UNIT, UNIT], vec![0.1, 0.1], 1);
        let o = minimize(&s, |x| Value {
            objective: -(x[0] + x[1]),
            constraints: vec![1.0 - x[0] - 2.0 * x[1]],
        });
        let (x, v) = &o.points[o.best.unwrap()];
        assert!(v.violation() == 0.0);
        assert!((x[0] - 1.0).abs() < 1e-6 && x[1].abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn a_log_variable_is_searched_in_its_logarithm_and_the_search_repeats_bit_for_bit() {
        // (ln v - ln 40)^2 over 1..1000 in ln v: the minimum at 40 (closed form).
        let var = Variable { lo: 1.0, hi: 1000.0, log: true };
        let s = search(vec![var], vec![900.0], 0);
        let f =
            |x: &[f64]| Value { objective: (x[0].ln() - 40f64.ln()).powi(2), constraints: vec![] };
        let (a, b) = (minimize(&s, f), minimize(&s, f));
        let x = a.points[a.best.unwrap()].0[0];
        assert!((x / 40.0 - 1.0).abs() < 1e-6, "{x}");
        let bits =
            |o: &Outcome| -> Vec<u64> { o.points.iter().map(|p| p.0[0].to_bits()).collect() };
        assert_eq!(bits(&a), bits(&b));
    }

    #[test]
    fn a_search_stopped_at_its_limit_is_not_converged_and_each_point_is_evaluated_once() {
        let mut calls = 0;
        let s = Search { max_evaluations: 12, ..search(vec![UNIT, UNIT, UNIT], vec![1.0; 3], 1) };
        let o = minimize(&s, |x| {
            calls += 1;
            Value {
                objective: x.iter().map(|v| (v - 0.123).powi(2)).sum(),
                constraints: vec![x[0] - 0.5],
            }
        });
        assert!(!o.converged, "{}", o.status);
        assert_eq!(calls, o.points.len());
        assert_eq!(o.points.len(), 12, "the budget, and not one more");
    }

    #[test]
    fn with_nothing_feasible_the_least_infeasible_point_is_the_best() {
        // x >= 2 on [0, 1]: never; the least violation is at x = 1.
        let s = search(vec![UNIT], vec![0.2], 1);
        let o = minimize(&s, |x| Value { objective: x[0], constraints: vec![x[0] - 2.0] });
        let x = o.points[o.best.unwrap()].0[0];
        assert!((x - 1.0).abs() < 1e-6, "{x}");
    }
}
