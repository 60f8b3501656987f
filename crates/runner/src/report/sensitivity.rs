//! The sensitivity analysis: its design, the parameters that explain most of each
//! metric's variance in a sentence, and the chart.

use std::fmt::Write as _;

use results::figures::Section;
use results::summary::SensitivitySummary;

use super::Page;
use super::format::{esc, list, num};

/// Share of the variance the sensitivity sentence accounts for.
pub const EXPLAINED: f64 = 0.9;

/// One analysed metric of the summary's sensitivity section ([`Page::analysed`]).
struct Analysed {
    metric: String,
    params: Vec<String>,
    /// First-order Sobol indices, or the elasticities of a one-at-a-time analysis.
    first: Vec<f64>,
    /// Total Sobol indices (none one at a time).
    total: Option<Vec<f64>>,
}

impl Page<'_> {
    /// The metrics of the summary's sensitivity analysis, each with its parameters'
    /// indices: every metric of a Sobol analysis; the ranking metrics of a one-at-a-time
    /// analysis (it covers every metric), their elasticities in `first`.
    fn analysed(&self) -> Vec<Analysed> {
        match &self.s.sensitivity {
            Some(SensitivitySummary::Sobol(s)) => s
                .indices
                .iter()
                .map(|(metric, m)| Analysed {
                    metric: metric.clone(),
                    params: m.indices.keys().cloned().collect(),
                    first: m
                        .indices
                        .values()
                        .map(|e| e.as_ref().map_or(f64::NAN, |e| e.first))
                        .collect(),
                    total: Some(
                        m.indices
                            .values()
                            .map(|e| e.as_ref().map_or(f64::NAN, |e| e.total))
                            .collect(),
                    ),
                })
                .collect(),
            Some(SensitivitySummary::Oat(o)) => study_spec::columns::rankings(self.study)
                .into_iter()
                .filter_map(|rc| {
                    let e = o.elasticities.get(&rc.metric_column)?;
                    Some(Analysed {
                        metric: rc.metric_column,
                        params: e.keys().cloned().collect(),
                        first: e.values().map(|v| v.unwrap_or(f64::NAN)).collect(),
                        total: None,
                    })
                })
                .collect(),
            None => Vec::new(),
        }
    }

    /// Per analysed metric, its three strongest parameters (by total Sobol index, or
    /// by the elasticity's size): `metric: a 0.38, b 0.21`.
    pub(super) fn strongest(&self) -> Vec<String> {
        self.analysed()
            .into_iter()
            .map(|a| {
                let size = a.total.as_ref().unwrap_or(&a.first);
                let mut order: Vec<usize> =
                    (0..size.len()).filter(|&i| size[i].is_finite()).collect();
                order.sort_by(|&x, &y| size[y].abs().total_cmp(&size[x].abs()));
                let top: Vec<String> = order
                    .iter()
                    .take(3)
                    .map(|&i| format!("{} {}", a.params[i], num(size[i])))
                    .collect();
                format!("<b>{}</b>: {}", esc(&a.metric), esc(&top.join(", ")))
            })
            .collect()
    }

    /// The sentences naming the parameters that explain [`EXPLAINED`] of each
    /// analysed metric's variance.
    fn sensitivity_sentences(&self) -> Vec<String> {
        let pct = EXPLAINED * 100.0;
        let mut out = Vec::new();
        for a in self.analysed() {
            let (names, first, metric) = (&a.params, &a.first, &a.metric);
            let Some(total) = &a.total else {
                // One at a time: the elasticities' linear shares.
                let shares = analysis::shares::linear_shares(first);
                let Some(set) = analysis::shares::fewest_reaching(&shares, EXPLAINED) else {
                    continue;
                };
                let named: Vec<String> =
                    set.iter().map(|&i| format!("{} ({})", names[i], num(first[i]))).collect();
                out.push(format!(
                    "At the baseline, <b>{}</b> responds most to {} (elasticities, d ln metric / d ln parameter): under equal small relative changes of every parameter, a linear estimate puts {} % of its variance on them.",
                    esc(metric),
                    esc(&list(&named)),
                    pct
                ));
                continue;
            };
            let sum: f64 = first.iter().filter(|x| x.is_finite()).map(|x| x.max(0.0)).sum();
            let sentence = match analysis::shares::fewest_reaching(first, EXPLAINED) {
                Some(set) => {
                    let named: Vec<String> =
                        set.iter().map(|&i| format!("{} ({})", names[i], num(first[i]))).collect();
                    let got: f64 = set.iter().map(|&i| first[i].max(0.0)).sum();
                    format!(
                        "Of the variance of <b>{}</b>, {} explain {} % by their first-order effects alone (their S1 indices), the fewest parameters that reach {} %.",
                        esc(metric),
                        esc(&list(&named)),
                        num(got * 100.0),
                        pct
                    )
                }
                None => {
                    // The fewest whose complement's total indices sum to at most the
                    // rest: the group explains at least 90 % with its own interactions.
                    let set = analysis::shares::fewest_leaving(total, 1.0 - EXPLAINED);
                    let left: f64 = (0..total.len())
                        .filter(|i| !set.contains(i))
                        .map(|i| total[i].max(0.0))
                        .filter(|t| t.is_finite())
                        .sum();
                    let named: Vec<String> = set
                        .iter()
                        .map(|&i| format!("{} (ST {})", names[i], num(total[i])))
                        .collect();
                    format!(
                        "First-order effects explain {} % of the variance of <b>{}</b>, short of {} %: the rest is in the parameters' interactions (and the estimates' spread). With their interactions, {} explain at least {} % (the total indices of the others sum to {}).",
                        num(sum * 100.0),
                        esc(metric),
                        pct,
                        esc(&list(&named)),
                        pct,
                        num(left)
                    )
                }
            };
            out.push(sentence);
        }
        out
    }

    pub(super) fn sensitivity(&self, h: &mut String) {
        let Some(sens) = &self.s.sensitivity else { return };
        let _ = writeln!(h, "<h2 id=\"sensitivity\">Sensitivity</h2>");
        let _ = writeln!(h, "<p class=\"note\">{}</p>", esc(sens.definition()));
        if let SensitivitySummary::Sobol(s) = sens {
            let ranges: Vec<String> = s
                .ranges
                .iter()
                .map(|(p, r)| format!("{p} {} to {}", num(r[0]), num(r[1])))
                .collect();
            let _ = writeln!(
                h,
                "<p>{} base samples, {} evaluations, {} bootstrap resamples, {} % intervals; {} failed. Each parameter uniform over: {}.</p>",
                s.samples,
                s.evaluations,
                s.bootstrap,
                num(s.confidence * 100.0),
                s.failed,
                esc(&ranges.join(", "))
            );
        }
        let _ = writeln!(h, "<ul>");
        for sentence in self.sensitivity_sentences() {
            let _ = writeln!(h, "<li>{sentence}</li>");
        }
        let _ = writeln!(h, "</ul>");
        self.figures_of(h, Section::Sensitivity);
    }
}
