//! Verification at run time: the sweep's fast route (`solver_core::fast`) checked
//! against the reference route (`solver_core::evaluate`: faer's eigensolver, 1000
//! points per decade, and a hundred times that where the two differ: see
//! [`AGREEMENT`]) on the configurations a run reports and on a keyed sample of the
//! rest.
//!
//! The sample depends on the configuration ids alone, never on chunks, shards or
//! threads: in every block of [`BLOCK`] consecutive ids of the design, the id of
//! smallest key, and every id whose key is below `fraction` of the key range
//! (`--verify FRACTION`). A configuration whose numbers deviate by more than
//! [`TOLERANCE`] (relative, in any metric or mode; `Settings::tolerance`) gets the
//! reference route's
//! numbers in the results, so a run, its resumption and a merge of its shards hold
//! the same dataset.

use std::ops::Range;

use analysis::rng::mix;
use results::schema::{MODE_COLUMNS, MetricColumn, Record};
use results::summary::{Deviation, Verification, Worst};
use solver_core::fast::Scratch;
use solver_core::{Params, SearchOptions};
use study_spec::Metric;

use crate::evaluate::{Evaluator, outcome, record_of, set_robust};
use crate::robust;

/// The largest relative deviation of the fast route from the reference accepted
/// by default (`Settings::tolerance`).
pub const TOLERANCE: f64 = 1e-6;

/// What a run verifies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The fraction of ids sampled beyond one per block.
    pub fraction: f64,
    /// The relative deviation above which the reference route's numbers are used.
    pub tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self { fraction: 0.0, tolerance: TOLERANCE }
    }
}

/// Ids per block of the sample: at least one configuration of each is checked.
pub const BLOCK: u64 = 8192;

/// The key of the sample (any constant: it makes the sample reproducible).
const KEY: u64 = 0x7665_7269_6679_2031;

fn key(id: u64) -> u64 {
    mix(KEY ^ mix(id))
}

/// The sampled ids of a design of `total` in `range`, ascending: the smallest key
/// of each block of [`BLOCK`] ids (blocks of the whole design, so a shard samples
/// what the unsharded run samples in its slice), and every key below `fraction`.
pub fn sample(range: Range<u64>, total: u64, fraction: f64) -> Vec<u64> {
    let threshold = (fraction.clamp(0.0, 1.0) * u64::MAX as f64) as u64;
    let mut out = Vec::new();
    let (first, last) = (range.start / BLOCK, range.end.div_ceil(BLOCK));
    for b in first..last {
        let block = b * BLOCK..((b + 1) * BLOCK).min(total);
        let least = block.clone().min_by_key(|&id| key(id));
        for id in block.filter(|id| range.contains(id)) {
            if Some(id) == least || key(id) < threshold {
                out.push(id);
            }
        }
    }
    out
}

/// One configuration evaluated by both routes.
#[derive(Clone, Debug)]
pub struct Check {
    /// The configuration.
    pub id: u64,
    /// Per quantity (the metric columns, then `mode{k}_hz` and `mode{k}_zeta`), the
    /// relative deviation of the fast route from the reference: `|f - r| / |r|`; 0
    /// when both are absent, infinite when only one is (or when `r = 0 != f`).
    pub deviations: Vec<f64>,
    /// The record by the fast route (checked again with its cases, a configuration
    /// is not evaluated again by it: [`check_record`]).
    pub fast: Record,
    /// The record by the reference route.
    pub reference: Record,
    /// Whether its `[robust]` columns were computed by the reference route too (else
    /// the reference record holds the fast route's, and their deviations are 0).
    pub robust_checked: bool,
    /// The relative resolution of double precision on it ([`resolution`]): a
    /// deviation below it is no deviation of either route.
    pub resolution: f64,
    /// How many of its `[robust]` cases the reference route evaluated: all of them,
    /// or past [`MAX_CASES`] a keyed sample of that many (then a robust column's
    /// deviation is its metric's largest over the sampled cases, and the record
    /// keeps the fast route's statistics).
    pub cases_checked: usize,
}

/// The most `[robust]` cases of one configuration the reference route evaluates: past
/// it, a keyed sample of this many, so that a check's cost does not grow with the
/// draws: a reported configuration's check costs at most this many evaluations by
/// each route (a case of a driver's day takes about 30 ms by both on one thread, so
/// about 4 s).
pub const MAX_CASES: usize = 128;

/// The indices of the cases a check of configuration `id` with `n` cases evaluates
/// by the reference route: all, or the [`MAX_CASES`] of smallest key, ascending.
pub fn sampled_cases(id: u64, n: usize) -> Vec<usize> {
    let mut all: Vec<usize> = (0..n).collect();
    if n > MAX_CASES {
        all.sort_by_key(|&k| key(id ^ mix(k as u64)));
        all.truncate(MAX_CASES);
        all.sort_unstable();
    }
    all
}

impl Check {
    /// The largest deviation and the index of its quantity.
    pub fn worst(&self) -> (f64, usize) {
        self.deviations
            .iter()
            .copied()
            .enumerate()
            .map(|(k, d)| (d, k))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// What double precision resolves of quantity `k` (in [`quantities`] order) on
    /// this configuration, relative: its [`Check::resolution`] for the metrics and
    /// the natural frequencies, and for a damping ratio that over the ratio (at
    /// least [`ZETA_SCALE`]), since an eigenvalue moved by `r |lambda|` moves its
    /// damping ratio by about `r`.
    pub fn allowance(&self, k: usize) -> f64 {
        let metrics = self.deviations.len() - 2 * MODE_COLUMNS;
        if k >= metrics && (k - metrics) % 2 == 1 {
            let zeta = self.reference.modes.get((k - metrics) / 2).map_or(1.0, |m| m.zeta);
            self.resolution / zeta.abs().max(ZETA_SCALE)
        } else {
            self.resolution
        }
    }

    /// Whether the fast route is off by more than `tolerance`, or than what double
    /// precision resolves ([`Check::allowance`]) where that is more, in any quantity.
    pub fn deviates(&self, tolerance: f64) -> bool {
        self.deviations.iter().enumerate().any(|(k, &d)| d > tolerance.max(self.allowance(k)))
    }
}

/// How much of the double precision a configuration's solves keep, relative: a
/// backward-stable solve of its equations (either route's) moves an eigenvalue
/// `lambda^2` by about `eps lambda_max^2`, so that the mode at `f_min` is resolved
/// to `eps (f_max / f_min)^2` of itself, and the responses in the band alike. This
/// is [`RESOLUTION_FACTOR`] times that, from the `modes` (by the reference route);
/// 0 without two modes. About 1e-13 for the reference roller; 2.5e-4 for a 1 g seat
/// on 1e10 N/m (a mode at 500 kHz).
pub fn resolution(modes: &[solver_core::modes::Mode]) -> f64 {
    let hz = modes.iter().map(|m| m.natural_hz).filter(|f| f.is_finite() && *f > 0.0);
    let (lo, hi) = hz.fold((f64::INFINITY, 0.0f64), |(lo, hi), f| (lo.min(f), hi.max(f)));
    if lo >= hi {
        return 0.0;
    }
    RESOLUTION_FACTOR * f64::EPSILON * (hi / lo).powi(2)
}

/// The factor of [`resolution`] over `eps (f_max / f_min)^2`: the two routes' own
/// rounding together, with a margin (the deviations found on stiff elements are
/// 1 to 8 times `eps (f_max / f_min)^2`).
pub const RESOLUTION_FACTOR: f64 = 16.0;

/// The names of a check's quantities, for `columns`.
pub fn quantities(columns: &[MetricColumn]) -> Vec<String> {
    let mut names: Vec<String> = columns.iter().map(|c| c.name.clone()).collect();
    for k in 1..=MODE_COLUMNS {
        names.push(format!("mode{k}_hz"));
        names.push(format!("mode{k}_zeta"));
    }
    names
}

/// The scale below which a damping ratio is judged absolutely: 0.1 % of critical. An
/// undamped element's mode has a damping ratio of round-off only (a seat of 1e10 N/m
/// on 1 g, no dashpot, at 500 kHz: 1.7e-10 by the sweep's route, 6.9e-13 by the
/// reference), and a relative deviation of two round-offs says nothing; within 1e-3
/// of zero the deviation is taken over 1e-3, so that 1e-6 of it is 1e-9 of critical.
pub const ZETA_SCALE: f64 = 1e-3;

/// The deviation of a damping ratio: [`relative`] over at least [`ZETA_SCALE`].
fn zeta_deviation(fast: Option<f64>, reference: Option<f64>) -> f64 {
    match (fast, reference) {
        (Some(f), Some(r)) if f.is_finite() && r.is_finite() && r.abs() < ZETA_SCALE => {
            (f - r).abs() / ZETA_SCALE
        }
        _ => relative(fast, reference),
    }
}

fn relative(fast: Option<f64>, reference: Option<f64>) -> f64 {
    match (fast, reference) {
        (None, None) => 0.0,
        (Some(f), Some(r)) if f.to_bits() == r.to_bits() => 0.0,
        (Some(f), Some(r)) if r != 0.0 && f.is_finite() && r.is_finite() => (f - r).abs() / r.abs(),
        _ => f64::INFINITY,
    }
}

/// Per metric of `plan`, the largest deviation of the fast route from the reference
/// (`opts`) over the cases `picked` of the configuration of parameters `params` (draws
/// keyed by `key`), each case by both routes: a statistic of values each within `d` of
/// the reference's is within `d` (the worst, the mean, every linear quantile).
fn sampled_deviations(
    plan: &study_spec::Robust,
    params: Params,
    key: u64,
    picked: &[usize],
    excitation: &solver_core::Excitation,
    opts: SearchOptions,
) -> Vec<f64> {
    use rayon::prelude::*;
    let cases = robust::cases_at(plan, params, key, picked);
    let pairs: Vec<_> = cases
        .par_iter()
        .map_init(Scratch::default, |scratch, &(_, q)| {
            let fast = outcome(q, |m| solver_core::fast::evaluate(m, excitation, scratch));
            (fast, outcome(q, |m| solver_core::evaluate(m, excitation, opts)))
        })
        .collect();
    let mut worst = vec![0.0f64; plan.metrics.len()];
    for (f, r) in &pairs {
        for (j, m) in plan.metrics.iter().enumerate() {
            let value = |o: &Result<solver_core::Metrics, String>| {
                o.as_ref().ok().and_then(|x| m.metric.of(x, m.drum))
            };
            worst[j] = worst[j].max(relative(value(f), value(r)));
        }
    }
    worst
}

/// Evaluates point `id` (`design_values`, `params`; its `[robust]` draws keyed by
/// `key`) by both routes; its `[robust]` cases by the reference route too where
/// `robust` (they are as many evaluations again as the point has cases: the
/// configurations a run reports, not the sample).
pub fn check(
    eval: &Evaluator,
    id: u64,
    key: u64,
    design_values: Vec<f64>,
    params: Params,
    scratch: &mut Scratch,
    robust: bool,
) -> Check {
    check_record(eval, key, eval.record(id, key, design_values, params, scratch), robust)
}

/// [`check`] of the point whose record by the fast route is `fast` (its draws keyed
/// by `key`).
pub fn check_record(eval: &Evaluator, key: u64, fast: Record, robust: bool) -> Check {
    let (excitation, columns) = (eval.excitation, &eval.schema.metrics);
    let (id, design_values, params) = (fast.id, fast.design_values.clone(), fast.params);
    let robust_checked = robust || eval.robust.is_none();
    let against = |opts: SearchOptions| {
        let reference_route = |q| outcome(q, |m| solver_core::evaluate(m, excitation, opts));
        let mut reference =
            record_of(columns, id, design_values.clone(), params, &reference_route(params));
        let mut case_deviations = None;
        let mut cases_checked = 0;
        if let (Some(plan), true) = (eval.robust, reference.is_ok()) {
            if robust && plan.cases() <= MAX_CASES {
                let values = robust::values_in_parallel(
                    plan,
                    params,
                    key,
                    reference_route,
                    |_, _, _, _| {},
                    || false,
                )
                .expect("never asked to stop");
                set_robust(columns, &values, &mut reference);
                cases_checked = plan.cases();
            } else {
                // The statistics stay the fast route's: unchecked, or checked on a
                // keyed sample of the cases.
                if robust {
                    let picked = sampled_cases(id, plan.cases());
                    case_deviations =
                        Some(sampled_deviations(plan, params, key, &picked, excitation, opts));
                    cases_checked = picked.len();
                }
                for (j, c) in columns.iter().enumerate() {
                    if matches!(c.metric, Metric::Robust(_)) {
                        reference.values[j] = fast.values[j];
                    }
                }
            }
        }
        let mut deviations: Vec<f64> =
            fast.values.iter().zip(&reference.values).map(|(&f, &r)| relative(f, r)).collect();
        if let (Some(worst), Some(plan)) = (&case_deviations, eval.robust) {
            for (d, c) in deviations.iter_mut().zip(columns) {
                let Metric::Robust(k) = c.metric else { continue };
                if let Some(j) = plan.columns[usize::from(k)].metric {
                    *d = worst[j];
                }
            }
        }
        for k in 0..MODE_COLUMNS {
            let (f, r) = (fast.modes.get(k), reference.modes.get(k));
            deviations.push(relative(f.map(|m| m.natural_hz), r.map(|m| m.natural_hz)));
            deviations.push(zeta_deviation(f.map(|m| m.zeta), r.map(|m| m.zeta)));
        }
        if fast.is_ok() != reference.is_ok() {
            deviations.iter_mut().for_each(|d| *d = f64::INFINITY);
        }
        let resolution = resolution(&reference.modes);
        Check {
            id,
            deviations,
            fast: fast.clone(),
            reference,
            robust_checked,
            resolution,
            cases_checked,
        }
    };
    let first = against(SearchOptions::default());
    if !first.deviates(AGREEMENT) {
        return first;
    }
    against(SearchOptions::finer())
}

/// The routes agree to well within this where the reference's grid resolves the curves
/// (the tests hold peaks and modes within 1e-9, a day's integrals within 1e-6); beyond
/// it the two found different peaks, and the reference looks again on a grid a hundred
/// times denser ([`SearchOptions::finer`]). A shoulder whose maximum and minimum are
/// closer together than its grid (0.23 %) is a peak the grid cannot see, and the
/// sweep finds.
pub const AGREEMENT: f64 = 1e-4;

/// The words after a worst deviation `w` above `tolerance` that its configuration
/// does not deviate, since double precision resolves it no better: nothing
/// otherwise.
pub fn within_resolution_words(w: &Worst, tolerance: f64) -> String {
    // A summary of a build before the resolution was recorded reads it as 0.
    if w.replaced || w.relative_deviation.0 <= tolerance || w.resolution <= 0.0 {
        return String::new();
    }
    format!(
        ", within what double precision resolves on config {} ({}: an element's own frequency far above the band; the fast route's numbers kept)",
        w.config_id,
        crate::report::format::deviation(w.resolution)
    )
}

/// The `[robust]` cases a verification checked (`n` of them), as the words that
/// follow the configurations checked: nothing where there are none.
pub fn cases_words(n: u64) -> String {
    if n == 0 {
        return String::new();
    }
    let s = if n == 1 { "" } else { "s" };
    format!(
        " and {n} [robust] case{s} of theirs (at most {MAX_CASES} a configuration, a keyed sample past that)"
    )
}

/// The `verification` section of the summary: what was checked and what was found.
pub fn summary(
    checks: &[Check],
    sampled: usize,
    v: Settings,
    columns: &[MetricColumn],
) -> Verification {
    let names = quantities(columns);
    let mut max = vec![0.0f64; names.len()];
    for c in checks {
        for (m, d) in max.iter_mut().zip(&c.deviations) {
            *m = m.max(*d);
        }
    }
    let worst =
        checks.iter().map(|c| (c.worst(), c)).fold(None, |a: Option<((f64, usize), &Check)>, b| {
            match a {
                Some(a) if a.0.0 >= b.0.0 => Some(a),
                _ => Some(b),
            }
        });
    let replaced: Vec<u64> =
        checks.iter().filter(|c| c.deviates(v.tolerance)).map(|c| c.id).collect();
    Verification {
        tolerance: v.tolerance,
        rule: format!(
            "the fast route against the reference route (faer, 1000 points per decade, and {} where the two differ by more than {AGREEMENT:e}) on the configurations reported (the best of each ranking, the members of the Pareto fronts) and a keyed sample: in every block of {BLOCK} ids the one of smallest key, and each id whose key is below the fraction; a configuration off by more than the tolerance holds the reference route's numbers; a reported configuration's [robust] cases too, all of them up to {MAX_CASES}, past that a keyed sample of {MAX_CASES} (each by both routes, a robust column's deviation its metric's largest over them); a damping ratio within {ZETA_SCALE:e} of zero is compared over {ZETA_SCALE:e}, not relatively; a configuration deviates where it differs by more than the tolerance or than what double precision resolves on it, where that is more: {RESOLUTION_FACTOR} eps (f_max / f_min)^2 of its modes' frequencies (about 1e-13 for the reference roller; an element whose own frequency is far above the band makes it large), for a damping ratio that over the ratio",
            SearchOptions::finer().points_per_decade,
        ),
        fraction: v.fraction,
        checked: checks.len() as u64,
        sampled: sampled as u64,
        robust_cases: checks.iter().map(|c| c.cases_checked as u64).sum(),
        max_relative_deviation: names.iter().cloned().zip(max.into_iter().map(Deviation)).collect(),
        worst: worst.map(|((d, k), c)| Worst {
            config_id: c.id,
            quantity: names[k].clone(),
            relative_deviation: Deviation(d),
            resolution: c.allowance(k),
            replaced: c.deviates(v.tolerance),
        }),
        replaced: replaced.len() as u64,
        replaced_ids: replaced.iter().copied().take(10).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_undamped_element_s_damping_ratio_is_judged_on_the_scale_of_critical() {
        // A seat of 1e10 N/m on 1 g with no dashpot: its mode at 500 kHz has a
        // damping ratio of round-off by either route. Its deviation is within the 1e-6
        // tolerance, where the ratio of two round-offs was 0.996, and the largest
        // deviation (the first mode's frequency, 8e-5: the sweep's modes of so
        // ill-conditioned a roller, which the reference's numbers replace, as they
        // should) stays below AGREEMENT, so the
        // reference is not asked for its hundredfold grid (27 s of a day's check);
        // above 1e-3 a damping ratio is still judged relatively.
        let study = study_spec::Study::from_toml(
            "name = \"stiff\"\n[model]\npreset = \"reference\"\n[model.params]\nm_s = 1e-3\nk_s = 1e10\nc_s = 0.0\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n",
            "stiff.toml",
        )
        .unwrap();
        let schema = results::schema::Schema::configs(&study);
        let eval = Evaluator::of(&study, &schema);
        let c = study.config(0);
        let check = check(&eval, 0, 0, c.axis_values, c.params, &mut Scratch::default(), true);
        let seat = check.reference.modes.iter().find(|m| m.natural_hz > 1e5).expect("the seat");
        assert!(seat.zeta < 1e-9, "round-off only: {}", seat.zeta);
        let k = check.reference.modes.iter().position(|m| m.natural_hz > 1e5).unwrap();
        let d = check.deviations[schema.metrics.len() + 2 * k + 1];
        assert!(d <= TOLERANCE, "the seat's damping ratio off by {d:e}");
        assert!(check.worst().0 < AGREEMENT, "{:?}", check.worst());
        let dev = zeta_deviation(Some(0.1 * (1.0 + 1e-5)), Some(0.1));
        assert!((dev - 1e-5).abs() < 1e-15, "relative above the scale: {dev}");
        assert!((zeta_deviation(Some(2e-4), Some(1e-4)) - 0.1).abs() < 1e-15);
    }

    #[test]
    fn a_shoulder_finer_than_the_reference_grid_is_checked_on_a_finer_one() {
        // The body's road acceleration of this heavily damped roller has a maximum and
        // a minimum 1e-8 of the value and 0.1 % apart at 1.467 Hz, its highest interior
        // maximum: the sweep finds that peak, the reference's grid of 1000 points per
        // decade (0.23 % apart) does not, and on the finer grid the two agree (the
        // 1e-9 that the fast route's tests hold them to).
        let study = study_spec::Study::from_toml(
            r#"
            name = "shoulder"
            [model]
            preset = "reference"
            [model.params]
            m_s = 219.73637788695422
            m_c = 1275.3034871846428
            I_c = 353.6002156280408
            m_b = 19320.66566553046
            I_b = 32861.03044380854
            k_s = 31903.93679448394
            c_s = 6349.7911838946875
            k_c1 = 105320.88213769917
            c_c1 = 18994.174291219526
            k_c2 = 60518.4720650186
            c_c2 = 916.6778752413918
            k_d = 1584734.8650287478
            c_d = 98553.8998366877
            k_t = 468507.1972046158
            c_t = 129646.31967442011
            l1 = 0.21110469806642457
            l2 = 0.7887087974797908
            l3 = 0.6281592441474269
            l4 = -1.123784479891717
            l5 = 1.1719824348514498
            l6 = 0.46292002528923304
            l7 = 1.4484132156648066
            [[drum]]
            frequency = 28.0
            amplitude = 1.9e-3
            "#,
            "shoulder.toml",
        )
        .unwrap();
        let params = study.base;
        let schema = results::schema::Schema::configs(&study);
        let columns = &schema.metrics;
        let body_peak = columns.iter().position(|c| c.name == "body_peak_hz").unwrap();
        let coarse = solver_core::evaluate(
            &solver_core::Model::new(params).unwrap(),
            &study.excitation,
            SearchOptions::default(),
        )
        .unwrap();
        assert!(coarse.outputs[3].road.peak.is_none(), "the reference's grid sees no peak");
        let eval = Evaluator::of(&study, &schema);
        let c = check(&eval, 0, 0, vec![], params, &mut Scratch::default(), true);
        let peak = c.reference.values[body_peak].expect("the finer grid finds the peak");
        assert!((peak - 1.46693).abs() < 1e-4, "{peak} Hz");
        assert!(!c.deviates(1e-9), "{:?}", c.worst());
    }

    #[test]
    fn the_sample_holds_one_per_block_and_does_not_depend_on_the_split() {
        // One per block of 8192 ids at fraction 0, about fraction x n more with it,
        // and the union of the shards' samples is the whole run's.
        let total = 50_000;
        let whole = sample(0..total, total, 0.0);
        assert_eq!(whole.len() as u64, total.div_ceil(BLOCK));
        for (b, id) in whole.iter().enumerate() {
            assert_eq!(*id / BLOCK, b as u64);
        }
        let cuts = [0, 7, 9000, 30_001, total];
        let split: Vec<u64> =
            cuts.windows(2).flat_map(|w| sample(w[0]..w[1], total, 0.01)).collect();
        let with = sample(0..total, total, 0.01);
        assert_eq!(split, with);
        let extra = with.len() as f64 - whole.len() as f64;
        assert!((extra - 500.0).abs() < 100.0, "{extra} sampled at 1 %");
    }
}
