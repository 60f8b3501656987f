//! Stage two: raw study -> validated [`Study`].

use std::collections::BTreeSet;

use solver_core::exposure::{Direction, Operation, RoadClass};
use solver_core::peaks::Band;
use solver_core::{DrumPoint, Excitation, Param, Params};

use crate::Metric;

use crate::raw::{
    OneOrMany, RawAxis, RawDrum, RawOperation, RawOptimize, RawSampling, RawSensitivity, RawStudy,
};
use crate::{
    Axis, Bound, Effect, ErrorKind, FrontSpec, Optimize, Order, Ranking, SampleDesign, Sampling,
    SamplingMethod, Sensitivity, Side, SobolInput, Study,
};

/// Column names that an axis may not take.
const RESERVED: [&str; 4] = ["config_id", "status", "feasible", "violations"];

/// The most configurations a study's grid or samples, and the most evaluations its
/// sensitivity design, may have: 2^40, about 10^12 (months on a cluster).
const MAX_GRID: u64 = 1 << 40;

/// The most values one axis may have (a million; the grid is their product).
const MAX_AXIS_VALUES: i64 = 1_000_000;

/// The most configurations listed per drum point (`rank.top`) or given curves
/// (`output.curves_top`): each is kept in memory and written to the summary.
const MAX_LISTED: i64 = 100_000;

/// The most bootstrap resamples (each holds its sums per metric column).
const MAX_BOOTSTRAP: i64 = 100_000;

/// The most `[[drum]]` operating points (a roller has two or three): each gives a
/// column per metric that depends on it.
const MAX_DRUMS: usize = 100;

/// The most `[[operation]]`s of a day: each gives columns of its own.
const MAX_OPERATIONS: usize = 100;

pub(crate) fn invalid(
    key: impl Into<String>,
    value: impl std::fmt::Debug,
    reason: impl Into<String>,
) -> ErrorKind {
    let value = clip(&format!("{value:?}"), MAX_SHOWN);
    ErrorKind::Invalid { key: key.into(), value, reason: reason.into() }
}

/// The most characters of a value a message shows (a longer one is cut, with its
/// length).
pub(crate) const MAX_SHOWN: usize = 80;

/// `text`, or where it is longer than `max` characters its first `max` and
/// `... (N characters)`.
pub(crate) fn clip(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text.to_owned(),
        Some((end, _)) => {
            format!("{}... ({} characters)", &text[..end], text.chars().count())
        }
    }
}

/// A TOML value as TOML writes it (`inf`, `"text"`, `{ min = 1 }`), for messages:
/// not its Rust form (`Float(inf)`).
pub(crate) struct Written<'a>(pub(crate) &'a toml::Value);

impl std::fmt::Debug for Written<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self.0, f)
    }
}

/// The tag of a drum point in result columns: its frequency in Hz, `28hz`, `27.5hz`.
pub fn drum_tag(freq_hz: f64) -> String {
    format!("{freq_hz}hz")
}

fn param_names() -> String {
    Param::ALL.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ")
}

/// The parameter `name` (at `key`), else an error suggesting the closest names.
pub(crate) fn param(key: &str, name: &str) -> Result<Param, ErrorKind> {
    Param::from_name(name).ok_or_else(|| {
        let reason = crate::suggest::unknown(
            &format!("unknown parameter {name:?}"),
            name,
            Param::ALL.iter().map(|p| p.name()),
            &format!("the parameters are {}", param_names()),
        );
        invalid(key, name, reason)
    })
}

fn positive(key: &str, v: f64) -> Result<f64, ErrorKind> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(invalid(key, v, "must be finite and > 0")) }
}

/// The ranges of a study's scalars outside the parameters (those are
/// `solver_core::ParamKind::range`): every roller and site cabsweep is for, with room
/// to spare; docs/study-format.md states them.
pub mod ranges {
    /// The harmonic road's amplitude, m.
    pub const ROAD_AMPLITUDE_M: (f64, f64) = (1e-6, 1.0);
    /// The road band's ends, Hz.
    pub const BAND_HZ: (f64, f64) = (1e-3, 1e3);
    /// A drum point's frequency, Hz.
    pub const DRUM_HZ: (f64, f64) = (1.0, 500.0);
    /// A drum point's amplitude, m.
    pub const DRUM_AMPLITUDE_M: (f64, f64) = (1e-6, 0.1);
    /// An operation's speed, km/h.
    pub const SPEED_KMH: (f64, f64) = (0.1, 100.0);
    /// An operation's road roughness `G_d(n0)`, m^3 (ISO 8608 A to H: 1.6e-5 to 0.26).
    pub const GD0_M3: (f64, f64) = (1e-9, 1.0);
    /// The most an isolator's static sag can be on any roller, m: a bound above it
    /// (centimetres meant?) is refused.
    pub const SAG_M: f64 = 1.0;
    /// The most an isolator's stroke (amplitude or rms) can be on any roller, m.
    pub const STROKE_M: f64 = 0.5;
}

/// `v`, if it is within `[lo, hi]` (in `unit`).
fn within(key: &str, v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<f64, ErrorKind> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        let text = |v: f64| {
            if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
                format!("{v}")
            } else {
                format!("{v:e}")
            }
        };
        Err(invalid(key, v, format!("must be from {} to {} {unit}", text(lo), text(hi))))
    }
}

/// Characters of a study's name at most (it names the results folder, and a shard's
/// `-shard-I-of-N` beside it).
pub const MAX_NAME: usize = 100;

pub(crate) fn resolve(raw: RawStudy, options: &crate::LoadOptions) -> Result<Study, ErrorKind> {
    let name = raw.name.trim().to_owned();
    if name.len() > MAX_NAME {
        return Err(invalid(
            "name",
            format!("{}...", name.chars().take(40).collect::<String>()),
            format!(
                "is {} characters long; at most {MAX_NAME} (it names the results folder)",
                name.len()
            ),
        ));
    }
    if name.is_empty()
        || name.starts_with('.')
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(invalid(
            "name",
            &raw.name,
            "must be non-empty, of letters, digits, '-', '_', '.', and not start with '.' (it names the results folder)",
        ));
    }

    let mut base = match raw.model.preset.as_deref() {
        None | Some("reference") => Params::REFERENCE,
        Some(other) => {
            return Err(invalid(
                "model.preset",
                other,
                "unknown preset; the presets are: reference",
            ));
        }
    };
    for (k, &v) in &raw.model.params {
        let key = format!("model.params.{k}");
        base.set(param(&key, k)?, v);
    }
    let warnings = match base.validate() {
        Ok(w) => w.iter().map(ToString::to_string).collect(),
        Err(e) => {
            return Err(invalid(format!("model.params.{}", e.param()), e.value(), e.to_string()));
        }
    };
    if let Some((p, v)) = base.implausible() {
        return Err(invalid(format!("model.params.{p}"), v, outside(p)));
    }

    let (road_amplitude, band) = match &raw.road {
        None => (0.01, Band { lo_hz: 0.1, hi_hz: 10.0 }),
        Some(r) => {
            let amp = positive("road.amplitude", r.amplitude.unwrap_or(0.01))?;
            let amp = within("road.amplitude", amp, ranges::ROAD_AMPLITUDE_M, "m")?;
            let band = match r.band.as_deref() {
                None => Band { lo_hz: 0.1, hi_hz: 10.0 },
                Some(&[lo, hi]) => {
                    let band = Band::new(lo, hi)
                        .map_err(|e| invalid("road.band", [lo, hi], e.to_string()))?;
                    within("road.band", lo, ranges::BAND_HZ, "Hz")?;
                    within("road.band", hi, ranges::BAND_HZ, "Hz")?;
                    band
                }
                Some(other) => {
                    return Err(invalid("road.band", other, "must be [lo, hi] in Hz"));
                }
            };
            (amp, band)
        }
    };

    if raw.drum.len() > MAX_DRUMS {
        return Err(invalid(
            "drum",
            raw.drum.len(),
            format!(
                "at most {MAX_DRUMS} [[drum]] operating points (each gives a column per metric that depends on it)"
            ),
        ));
    }
    if raw.operation.len() > MAX_OPERATIONS {
        return Err(invalid(
            "operation",
            raw.operation.len(),
            format!("at most {MAX_OPERATIONS} [[operation]]s (each gives columns of its own)"),
        ));
    }
    if raw.drum.is_empty() {
        return Err(invalid(
            "drum",
            Vec::<f64>::new(),
            "at least one [[drum]] operating point is required (frequency and amplitude)",
        ));
    }
    let mut drums = Vec::new();
    let mut drum_tags = Vec::new();
    for (i, d) in raw.drum.iter().enumerate() {
        let point = drum_point(i, d)?;
        let tag = drum_tag(point.freq_hz);
        if drum_tags.contains(&tag) {
            return Err(invalid(
                format!("drum[{i}].frequency"),
                d.frequency,
                "duplicate drum frequency",
            ));
        }
        drum_tags.push(tag);
        drums.push(point);
    }

    let mut operations = Vec::new();
    let mut operation_names: Vec<String> = Vec::new();
    for (i, o) in raw.operation.iter().enumerate() {
        let op = operation(i, o, &drums, &drum_tags)?;
        if operation_names.contains(&o.name) {
            return Err(invalid(
                format!("operation[{i}].name"),
                &o.name,
                "two operations of one name",
            ));
        }
        operation_names.push(o.name.clone());
        operations.push(op);
    }
    let hours: f64 = operations.iter().map(|o| o.hours).sum();
    if hours > 24.0 {
        return Err(invalid(
            "operation.hours",
            hours,
            "the operations' hours add up to more than the 24 of a day",
        ));
    }
    let metric = |key: &str, name: &str| metric(key, name, &operation_names);

    // The grid's size from the counts as written, before any axis's values are
    // built: a file of many axes of a million values each is refused here, not after
    // gigabytes of them (an axis's own count out of bounds is refused by `axis`,
    // before its values are built, with its own message).
    let grid = raw.axis.iter().fold(1u64, |g, a| g.saturating_mul(written_count(a)));
    if grid > MAX_GRID {
        return Err(invalid(
            "axis",
            grid,
            format!("the grid has more than {MAX_GRID} configurations"),
        ));
    }
    let mut axes = Vec::new();
    let mut names = BTreeSet::new();
    for (i, a) in raw.axis.iter().enumerate() {
        let axis = axis(i, a, &base)?;
        if !names.insert(axis.name.clone()) {
            return Err(invalid(format!("axis[{i}].name"), &axis.name, "duplicate axis name"));
        }
        axes.push(axis);
    }
    // One parameter set twice, or set after an axis scales it: the later axis, or an
    // axis over [model.params], would win silently, and the scales be lost. (A scale
    // after a set multiplies the value set: that is kept.)
    for (j, a) in axes.iter().enumerate() {
        let Effect::Set(ps) = &a.effect else { continue };
        for &p in ps {
            let scalers: Vec<String> = axes[..j]
                .iter()
                .filter(|b| matches!(&b.effect, Effect::Scale(t) if t.iter().any(|&(q, _)| q == p)))
                .map(|b| format!("`{}`", b.name))
                .collect();
            if let Some((last, rest)) = scalers.split_last() {
                let (who, lost, them) = if rest.is_empty() {
                    (format!("axis {last} scales"), "its scale is", "it")
                } else {
                    (
                        format!("axes {} and {last} scale", rest.join(", ")),
                        "their scales are",
                        "them",
                    )
                };
                return Err(invalid(
                    format!("axis[{j}].set"),
                    p.name(),
                    format!(
                        "{who} {p}, and axis `{}` sets it after {them}, so {lost} lost at every value: put axis `{}` before {them} (a scale after a set multiplies the value set)",
                        a.name, a.name
                    ),
                ));
            }
            let earlier =
                axes[..j].iter().find(|b| matches!(&b.effect, Effect::Set(q) if q.contains(&p)));
            if let Some(b) = earlier {
                return Err(invalid(
                    format!("axis[{j}].set"),
                    p.name(),
                    format!(
                        "axis `{}` sets {p} too, and axis `{}` would overwrite it: set it on one axis",
                        b.name, a.name
                    ),
                ));
            }
            if raw.model.params.contains_key(p.name()) {
                return Err(invalid(
                    format!("axis[{j}].set"),
                    p.name(),
                    format!(
                        "[model.params] sets {p} too, and axis `{}` overwrites it at every value: remove one of the two",
                        a.name
                    ),
                ));
            }
        }
    }

    let by_name = raw.rank.by.as_deref().unwrap_or("seat_combined_peak");
    let order = match raw.rank.order.as_deref() {
        None | Some("asc") => Order::Asc,
        Some("desc") => Order::Desc,
        Some(other) => return Err(invalid("rank.order", other, "must be \"asc\" or \"desc\"")),
    };
    let top = count("rank.top", raw.rank.top.unwrap_or(10), 1, MAX_LISTED)? as usize;
    let curves_top =
        count("output.curves_top", raw.output.curves_top.unwrap_or(10), 0, MAX_LISTED)? as usize;
    if let Some(dir) = &raw.output.dir
        && dir.trim().is_empty()
    {
        return Err(invalid("output.dir", dir, "must not be empty"));
    }

    let mut warnings = warnings;
    let sampling = match &raw.sampling {
        None => None,
        Some(r) => Some(sampling(r, &axes, &mut warnings)?),
    };
    let sensitivity = match &raw.sensitivity {
        None => None,
        Some(r) => Some(sensitivity(r, &base, &metric, !operations.is_empty(), &mut warnings)?),
    };

    let mut study = Study {
        name,
        description: raw.description,
        base,
        excitation: Excitation { road_amplitude, band, drums, operations },
        drum_tags,
        operation_names,
        axes,
        // `by` and `pareto` are resolved below, once `[robust]`'s columns are known.
        rank: Ranking {
            by: Metric::CombinedPeak(solver_core::Dof::Seat),
            order,
            top,
            pareto: Vec::new(),
        },
        output_dir: raw.output.dir,
        curves_top,
        warnings,
        sampling,
        sensitivity,
        constraints: Vec::new(),
        optimize: None,
        robust: None,
    };
    if let Some(r) = &raw.robust {
        let constrained: Vec<&String> = raw.constraints.keys().collect();
        study.robust = Some(crate::robust::resolve(r, &study, by_name, order, &constrained)?);
    }
    study.rank.by = study_metric("rank.by", by_name, &study)?;
    if let Some(names) = &raw.rank.pareto {
        if names.len() < 2 {
            return Err(invalid("rank.pareto", names, "name two or more metrics"));
        }
        for (i, n) in names.iter().enumerate() {
            let key = format!("rank.pareto[{i}]");
            let m = study_metric(&key, n, &study)?;
            if study.rank.pareto.contains(&m) {
                return Err(invalid(key, n, "is named twice: a front's objectives differ"));
            }
            study.rank.pareto.push(m);
        }
    }
    // The metric and mode columns depend on the drum points and operations: an axis
    // may take none of their names either.
    let taken: Vec<String> = crate::columns::metric_columns(&study)
        .into_iter()
        .map(|c| c.name)
        .chain((1..=crate::columns::MODE_COLUMNS).flat_map(crate::columns::mode_columns))
        .collect();
    if let Some((i, a)) = study.axes.iter().enumerate().find(|(_, a)| taken.contains(&a.name)) {
        return Err(invalid(
            format!("axis[{i}].name"),
            &a.name,
            "clashes with a results column; choose another name",
        ));
    }
    study.constraints = constraints(&raw.constraints, &study)?;
    if let Some(mut r) = study.robust.take() {
        crate::robust::hold_bounds(&mut r, &study, &study.constraints);
        study.robust = Some(r);
    }
    if let Some(o) = &raw.optimize {
        study.optimize = Some(optimize(o, &study)?);
    }
    robust_against_variables(&study)?;
    for f in implausible(&study) {
        if options.allow_implausible {
            study.warnings.push(format!(
                "{} = {:?}: {} (allowed by --allow-implausible)",
                f.key, f.value, f.reason
            ));
        } else {
            return Err(ErrorKind::Implausible {
                key: f.key,
                value: format!("{:?}", f.value),
                reason: f.reason,
            });
        }
    }
    let slips = slips(&study, &raw.axis);
    study.warnings.extend(slips);
    study.warnings.extend(crate::far_modes::warnings(&study));
    Ok(study)
}

/// The slips a first study makes that are valid but almost certainly not meant, as
/// warnings with the value and the reason: a stiffness under 1e3 N/m or a mass
/// under 1 kg (at the baseline or at an end of an axis), a `logspace` whose values
/// look like exponents. (A value no roller has is refused: [`implausible`].)
fn slips(study: &Study, raw_axes: &[crate::raw::RawAxis]) -> Vec<String> {
    use solver_core::ParamKind;
    let mut out = Vec::new();
    let soft = |p: Param, v: f64| match p.kind() {
        ParamKind::Stiffness if v < 1e3 => Some(format!(
            "{p} = {v} N/m is under 1e3 N/m, softer than any seat or mount (a value in kN/m, or exponents, meant?)"
        )),
        ParamKind::Mass if v < 1.0 => {
            Some(format!("{p} = {v} kg is under 1 kg (a value in tonnes meant?)"))
        }
        _ => None,
    };
    for p in Param::ALL {
        if let Some(w) = soft(p, study.base.get(p)) {
            out.push(format!("the baseline's {w}"));
        }
    }
    for (i, (a, raw)) in study.axes.iter().zip(raw_axes).enumerate() {
        let (lo, hi) = a.range();
        let touched: Vec<Param> = match &a.effect {
            Effect::Set(ps) => ps.clone(),
            Effect::Scale(terms) => terms.iter().map(|&(p, _)| p).collect(),
        };
        if let (Some((start, stop, _)), Effect::Set(ps)) = (raw.logspace, &a.effect) {
            let big = ps.iter().any(|p| {
                matches!(p.kind(), ParamKind::Stiffness | ParamKind::Damping | ParamKind::Mass)
            });
            if big && start.abs() <= 20.0 && stop.abs() <= 20.0 {
                out.push(format!(
                    "axis[{i}].logspace = [{start}, {stop}, ..] sets {} from {start} to {stop}: logspace takes the values, not their exponents (10^{start} to 10^{stop} is logspace = [{:e}, {:e}, n])",
                    ps.iter().map(|p| p.name()).collect::<Vec<_>>().join(", "),
                    10f64.powf(start),
                    10f64.powf(stop)
                ));
                continue;
            }
        }
        for v in [lo, hi] {
            let mut q = study.base;
            a.apply(&mut q, v);
            if let Some(w) = touched.iter().find_map(|&p| soft(p, q.get(p))) {
                out.push(format!("axis[{i}] `{}` = {v}: {w}", a.name));
                break;
            }
        }
    }
    out
}

/// A value of a study outside what any roller has.
pub(crate) struct Implausible {
    /// Its key path.
    pub(crate) key: String,
    /// The value.
    pub(crate) value: f64,
    /// What no roller has, and the likely slip.
    pub(crate) reason: String,
}

/// The values of `study` outside what any roller has, in the order of the file's
/// sections: a bound of `[constraints]` ([`implausible_bound`]), a value of
/// `[optimize.front]` or an `exceed` of `[robust]` above the most its travel column
/// can be ([`travel_limit`]: a sag bound of 5, centimetres meant, removes nothing).
fn implausible(study: &Study) -> Vec<Implausible> {
    let mut out = Vec::new();
    for b in &study.constraints {
        let side = if b.side == Side::Min { "min" } else { "max" };
        let key = format!("constraints.{}.{side}", b.column);
        out.extend(implausible_bound(&key, &b.column, b.value, study));
    }
    if let Some(f) = study.optimize.as_ref().and_then(|o| o.front.as_ref()) {
        for (i, &v) in f.values.iter().enumerate() {
            let key = format!("optimize.front.values[{i}]");
            out.extend(f.columns.iter().find_map(|c| beyond_travel(&key, c, v, study)));
        }
    }
    if let Some(r) = &study.robust {
        for m in &r.metrics {
            if let Some(v) = m.exceed {
                let key = format!("robust.exceed.{}", m.column);
                out.extend(beyond_travel(&key, &m.column, v, study));
            }
        }
    }
    out
}

/// What no roller has in a bound of `value` on `column` of `study` (at `key`): a
/// value above the most its travel column can be ([`beyond_travel`]), or a bound on
/// a parameter outside its range (`ParamKind::range`).
pub(crate) fn implausible_bound(
    key: &str,
    column: &str,
    value: f64,
    study: &Study,
) -> Option<Implausible> {
    if let Some(f) = beyond_travel(key, column, value, study) {
        return Some(f);
    }
    let p = Param::from_name(column).filter(|p| !p.kind().plausible(value))?;
    Some(Implausible {
        key: key.to_owned(),
        value,
        reason: format!(
            "no roller has {p} there: a {} is {} (docs/study-format.md, Validation)",
            p.kind().noun(),
            p.kind().range_words()
        ),
    })
}

/// `value` on travel column `column` of `study` (at `key`), if it is above the most
/// any roller's can be ([`travel_limit`]), with the likely slip.
fn beyond_travel(key: &str, column: &str, value: f64, study: &Study) -> Option<Implausible> {
    let (what, max) = travel_limit(column, study)?;
    if value <= max {
        return None;
    }
    // The value in centimetres and millimetres, to 12 digits (v / 100 is not always
    // the decimal shift it reads as).
    let tidy = |x: f64| format!("{x:.12e}").parse::<f64>().unwrap_or(x);
    Some(Implausible {
        key: key.to_owned(),
        value,
        reason: format!(
            "{column} is a {what}, and no roller's is above {max} m: {what}s are in m ({value} cm is {}, {value} mm is {})",
            tidy(value / 100.0),
            tidy(value / 1000.0)
        ),
    })
}

/// The most any roller's `column` of `study` can be, with what the column is ("sag",
/// "stroke"), for its travel columns: the sags, strokes and rms strokes, and
/// `[robust]`'s statistics of them (not the share of cases above a value).
fn travel_limit(column: &str, study: &Study) -> Option<(&'static str, f64)> {
    let c = crate::columns::metric_columns(study).into_iter().find(|c| c.name == column)?;
    let metric = match c.metric {
        Metric::Robust(k) => {
            let r = study.robust.as_ref()?;
            let rc = &r.columns[usize::from(k)];
            // The statistics in the metric's unit; a share or a count is no travel.
            use crate::robust::Stat;
            match rc.stat {
                Stat::Worst | Stat::Mean | Stat::Quantile(_) | Stat::Scenario(_) => {
                    r.metrics[rc.metric?].metric
                }
                _ => return None,
            }
        }
        m => m,
    };
    match metric {
        Metric::Sag(_) => Some(("sag", ranges::SAG_M)),
        Metric::StrokePeak(_) | Metric::StrokeDrum(_) | Metric::OpStrokeRms(..) => {
            Some(("stroke", ranges::STROKE_M))
        }
        _ => None,
    }
}

/// Refuses `[optimize]` variables of their own that set a parameter a `[robust]`
/// scenario or tolerance changes (the case would undo the variable, or move it), or
/// that scale one a scenario sets (the case would replace the scaled value: the
/// variable would change nothing in it).
fn robust_against_variables(study: &Study) -> Result<(), ErrorKind> {
    let (Some(r), Some(o)) = (&study.robust, &study.optimize) else { return Ok(()) };
    if o.from_axes {
        return Ok(());
    }
    for (i, v) in o.variables.iter().enumerate() {
        if let Effect::Scale(terms) = &v.effect {
            for &(p, _) in terms {
                if let Some(s) = r.scenarios.iter().find(|s| s.set.iter().any(|&(q, _)| q == p)) {
                    return Err(invalid(
                        format!("optimize.variable[{i}].scale"),
                        p.name(),
                        format!(
                            "robust scenario `{}` sets {p}, which replaces the value variable `{}` scales in its cases, so the variable changes nothing there: vary it in one place (a scenario's `factor` multiplies instead)",
                            s.name, v.name
                        ),
                    ));
                }
            }
        }
        let Effect::Set(ps) = &v.effect else { continue };
        for &p in ps {
            let scenario =
                r.scenarios.iter().find(|s| s.set.iter().chain(&s.factor).any(|&(q, _)| q == p));
            if let Some(s) = scenario {
                return Err(invalid(
                    format!("optimize.variable[{i}].set"),
                    p.name(),
                    format!("robust scenario `{}` changes {p} too: vary it in one place", s.name),
                ));
            }
            if r.tolerances.iter().any(|t| t.params.contains(&p)) {
                return Err(invalid(
                    format!("optimize.variable[{i}].set"),
                    p.name(),
                    format!("a [[robust.tolerance]] varies {p} too: vary it in one place"),
                ));
            }
        }
    }
    Ok(())
}

/// The metric `name` of `study`: one of its `[robust]` columns, else [`metric`].
pub(crate) fn study_metric(key: &str, name: &str, study: &Study) -> Result<Metric, ErrorKind> {
    if let Some(k) =
        study.robust.as_ref().and_then(|r| r.columns.iter().position(|c| c.name == name))
    {
        return Ok(Metric::Robust(k as u16));
    }
    let robust: Vec<&str> = study
        .robust
        .as_ref()
        .map(|r| r.columns.iter().map(|c| c.name.as_str()).collect())
        .unwrap_or_default();
    metric_among(key, name, &study.operation_names, &robust)
}

/// The bounds of `[constraints]` (a table `{ min = .., max = .. }` per column).
fn constraints(
    raw: &std::collections::BTreeMap<String, toml::Value>,
    study: &Study,
) -> Result<Vec<Bound>, ErrorKind> {
    let mut out = Vec::new();
    for (column, v) in raw {
        let key = format!("constraints.{column}");
        known_column(&key, column, study)?;
        let Some(table) = v.as_table() else {
            return Err(invalid(key, Written(v), "must be a table: { min = .., max = .. }"));
        };
        let mut bounds = [None, None];
        for (k, x) in table {
            let side = match k.as_str() {
                "min" => 0,
                "max" => 1,
                other => {
                    return Err(invalid(
                        format!("{key}.{other}"),
                        Written(x),
                        "unknown key; a bound has `min` and/or `max`",
                    ));
                }
            };
            let value = match x {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    return Err(invalid(format!("{key}.{k}"), Written(other), "must be a number"));
                }
            };
            if !value.is_finite() {
                return Err(invalid(format!("{key}.{k}"), value, "must be finite"));
            }
            bounds[side] = Some(value);
        }
        match bounds {
            [None, None] => return Err(invalid(key, Written(v), "give `min`, `max` or both")),
            [Some(lo), Some(hi)] if lo > hi => {
                return Err(invalid(key, [lo, hi], "`min` is above `max`"));
            }
            _ => {}
        }
        for (side, b) in [(Side::Min, bounds[0]), (Side::Max, bounds[1])] {
            if let Some(value) = b {
                out.push(Bound { column: column.clone(), side, value });
            }
        }
    }
    Ok(out)
}

/// `Ok` when `column` is a numeric result column of `study`, else an error naming the
/// closest column names.
pub(crate) fn known_column(key: &str, column: &str, study: &Study) -> Result<(), ErrorKind> {
    let names = crate::columns::numeric_columns(study);
    if names.iter().any(|n| n == column) {
        return Ok(());
    }
    Err(invalid(key, column, unknown_column(column, &names)))
}

/// Why `column`, none of `names`, is refused: the closest of them suggested (if one
/// is close), and the three closest listed.
fn unknown_column(column: &str, names: &[String]) -> String {
    let mut by_distance: Vec<(usize, &String)> =
        names.iter().map(|n| (crate::suggest::distance(column, n), n)).collect();
    by_distance.sort();
    let closest: Vec<&str> = by_distance.iter().take(3).map(|(_, n)| n.as_str()).collect();
    crate::suggest::unknown(
        "the results have no such numeric column",
        column,
        names.iter().map(String::as_str),
        &format!("the closest are {}", closest.join(", ")),
    )
}

/// An integer key in `min..=max` as `u64`.
pub(crate) fn count(key: &str, v: i64, min: i64, max: i64) -> Result<u64, ErrorKind> {
    if v < min {
        Err(invalid(key, v, format!("must be >= {min}")))
    } else if v > max {
        Err(invalid(key, v, format!("must be <= {max}")))
    } else {
        Ok(v as u64)
    }
}

fn power_of_two_warning(key: &str, n: u64, warnings: &mut Vec<String>) {
    if !n.is_power_of_two() {
        warnings.push(format!(
            "`{key}` = {n} is not a power of two: a Sobol design is balanced only at powers of two (next: {})",
            n.next_power_of_two()
        ));
    }
}

fn sampling(
    r: &RawSampling,
    axes: &[Axis],
    warnings: &mut Vec<String>,
) -> Result<SampleDesign, ErrorKind> {
    let method = match r.method.as_str() {
        "lhs" => SamplingMethod::Lhs,
        "sobol" => SamplingMethod::Sobol,
        other => return Err(invalid("sampling.method", other, "must be \"lhs\" or \"sobol\"")),
    };
    let samples = count("sampling.samples", r.samples, 1, MAX_GRID as i64)?;
    let seed = count("sampling.seed", r.seed.unwrap_or(0), 0, i64::MAX)?;
    if axes.is_empty() {
        return Err(invalid(
            "sampling",
            r.method.as_str(),
            "needs at least one [[axis]] to sample",
        ));
    }
    if let Some((i, a)) = axes.iter().enumerate().find(|(_, a)| {
        let (lo, hi) = a.range();
        hi <= lo
    }) {
        return Err(invalid(
            format!("axis[{i}]"),
            &a.values,
            "a sampled axis needs a range: two or more distinct values",
        ));
    }
    if method == SamplingMethod::Sobol {
        power_of_two_warning("sampling.samples", samples, warnings);
    }
    let spec = Sampling { method, samples, seed };
    SampleDesign::new(spec, axes.len()).map_err(|e| invalid("sampling", axes.len(), e.to_string()))
}

/// The metric `name` of a study with operations `ops`: one of [`Metric::all`], the
/// day's exposure (`a8`, ...) or an operation's (`op_compaction_seat_z_aw`), the
/// last two only with operations.
pub(crate) fn metric(key: &str, name: &str, ops: &[String]) -> Result<Metric, ErrorKind> {
    metric_among(key, name, ops, &[])
}

/// [`metric`], where the names of `more` (a study's `[robust]` columns, which the
/// caller has looked for already) are metrics too: an unknown name is refused with
/// the closest of all of them, and the list.
fn metric_among(key: &str, name: &str, ops: &[String], more: &[&str]) -> Result<Metric, ErrorKind> {
    let of_op = ops.iter().enumerate().find_map(|(o, op)| {
        let what = name.strip_prefix("op_")?.strip_prefix(op.as_str())?.strip_prefix('_')?;
        Metric::of_operation_named(what, o)
    });
    match of_op.or_else(|| Metric::from_name(name)) {
        Some(m) if m.needs_operations() && ops.is_empty() => Err(invalid(
            key,
            name,
            "the daily exposure needs the operations of a day: add [[operation]] sections",
        )),
        Some(m) => Ok(m),
        None => {
            let mut all: Vec<String> = Metric::all().iter().map(|m| m.name()).collect();
            // The names a study of these operations may write, to suggest from.
            let mut known = all.clone();
            if !ops.is_empty() {
                all.extend(Metric::EXPOSURE.iter().map(|m| m.name()));
                known.extend(Metric::EXPOSURE.iter().map(|m| m.name()));
                all.extend(
                    Metric::of_operation(0)
                        .iter()
                        .map(|m| format!("op_{{operation}}_{}", m.name())),
                );
                for (o, op) in ops.iter().enumerate() {
                    known.extend(
                        Metric::of_operation(o).iter().map(|m| format!("op_{op}_{}", m.name())),
                    );
                }
            }
            let mut list = format!("the metrics are {}", all.join(", "));
            if !more.is_empty() {
                list.push_str(&format!("; and [robust]'s columns {}", more.join(", ")));
            }
            let known = known.iter().map(String::as_str).chain(more.iter().copied());
            let head = format!("unknown metric {name:?}");
            Err(invalid(key, name, crate::suggest::unknown(&head, name, known, &list)))
        }
    }
}

/// Operation `i` of the study; `drums` and their `tags` are the study's drum points.
fn operation(
    i: usize,
    o: &RawOperation,
    drums: &[DrumPoint],
    tags: &[String],
) -> Result<Operation, ErrorKind> {
    let key = |k: &str| format!("operation[{i}].{k}");
    if o.name.is_empty() || !o.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(invalid(
            key("name"),
            &o.name,
            "must be non-empty, of letters, digits and '_' (it names the operation's columns)",
        ));
    }
    let speed_kmh = positive(&key("speed_kmh"), o.speed_kmh)?;
    let speed_kmh = within(&key("speed_kmh"), speed_kmh, ranges::SPEED_KMH, "km/h")?;
    let gd0 = match (&o.road, o.gd0) {
        (Some(class), None) => RoadClass::from_letter(class)
            .ok_or_else(|| {
                invalid(key("road"), class, "unknown ISO 8608 road class; the classes are A to H")
            })?
            .gd0(),
        (None, Some(g)) => within(&key("gd0"), positive(&key("gd0"), g)?, ranges::GD0_M3, "m^3")?,
        (Some(class), Some(g)) => {
            return Err(invalid(
                key("road"),
                class,
                format!("give one of `road` and `gd0`, not both (gd0 = {g})"),
            ));
        }
        (None, None) => {
            return Err(invalid(
                key("road"),
                "missing",
                "give the road: `road` (ISO 8608 class A to H) or `gd0` (G_d(n0), m^3)",
            ));
        }
    };
    let waviness = o.waviness.unwrap_or(2.0);
    if !(waviness.is_finite() && waviness > 0.0 && waviness <= 5.0) {
        return Err(invalid(key("waviness"), waviness, "must be in (0, 5]"));
    }
    let direction = match o.direction.as_deref() {
        None => Direction::DrumFirst,
        Some(d) => Direction::from_name(d).ok_or_else(|| {
            invalid(key("direction"), d, "must be \"drum_first\" or \"tire_first\"")
        })?,
    };
    let drum = match &o.drum {
        None => None,
        Some(tag) => match tags.iter().position(|t| t == tag) {
            Some(d) => Some(drums[d]),
            None => {
                return Err(invalid(
                    key("drum"),
                    tag,
                    format!("no [[drum]] has this tag; the drum points are {}", tags.join(", ")),
                ));
            }
        },
    };
    let hours = positive(&key("hours"), o.hours)?;
    Ok(Operation { speed: speed_kmh / 3.6, gd0, waviness, direction, drum, hours })
}

fn params_list(key: &str, names: &[String]) -> Result<Vec<Param>, ErrorKind> {
    let mut out = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let p = param(&format!("{key}[{i}]"), n)?;
        if out.contains(&p) {
            return Err(invalid(format!("{key}[{i}]"), n, "listed twice"));
        }
        out.push(p);
    }
    Ok(out)
}

/// Whether a default OAT analysis of `base` varies `p` (see its call); `h_s` only
/// enters with operations.
fn oat_by_default(base: &Params, p: Param, operations: bool) -> bool {
    let moved = |q: Param| base.get(q).to_bits() != Params::REFERENCE.get(q).to_bits();
    match p {
        Param::HS => operations,
        _ if !p.kind().is_law() => true,
        Param::FZC1 => moved(p) || moved(Param::RC1),
        Param::FZC2 => moved(p) || moved(Param::RC2),
        Param::FZD => moved(p) || moved(Param::RD),
        _ => moved(p),
    }
}

/// The roller with `p` set to `v` (the rest at the baseline) must be physical and
/// a roller's.
fn physical_at(key: &str, base: &Params, p: Param, v: f64) -> Result<(), ErrorKind> {
    let mut q = *base;
    q.set(p, v);
    q.validate().map_err(|e| {
        invalid(key, v, format!("makes the roller non-physical at this value of {p}: {e}"))
    })?;
    match q.implausible() {
        Some((p, x)) => Err(invalid(key, v, format!("makes {p} = {x}, which {}", outside(p)))),
        None => Ok(()),
    }
}

/// Why a value of `p` outside its roller's range is refused.
pub(crate) fn outside(p: Param) -> String {
    format!(
        "is outside any roller: a {} must be {} (docs/study-format.md, Validation)",
        p.kind().noun(),
        p.kind().range_words()
    )
}

/// The value of an optional key as written, if given.
fn given<T: std::fmt::Debug>(v: &Option<T>) -> Option<String> {
    v.as_ref().map(|v| format!("{v:?}"))
}

fn sensitivity(
    r: &RawSensitivity,
    base: &Params,
    metric: &dyn Fn(&str, &str) -> Result<Metric, ErrorKind>,
    operations: bool,
    warnings: &mut Vec<String>,
) -> Result<Sensitivity, ErrorKind> {
    // Keys of the other method, with their values as written.
    let only = |keys: &[(&str, Option<String>)], method: &str| -> Result<(), ErrorKind> {
        match keys.iter().find_map(|(k, v)| v.as_ref().map(|v| (k, v))) {
            Some((k, v)) => Err(ErrorKind::Invalid {
                key: format!("sensitivity.{k}"),
                value: v.clone(),
                reason: format!("does not apply to method = \"{method}\""),
            }),
            None => Ok(()),
        }
    };
    match r.method.as_str() {
        "oat" => {
            let ranges = (!r.ranges.is_empty()).then_some(&r.ranges);
            only(
                &[
                    ("spread", given(&r.spread)),
                    ("ranges", given(&ranges)),
                    ("metrics", given(&r.metrics)),
                    ("samples", given(&r.samples)),
                    ("bootstrap", given(&r.bootstrap)),
                    ("confidence", given(&r.confidence)),
                    ("seed", given(&r.seed)),
                ],
                "oat",
            )?;
            let step = r.step.unwrap_or(1e-3);
            if !(step > 0.0 && step < 0.5) {
                return Err(invalid("sensitivity.step", step, "must be in (0, 0.5)"));
            }
            let params = match &r.params {
                Some(names) => params_list("sensitivity.params", names)?,
                // The 22 of sections 1-3, and the element-law parameters that enter:
                // those the baseline moves from their defaults (at eta = 0, r = 1 and
                // a = 1 a relative step is zero or leaves the admissible range), and
                // fz of an element whose r is not 1 (with r = 1 it does not enter).
                None => Param::ALL
                    .into_iter()
                    .filter(|&p| oat_by_default(base, p, operations))
                    .collect(),
            };
            for &p in &params {
                for f in [1.0 + step, 1.0 - step] {
                    physical_at("sensitivity.step", base, p, base.get(p) * f)?;
                }
            }
            Ok(Sensitivity::Oat { step, params })
        }
        "sobol" => {
            only(&[("step", given(&r.step))], "sobol")?;
            let mut inputs = Vec::new();
            let listed = match &r.params {
                Some(names) => params_list("sensitivity.params", names)?,
                None => Vec::new(),
            };
            if !listed.is_empty() {
                let Some(spread) = r.spread else {
                    return Err(invalid(
                        "sensitivity.spread",
                        "missing",
                        "`params` needs `spread` (e.g. 0.3 for +-30 % about the baseline)",
                    ));
                };
                if !(spread > 0.0 && spread < 1.0) {
                    return Err(invalid("sensitivity.spread", spread, "must be in (0, 1)"));
                }
                for p in listed {
                    let v = base.get(p);
                    let (a, b) = (v * (1.0 - spread), v * (1.0 + spread));
                    inputs.push(SobolInput { param: p, lo: a.min(b), hi: a.max(b) });
                }
            } else if r.spread.is_some() {
                return Err(invalid("sensitivity.spread", r.spread, "needs `params` to apply to"));
            }
            for (name, &(lo, hi)) in &r.ranges {
                let key = format!("sensitivity.ranges.{name}");
                let p = param(&key, name)?;
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(invalid(key, [lo, hi], "must be [lo, hi] with lo < hi"));
                }
                match inputs.iter_mut().find(|i| i.param == p) {
                    Some(i) => (i.lo, i.hi) = (lo, hi),
                    None => inputs.push(SobolInput { param: p, lo, hi }),
                }
            }
            if inputs.is_empty() {
                return Err(invalid(
                    "sensitivity.params",
                    "missing",
                    "name the inputs: `params` with `spread`, or `ranges = { k_s = [lo, hi] }`",
                ));
            }
            let max = analysis::SobolSequence::MAX_DIMS / 2;
            if inputs.len() > max {
                return Err(invalid("sensitivity.params", inputs.len(), format!("at most {max}")));
            }
            for i in &inputs {
                for v in [i.lo, i.hi] {
                    physical_at(&format!("sensitivity.ranges.{}", i.param), base, i.param, v)?;
                }
            }
            let metrics = match &r.metrics {
                Some(names) if !names.is_empty() => names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| metric(&format!("sensitivity.metrics[{i}]"), n))
                    .collect::<Result<Vec<_>, _>>()?,
                _ => {
                    return Err(invalid(
                        "sensitivity.metrics",
                        "missing",
                        "name the metrics to analyse, e.g. [\"seat_combined_peak\"]",
                    ));
                }
            };
            let samples =
                count("sensitivity.samples", r.samples.unwrap_or(1024), 2, MAX_GRID as i64)?;
            let evaluations = samples.saturating_mul(inputs.len() as u64 + 2);
            if evaluations > MAX_GRID {
                return Err(invalid(
                    "sensitivity.samples",
                    samples,
                    format!(
                        "the design would have {samples} x ({} + 2) evaluations, more than {MAX_GRID}",
                        inputs.len()
                    ),
                ));
            }
            power_of_two_warning("sensitivity.samples", samples, warnings);
            let bootstrap =
                count("sensitivity.bootstrap", r.bootstrap.unwrap_or(200), 0, MAX_BOOTSTRAP)?
                    as usize;
            let confidence = r.confidence.unwrap_or(0.95);
            if !(confidence > 0.0 && confidence < 1.0) {
                return Err(invalid("sensitivity.confidence", confidence, "must be in (0, 1)"));
            }
            let seed = count("sensitivity.seed", r.seed.unwrap_or(1), 0, i64::MAX)?;
            Ok(Sensitivity::Sobol { inputs, metrics, samples, bootstrap, confidence, seed })
        }
        other => Err(invalid("sensitivity.method", other, "must be \"oat\" or \"sobol\"")),
    }
}

fn drum_point(i: usize, d: &RawDrum) -> Result<DrumPoint, ErrorKind> {
    let key = |k: &str| format!("drum[{i}].{k}");
    let freq_hz = positive(&key("frequency"), d.frequency)?;
    let freq_hz = within(&key("frequency"), freq_hz, ranges::DRUM_HZ, "Hz")?;
    let point = drum_amplitude(i, d, freq_hz)?;
    within(&key("amplitude"), point.amplitude, ranges::DRUM_AMPLITUDE_M, "m")?;
    Ok(point)
}

/// Drum point `i` of frequency `freq_hz`, its amplitude as `d` gives it.
fn drum_amplitude(i: usize, d: &RawDrum, freq_hz: f64) -> Result<DrumPoint, ErrorKind> {
    let key = |k: &str| format!("drum[{i}].{k}");
    match (d.amplitude, d.eccentric_moment, d.drum_mass) {
        (Some(a), None, None) => {
            Ok(DrumPoint { freq_hz, amplitude: positive(&key("amplitude"), a)? })
        }
        (None, Some(me), Some(m)) => Ok(DrumPoint::from_eccentric_moment(
            freq_hz,
            positive(&key("eccentric_moment"), me)?,
            positive(&key("drum_mass"), m)?,
        )),
        (None, Some(_), None) => {
            Err(invalid(key("drum_mass"), "missing", "eccentric_moment needs drum_mass (kg)"))
        }
        (None, None, Some(_)) => Err(invalid(
            key("eccentric_moment"),
            "missing",
            "drum_mass needs eccentric_moment (kg m)",
        )),
        (None, None, None) => Err(invalid(
            format!("drum[{i}]"),
            d.frequency,
            "give either `amplitude` (m) or `eccentric_moment` (kg m) with `drum_mass` (kg)",
        )),
        (Some(a), ..) => Err(invalid(
            key("amplitude"),
            a,
            "give either `amplitude` or `eccentric_moment` with `drum_mass`, not both",
        )),
    }
}

/// The number of values of axis `a` as written (`values`' length, `linspace`'s or
/// `logspace`'s `n`), within the bounds [`axis`] holds it to (1 to
/// [`MAX_AXIS_VALUES`]: outside them the axis is refused on its own).
fn written_count(a: &RawAxis) -> u64 {
    let n = match (&a.values, a.linspace, a.logspace) {
        (Some(v), ..) => i64::try_from(v.len()).unwrap_or(i64::MAX),
        (None, Some((.., n)), _) | (None, None, Some((.., n))) => n,
        (None, None, None) => 1,
    };
    n.clamp(1, MAX_AXIS_VALUES) as u64
}

fn spaced(key: &str, (start, stop, n): (f64, f64, i64), log: bool) -> Result<Vec<f64>, ErrorKind> {
    let value = (start, stop, n);
    if n < 1 {
        return Err(invalid(key, value, "n must be >= 1"));
    }
    if n > MAX_AXIS_VALUES {
        return Err(invalid(key, value, format!("n must be <= {MAX_AXIS_VALUES}")));
    }
    if !start.is_finite() || !stop.is_finite() {
        return Err(invalid(key, value, "start and stop must be finite"));
    }
    if log && (start <= 0.0 || stop <= 0.0) {
        return Err(invalid(
            key,
            value,
            "logspace needs start > 0 and stop > 0 (the values, not exponents)",
        ));
    }
    if start > stop {
        return Err(invalid(key, value, "reversed range: start > stop"));
    }
    if n > 1 && (stop - start).abs() <= 0.0 {
        return Err(invalid(key, value, "empty range: start = stop with n > 1"));
    }
    if n == 1 {
        return Ok(vec![start]);
    }
    let n = n as usize;
    let mut v: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            if log { start * (stop / start).powf(t) } else { start + (stop - start) * t }
        })
        .collect();
    v[n - 1] = stop;
    Ok(v)
}

fn axis(i: usize, a: &RawAxis, base: &Params) -> Result<Axis, ErrorKind> {
    let key = |k: &str| format!("axis[{i}].{k}");
    let name = a.name.trim().to_owned();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(invalid(key("name"), &a.name, "must be non-empty, of letters, digits and '_'"));
    }
    if Param::from_name(&name).is_some()
        || RESERVED.contains(&name.as_str())
        || name.starts_with("rank_")
    {
        return Err(invalid(
            key("name"),
            &a.name,
            "clashes with a results column; choose another name",
        ));
    }
    let (values, values_key) = match (&a.values, a.linspace, a.logspace) {
        (Some(v), None, None) => {
            if v.is_empty() {
                return Err(invalid(key("values"), v, "must not be empty"));
            }
            if v.len() as i64 > MAX_AXIS_VALUES {
                return Err(invalid(
                    key("values"),
                    v.len(),
                    format!("an axis has at most {MAX_AXIS_VALUES} values"),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(invalid(key("values"), x, "values must be finite"));
            }
            (v.clone(), key("values"))
        }
        (None, Some(l), None) => (spaced(&key("linspace"), l, false)?, key("linspace")),
        (None, None, Some(l)) => (spaced(&key("logspace"), l, true)?, key("logspace")),
        _ => {
            return Err(invalid(
                key("values"),
                &a.name,
                "give exactly one of `values`, `linspace = [start, stop, n]`, `logspace = [start, stop, n]`",
            ));
        }
    };
    let effect = effect(&format!("axis[{i}]"), &a.name, a.scale.as_ref(), a.set.as_ref(), base)?;
    let log = a.logspace.is_some();
    let axis = Axis { name, values, effect, log };
    // Every value must keep the roller physical on its own (the other axes at
    // their baseline); what a combination of axes does is checked per configuration.
    for &v in &axis.values {
        roller_at(&values_key, &axis, base, v)?;
    }
    Ok(axis)
}

/// What `scale` or `set` of the axis or variable at `at` (`axis[0]`, named `name`)
/// does to the parameters.
fn effect(
    at: &str,
    name: &str,
    scale: Option<&std::collections::BTreeMap<String, f64>>,
    set: Option<&OneOrMany>,
    base: &Params,
) -> Result<Effect, ErrorKind> {
    let key = |k: &str| format!("{at}.{k}");
    Ok(match (scale, set) {
        (Some(terms), None) => {
            if terms.is_empty() {
                return Err(invalid(key("scale"), "{}", "names no parameter"));
            }
            let mut out = Vec::new();
            for (p, &e) in terms {
                let k = format!("{at}.scale.{p}");
                if !e.is_finite() {
                    return Err(invalid(k, e, "exponent must be finite"));
                }
                let q = param(&k, p)?;
                if base.get(q).to_bits() == 0.0f64.to_bits() {
                    return Err(invalid(
                        k,
                        e,
                        format!(
                            "scales `{q}`, whose baseline value is 0, so every value would be 0: use `set = \"{q}\"` with the values themselves"
                        ),
                    ));
                }
                out.push((q, e));
            }
            Effect::Scale(out)
        }
        (None, Some(OneOrMany::One(p))) => Effect::Set(vec![param(&key("set"), p)?]),
        (None, Some(OneOrMany::Many(names))) => {
            if names.is_empty() {
                return Err(invalid(key("set"), "[]", "names no parameter"));
            }
            Effect::Set(params_list(&key("set"), names)?)
        }
        _ => {
            return Err(invalid(
                key("scale"),
                name,
                "give exactly one of `scale = { param = exponent, ... }` or `set = \"param\"`",
            ));
        }
    })
}

/// The roller with `axis` at `v` (the rest at the baseline) must be physical and a
/// roller's; else `key = v` is refused.
fn roller_at(key: &str, axis: &Axis, base: &Params, v: f64) -> Result<(), ErrorKind> {
    let mut p = *base;
    axis.apply(&mut p, v);
    if let Err(e) = p.validate() {
        return Err(invalid(key, v, format!("makes the roller non-physical at this value: {e}")));
    }
    if let Some((q, x)) = p.implausible() {
        return Err(invalid(key, v, format!("makes {q} = {x}, which {}", outside(q))));
    }
    Ok(())
}

/// The most local searches an `[optimize]` runs from the design's configurations.
pub const MAX_STARTS: i64 = 64;

/// The most evaluations of one local search.
pub const MAX_EVALUATIONS: i64 = 1_000_000;

/// `[optimize]`: the objective among the study's numeric result columns, the
/// variables (the axes, or its own), the front's bound columns and values.
pub(crate) fn optimize(raw: &RawOptimize, study: &Study) -> Result<Optimize, ErrorKind> {
    let objective = result_column("optimize.objective", &raw.objective, study)?;
    let order = match raw.order.as_deref() {
        None | Some("asc") => Order::Asc,
        Some("desc") => Order::Desc,
        Some(other) => {
            return Err(invalid("optimize.order", other, "must be \"asc\" or \"desc\""));
        }
    };
    let starts = count("optimize.starts", raw.starts.unwrap_or(8), 1, MAX_STARTS)? as usize;
    let max_evaluations = count(
        "optimize.max_evaluations",
        raw.max_evaluations.unwrap_or(4000),
        10,
        MAX_EVALUATIONS,
    )? as usize;
    let tolerance = raw.tolerance.unwrap_or(1e-6);
    if !(tolerance > 0.0 && tolerance <= 0.1) {
        return Err(invalid("optimize.tolerance", tolerance, "must be in (0, 0.1]"));
    }
    let from_axes = raw.variable.is_empty();
    let variables: Vec<Axis> = if from_axes {
        let varied: Vec<Axis> =
            study.axes.iter().filter(|a| a.range().0 < a.range().1).cloned().collect();
        if varied.is_empty() {
            return Err(invalid(
                "optimize",
                "no variable",
                "has nothing to vary: give the study axes of two or more values, or [[optimize.variable]]s",
            ));
        }
        varied
    } else {
        let mut out: Vec<Axis> = Vec::new();
        for (i, v) in raw.variable.iter().enumerate() {
            let at = format!("optimize.variable[{i}]");
            let name = v.name.trim().to_owned();
            let columns = crate::columns::numeric_columns(study);
            let is_axis = study.axes.iter().any(|a| a.name == name);
            if name.is_empty()
                || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                || (!is_axis && columns.contains(&name))
                || RESERVED.contains(&name.as_str())
                || ["eval_id", "start", "iteration"].contains(&name.as_str())
            {
                return Err(invalid(
                    format!("{at}.name"),
                    &v.name,
                    "must be of letters, digits and '_', and no other result column (an axis's name is one: it starts at the axis's value)",
                ));
            }
            if out.iter().any(|o| o.name == name) {
                return Err(invalid(format!("{at}.name"), &v.name, "names two variables"));
            }
            let (lo, hi) = match v.range.as_slice() {
                &[lo, hi] if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
                other => {
                    return Err(invalid(
                        format!("{at}.range"),
                        other,
                        "must be [lo, hi] with lo < hi, both finite",
                    ));
                }
            };
            let log = v.log.unwrap_or(false);
            if log && lo <= 0.0 {
                return Err(invalid(
                    format!("{at}.range"),
                    [lo, hi],
                    "a log variable needs lo > 0",
                ));
            }
            let effect = effect(&at, &v.name, v.scale.as_ref(), v.set.as_ref(), &study.base)?;
            let axis = Axis { name, values: vec![lo, hi], effect, log };
            for x in [lo, hi] {
                roller_at(&format!("{at}.range"), &axis, &study.base, x)?;
            }
            out.push(axis);
        }
        out
    };
    // A bound on an axis the variables leave alone has no value in a search.
    if !from_axes
        && let Some(b) = study.constraints.iter().find(|b| {
            study.axes.iter().any(|a| a.name == b.column)
                && !variables.iter().any(|v| v.name == b.column)
        })
    {
        return Err(invalid(
            format!("constraints.{}", b.column),
            &b.column,
            "bounds an axis that no [[optimize.variable]] is: the searches apply their variables to the baseline alone",
        ));
    }
    // No parameter set by two variables (the second would undo the first).
    let mut owner: Vec<(Param, String)> = Vec::new();
    for (i, v) in variables.iter().enumerate() {
        let params: Vec<Param> = match &v.effect {
            Effect::Scale(t) => t.iter().map(|(p, _)| *p).collect(),
            Effect::Set(ps) => ps.clone(),
        };
        for p in params {
            if let Some((_, other)) = owner.iter().find(|(q, _)| *q == p) {
                let key = if from_axes {
                    format!("axis[{i}]")
                } else {
                    format!("optimize.variable[{i}]")
                };
                return Err(invalid(
                    key,
                    &v.name,
                    format!(
                        "sets {p}, which variable `{other}` sets too: give each parameter one variable"
                    ),
                ));
            }
            owner.push((p, v.name.clone()));
        }
    }
    let front = match &raw.front {
        None => None,
        Some(f) => {
            let names: Vec<String> = match &f.bound {
                OneOrMany::One(c) => vec![c.clone()],
                OneOrMany::Many(cs) => cs.clone(),
            };
            if names.is_empty() {
                return Err(invalid("optimize.front.bound", "[]", "names no column"));
            }
            let mut columns = Vec::new();
            for (i, c) in names.iter().enumerate() {
                let c = result_column(&format!("optimize.front.bound[{i}]"), c, study)?;
                if columns.contains(&c) {
                    return Err(invalid(format!("optimize.front.bound[{i}]"), &c, "named twice"));
                }
                columns.push(c);
            }
            // A column the study bounds from below keeps that side.
            let side = if study
                .constraints
                .iter()
                .any(|b| columns.contains(&b.column) && b.side == Side::Min)
            {
                Side::Min
            } else {
                Side::Max
            };
            let mut values: Vec<f64> = Vec::new();
            for (i, v) in f.values.iter().enumerate() {
                let key = format!("optimize.front.values[{i}]");
                let x = v
                    .as_float()
                    .or_else(|| v.as_integer().map(|n| n as f64))
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| invalid(&key, Written(v), "must be a number"))?;
                if values.last().is_some_and(|&last| x <= last) {
                    return Err(invalid(key, x, "the front's values must increase"));
                }
                values.push(x);
            }
            if values.is_empty() {
                return Err(invalid("optimize.front.values", "[]", "names no value"));
            }
            Some(FrontSpec { columns, side, values })
        }
    };
    Ok(Optimize {
        objective,
        order,
        starts,
        max_evaluations,
        tolerance,
        variables,
        from_axes,
        front,
    })
}

/// `name`, if it is a numeric result column of `study` that a configuration's
/// evaluation gives (a metric column or a mode's `mode{k}_hz` / `mode{k}_zeta`); a
/// metric of drum tags named without one is refused with the columns it has.
fn result_column(key: &str, name: &str, study: &Study) -> Result<String, ErrorKind> {
    let metrics = crate::columns::metric_columns(study);
    let modes: Vec<String> = (1..=crate::columns::MODE_COLUMNS)
        .flat_map(|k| {
            let [hz, zeta, _] = crate::columns::mode_columns(k);
            [hz, zeta]
        })
        .collect();
    if metrics.iter().any(|c| c.name == name) || modes.iter().any(|c| c == name) {
        return Ok(name.to_owned());
    }
    if let Ok(m) = study.metric_named(key, name)
        && m.per_drum()
    {
        let tagged: Vec<String> =
            (0..study.drum_tags.len()).map(|d| crate::columns::column_name(study, m, d)).collect();
        return Err(invalid(
            key,
            name,
            format!("depends on the drum point: name one of its columns, {}", tagged.join(", ")),
        ));
    }
    if !crate::columns::numeric_columns(study).iter().any(|c| c == name) {
        // Suggested from the columns an evaluation gives, not the design's.
        let results: Vec<String> = metrics.into_iter().map(|c| c.name).chain(modes).collect();
        return Err(invalid(key, name, unknown_column(name, &results)));
    }
    Err(invalid(key, name, "is a column of the design, not of an evaluation's results"))
}
