//! The study's canonical form and its hash: what resume and merge compare to tell
//! whether two sets of results come from the same study. Every struct of the
//! validated study is destructured field by field here, so that a field added to
//! any of them does not compile until it is placed in the form or named as one
//! that does not change the results (`field: _`, with the reason).

use serde_json::{Value, json};
use solver_core::exposure::Operation;
use solver_core::predicted::{Channel, Reference};
use solver_core::{DrumPoint, Excitation, Param, Params};

use crate::measurement::{Calibrate, Calibrated, Kind, Measurement};
use crate::robust::{self, CaseBound, Robust, RobustMetric, Scenario, Tolerance};
use crate::{
    Axis, Bound, Effect, FrontSpec, Metric, Optimize, Ranking, Sampling, SamplingMethod,
    Sensitivity, Study,
};

impl Study {
    /// The canonical form of the resolved content that determines the results, as
    /// JSON: baseline parameters by name, excitation, drum tags, axes, ranking,
    /// sampling, sensitivity, curves, bounds, `[optimize]`, `[robust]` and the name.
    /// Not the description, the output folder or the warnings. Floats are written in
    /// the shortest form that reads back to the same bits, so equal content gives
    /// equal text.
    pub fn canonical(&self) -> Value {
        let Study {
            name,
            // Words for a reader: no number depends on them.
            description: _,
            base,
            excitation,
            drum_tags,
            operation_names,
            axes,
            rank,
            // Where the results go, not what they are.
            output_dir: _,
            curves_top,
            // Derived from the rest.
            warnings: _,
            sampling,
            sensitivity,
            constraints,
            optimize,
            robust,
            measurements,
            calibrate,
        } = self;
        let Excitation { road_amplitude, band, drums, operations } = excitation;
        let solver_core::Band { lo_hz, hi_hz } = band;
        let Ranking { by, order, top, pareto } = rank;
        let metric_names =
            |ms: &[Metric]| ms.iter().map(|&m| self.metric_label(m)).collect::<Vec<_>>();
        let mut canonical = json!({
            "name": name,
            "base": params(base),
            "road_amplitude": road_amplitude,
            "band": [lo_hz, hi_hz],
            "drums": drums.iter().zip(drum_tags).map(|(d, t)| {
                let DrumPoint { freq_hz, amplitude } = d;
                json!([t, freq_hz, amplitude])
            }).collect::<Vec<_>>(),
            "operations": operations.iter().zip(operation_names).map(|(o, n)| operation(o, n)).collect::<Vec<_>>(),
            "axes": axes.iter().map(axis).collect::<Vec<_>>(),
            "rank": {
                "by": self.metric_label(*by),
                "order": order.to_string(),
                "top": top,
                "pareto": metric_names(pareto),
            },
            "sampling": sampling.as_ref().map(|s| {
                let Sampling { method, samples, seed } = s.spec();
                let method = match method {
                    SamplingMethod::Lhs => "lhs",
                    SamplingMethod::Sobol => "sobol",
                };
                json!({ "method": method, "samples": samples, "seed": seed })
            }),
            "sensitivity": sensitivity.as_ref().map(|s| match s {
                Sensitivity::Oat { step, params } => json!({
                    "method": "oat", "step": step,
                    "params": params.iter().map(|p| p.name()).collect::<Vec<_>>(),
                }),
                Sensitivity::Sobol { inputs, metrics, samples, bootstrap, confidence, seed } => json!({
                    "method": "sobol",
                    "inputs": inputs.iter().map(|i| {
                        let crate::SobolInput { param, lo, hi } = i;
                        json!([param.name(), lo, hi])
                    }).collect::<Vec<_>>(),
                    "metrics": metric_names(metrics), "samples": samples, "bootstrap": bootstrap,
                    "confidence": confidence, "seed": seed,
                }),
            }),
            "curves_top": curves_top,
            "constraints": constraints.iter().map(bound).collect::<Vec<_>>(),
        });
        // Only where the study has one: the hash of a study without is what it was.
        if let Some(o) = optimize {
            canonical["optimize"] = optimize_form(o);
        }
        if let Some(r) = robust {
            canonical["robust"] = robust_form(r);
        }
        // The measurements' files are not the study's: the summary keeps their
        // digests, and a resumed run fits again and refuses a fit that differs.
        if !measurements.is_empty() {
            canonical["measurements"] = measurements.iter().map(measurement_form).collect();
        }
        if let Some(c) = calibrate {
            canonical["calibrate"] = calibrate_form(c);
        }
        canonical
    }

    /// A stable 64-bit FNV-1a hash (hex) of [`Study::canonical`]: what resume and
    /// merge compare to tell whether two sets of results come from the same study.
    pub fn hash(&self) -> String {
        let text = self.canonical().to_string();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

fn measurement_form(m: &Measurement) -> Value {
    let Measurement { name, file, kind, band, weight } = m;
    let channel_names = |cs: &Option<Vec<Channel>>| {
        cs.as_ref().map(|cs| cs.iter().map(|c| c.name()).collect::<Vec<_>>())
    };
    let kind = match kind {
        Kind::Record { operation, channels, resolution } => json!({
            "record": { "operation": operation, "channels": channel_names(channels), "resolution": resolution }
        }),
        Kind::Spectrum { operation, channels } => json!({
            "spectrum": { "operation": operation, "channels": channel_names(channels) }
        }),
        Kind::Transmissibility { input, output, reference } => json!({
            "transmissibility": {
                "input": input.name(),
                "output": output.name(),
                "reference": match reference {
                    Reference::Input => "input",
                    Reference::Dof(d) => d.name(),
                },
            }
        }),
        Kind::Modes => json!("modes"),
    };
    json!({ "name": name, "file": file.display().to_string(), "kind": kind, "band": [band.0, band.1], "weight": weight })
}

fn calibrate_form(c: &Calibrate) -> Value {
    let Calibrate { starts, seed, max_evaluations, parameters } = c;
    json!({
        "starts": starts, "seed": seed, "max_evaluations": max_evaluations,
        "parameters": parameters.iter().map(|p| {
            let Calibrated { param, lo, hi, log } = p;
            json!([param.name(), lo, hi, log])
        }).collect::<Vec<_>>(),
    })
}

/// Every parameter by name.
fn params(p: &Params) -> serde_json::Map<String, Value> {
    Param::ALL.iter().map(|&q| (q.name().to_owned(), json!(p.get(q)))).collect()
}

fn operation(o: &Operation, name: &str) -> Value {
    let Operation { speed, gd0, waviness, direction, drum, hours } = o;
    json!({
        "name": name, "speed": speed, "gd0": gd0, "waviness": waviness,
        "direction": direction.name(),
        "drum": drum.map(|DrumPoint { freq_hz, amplitude }| [freq_hz, amplitude]), "hours": hours,
    })
}

fn effect(e: &Effect) -> Value {
    match e {
        Effect::Scale(terms) => json!({
            "scale": terms.iter().map(|(p, x)| json!([p.name(), x])).collect::<Vec<_>>()
        }),
        Effect::Set(ps) => match ps.as_slice() {
            [p] => json!({ "set": p.name() }),
            _ => json!({ "set": ps.iter().map(|p| p.name()).collect::<Vec<_>>() }),
        },
    }
}

fn axis(a: &Axis) -> Value {
    let Axis { name, values, effect: e, log } = a;
    json!({ "name": name, "values": values, "effect": effect(e), "log": log })
}

/// A bound as a study writes it (`sag_s<=0.11`): its column, side and value.
fn bound(b: &Bound) -> String {
    let Bound { column: _, side: _, value: _ } = b;
    b.name()
}

fn optimize_form(o: &Optimize) -> Value {
    let Optimize {
        objective,
        order,
        starts,
        max_evaluations,
        tolerance,
        variables,
        from_axes,
        front,
    } = o;
    json!({
        "objective": objective,
        "order": order.to_string(),
        "starts": starts,
        "max_evaluations": max_evaluations,
        "tolerance": tolerance,
        "variables": variables.iter().map(axis).collect::<Vec<_>>(),
        "from_axes": from_axes,
        "front": front.as_ref().map(|f| {
            let FrontSpec { columns, side, values } = f;
            json!({
                "columns": columns,
                "side": side.to_string(),
                "values": values,
            })
        }),
    })
}

fn robust_form(r: &Robust) -> Value {
    let Robust {
        metrics,
        quantiles,
        samples,
        seed,
        keep_cases,
        scenarios,
        bounds,
        tolerances,
        calibrated,
        // Named from the metrics, quantiles, exceedances, scenarios and bounds.
        columns: _,
    } = r;
    let changes =
        |ps: &[(Param, f64)]| ps.iter().map(|(p, v)| json!([p.name(), v])).collect::<Vec<_>>();
    let mut form = json!({
        "metrics": metrics.iter().map(|m| {
            // The metric and drum point are resolved from the column.
            let RobustMetric { column, metric: _, drum: _, smallest_worst, exceed } = m;
            json!({ "column": column, "smallest_worst": smallest_worst, "exceed": exceed })
        }).collect::<Vec<_>>(),
        "quantiles": quantiles,
        "samples": samples,
        "seed": seed,
        "keep_cases": keep_cases,
        "scenarios": scenarios.iter().map(|s| {
            let Scenario { name, set, factor, key } = s;
            json!({ "name": name, "set": changes(set), "factor": changes(factor), "key": key })
        }).collect::<Vec<_>>(),
        "bounds": bounds.iter().map(|b| {
            // The metric, drum point and column index are resolved from the bound.
            let CaseBound { bound: held, metric: _, drum: _, column: _ } = b;
            bound(held)
        }).collect::<Vec<_>>(),
        "tolerances": tolerances.iter().map(|t| {
            let Tolerance { params, relative, distribution } = t;
            json!({
                "params": params.iter().map(|p| p.name()).collect::<Vec<_>>(),
                "relative": relative,
                "distribution": match distribution {
                    robust::Distribution::Uniform => "uniform",
                    robust::Distribution::Normal => "normal",
                },
            })
        }).collect::<Vec<_>>(),
    });
    // Only where it is one: the hash of a study without is what it was.
    if let Some(c) = calibrated {
        // The factor is the fit's, computed by the run from the measurements.
        let robust::CalibratedDraws { params, cholesky: _ } = c;
        form["calibrated"] =
            json!(params.iter().map(|(p, log)| json!([p.name(), log])).collect::<Vec<_>>());
    }
    form
}
