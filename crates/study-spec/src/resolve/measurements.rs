//! `[[measurement]]` and `[calibrate]` (docs/model.md section 15): each
//! measurement's kind and what that kind needs, its operation among the study's,
//! its channels, band and weight; the calibrated parameters and their ranges.
//! The measured files are read later ([`crate::measurement::read`]).

use solver_core::predicted::{Channel, Reference};
use solver_core::{Dof, Input};

use super::values::{count, invalid, param, positive};
use crate::ErrorKind;
use crate::measurement::{Calibrate, Calibrated, Kind, Measurement};
use crate::raw::{RawCalibrate, RawMeasurement};

/// The band a measurement is compared over unless it says, Hz.
pub const DEFAULT_BAND: (f64, f64) = (0.5, 80.0);

/// A record's Welch resolution unless it says, Hz.
pub const DEFAULT_RESOLUTION: f64 = 0.05;

/// The study's measurements, in order; `operations` are the study's operations'
/// names.
pub(super) fn measurements(
    raw: &[RawMeasurement],
    operations: &[String],
) -> Result<Vec<Measurement>, ErrorKind> {
    let mut out: Vec<Measurement> = Vec::new();
    for (i, r) in raw.iter().enumerate() {
        let key = |k: &str| format!("measurement[{i}].{k}");
        let name = r.name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || "-_".contains(c)) {
            return Err(invalid(
                key("name"),
                &r.name,
                "must be non-empty, of letters, digits, '-' and '_'",
            ));
        }
        if out.iter().any(|m| m.name == name) {
            return Err(invalid(
                key("name"),
                &r.name,
                "names another measurement too: each needs a name of its own",
            ));
        }
        if r.file.trim().is_empty() {
            return Err(invalid(
                key("file"),
                &r.file,
                "must name the measured file (relative to the study file)",
            ));
        }
        let operation = |kind: &str| -> Result<usize, ErrorKind> {
            let Some(op) = &r.operation else {
                return Err(invalid(
                    key("operation"),
                    "(missing)",
                    format!("a {kind} needs the [[operation]] it was taken in"),
                ));
            };
            operations.iter().position(|o| o == op).ok_or_else(|| {
                let reason = if operations.is_empty() {
                    "the study has no [[operation]]: add the operation the measurement was taken in"
                        .to_owned()
                } else {
                    format!(
                        "the study has no such operation; its operations are {}",
                        operations.join(", ")
                    )
                };
                invalid(key("operation"), op, reason)
            })
        };
        let channels = || -> Result<Option<Vec<Channel>>, ErrorKind> {
            let Some(names) = &r.channels else { return Ok(None) };
            let mut cs = Vec::new();
            for n in names {
                let c = Channel::from_name(n).ok_or_else(|| {
                    let all: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
                    invalid(
                        key("channels"),
                        n,
                        format!("is no channel; channels are {}", all.join(", ")),
                    )
                })?;
                if cs.contains(&c) {
                    return Err(invalid(key("channels"), n, "is listed twice"));
                }
                cs.push(c);
            }
            if cs.is_empty() {
                return Err(invalid(
                    key("channels"),
                    names,
                    "lists no channel (leave it out for every channel of the file)",
                ));
            }
            Ok(Some(cs))
        };
        let only = |field: &str, present: bool, kinds: &str| -> Result<(), ErrorKind> {
            if present {
                Err(invalid(key(field), &r.kind, format!("`{field}` is for {kinds} only")))
            } else {
                Ok(())
            }
        };
        let kind = match r.kind.as_str() {
            "record" => Kind::Record {
                operation: operation("record")?,
                channels: channels()?,
                resolution: positive(
                    &key("resolution"),
                    r.resolution.unwrap_or(DEFAULT_RESOLUTION),
                )?,
            },
            "spectrum" => {
                only("resolution", r.resolution.is_some(), "a record")?;
                Kind::Spectrum { operation: operation("spectrum")?, channels: channels()? }
            }
            "transmissibility" => {
                only("operation", r.operation.is_some(), "a record or spectrum")?;
                only("channels", r.channels.is_some(), "a record or spectrum")?;
                only("resolution", r.resolution.is_some(), "a record")?;
                let input = match r.input.as_deref() {
                    Some("drum") => Input::Drum,
                    Some("road") => Input::Road,
                    other => {
                        return Err(invalid(
                            key("input"),
                            other.unwrap_or("(missing)"),
                            "must be \"drum\" or \"road\"",
                        ));
                    }
                };
                let coordinate = |field: &str,
                                  v: Option<&str>,
                                  or_input: bool|
                 -> Result<Reference, ErrorKind> {
                    let names: Vec<&str> = Dof::ALL.iter().map(|d| d.name()).collect();
                    match v {
                        Some("input") if or_input => Ok(Reference::Input),
                        Some(v) => Dof::ALL
                            .into_iter()
                            .find(|d| d.name() == v)
                            .map(Reference::Dof)
                            .ok_or_else(|| {
                                let also = if or_input { ", or \"input\"" } else { "" };
                                invalid(
                                    key(field),
                                    v,
                                    format!(
                                        "is no coordinate; coordinates are {}{also}",
                                        names.join(", ")
                                    ),
                                )
                            }),
                        None => Err(invalid(
                            key(field),
                            "(missing)",
                            format!("a transmissibility needs its {field} coordinate"),
                        )),
                    }
                };
                let Reference::Dof(output) = coordinate("output", r.output.as_deref(), false)?
                else {
                    unreachable!("an output is a coordinate")
                };
                let reference = coordinate("reference", r.reference.as_deref(), true)?;
                if reference == Reference::Dof(output) {
                    return Err(invalid(
                        key("reference"),
                        output.name(),
                        "is the output itself: its transmissibility is 1",
                    ));
                }
                Kind::Transmissibility { input, output, reference }
            }
            "modes" => {
                only("operation", r.operation.is_some(), "a record or spectrum")?;
                only("channels", r.channels.is_some(), "a record or spectrum")?;
                only("resolution", r.resolution.is_some(), "a record")?;
                Kind::Modes
            }
            other => {
                return Err(invalid(
                    key("kind"),
                    other,
                    "must be \"record\", \"spectrum\", \"transmissibility\" or \"modes\"",
                ));
            }
        };
        if !matches!(kind, Kind::Transmissibility { .. }) {
            for (field, v) in
                [("input", &r.input), ("output", &r.output), ("reference", &r.reference)]
            {
                only(field, v.is_some(), "a transmissibility")?;
            }
        }
        let band = r.band.unwrap_or(DEFAULT_BAND);
        if !(band.0 > 0.0 && band.1 > band.0 && band.1.is_finite()) {
            return Err(invalid(key("band"), band, "must be [lo, hi] Hz with 0 < lo < hi"));
        }
        let weight = positive(&key("weight"), r.weight.unwrap_or(1.0))?;
        out.push(Measurement {
            name: name.to_owned(),
            file: r.file.trim().into(),
            kind,
            band,
            weight,
        });
    }
    Ok(out)
}

/// `[calibrate]`, which needs measurements to fit; no parameter of it an axis of
/// `axes` sets (the axis would override the fit).
pub(super) fn calibrate(
    raw: &RawCalibrate,
    measurements: &[Measurement],
    axes: &[crate::Axis],
) -> Result<Calibrate, ErrorKind> {
    if measurements.is_empty() {
        return Err(invalid(
            "calibrate",
            "[calibrate]",
            "fits parameters to measurements, and the study has no [[measurement]]",
        ));
    }
    let starts = count("calibrate.starts", raw.starts.unwrap_or(8), 1, 1000)? as usize;
    let seed = count("calibrate.seed", raw.seed.unwrap_or(1), 0, i64::MAX)?;
    let max_evaluations =
        count("calibrate.max_evaluations", raw.max_evaluations.unwrap_or(2000), 10, 1_000_000)?
            as usize;
    if raw.parameter.is_empty() {
        return Err(invalid(
            "calibrate.parameter",
            "[]",
            "lists no parameter to fit: add [[calibrate.parameter]] with a name and a range",
        ));
    }
    let mut parameters: Vec<Calibrated> = Vec::new();
    for (i, p) in raw.parameter.iter().enumerate() {
        let key = |k: &str| format!("calibrate.parameter[{i}].{k}");
        let q = param(&key("name"), &p.name)?;
        if parameters.iter().any(|c| c.param == q) {
            return Err(invalid(key("name"), &p.name, "is fitted twice"));
        }
        let (lo, hi) = p.range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid(key("range"), p.range, "must be [lo, hi] with lo < hi"));
        }
        if !(q.kind().admits(lo) && q.kind().admits(hi)) {
            return Err(invalid(
                key("range"),
                p.range,
                format!("is outside what {} can be: {}", q.name(), q.kind().range_words()),
            ));
        }
        let set_by =
            |a: &&crate::Axis| matches!(&a.effect, crate::Effect::Set(ps) if ps.contains(&q));
        if let Some(a) = axes.iter().find(set_by) {
            return Err(invalid(
                key("name"),
                &p.name,
                format!(
                    "axis `{}` sets {}, which would override the fit (an axis that scales it acts on the fitted value)",
                    a.name,
                    q.name()
                ),
            ));
        }
        let log = p.log.unwrap_or(lo > 0.0);
        if log && lo <= 0.0 {
            return Err(invalid(
                key("range"),
                p.range,
                "is varied in ln, so lo must be > 0 (or log = false)",
            ));
        }
        parameters.push(Calibrated { param: q, lo, hi, log });
    }
    Ok(Calibrate { starts, seed, max_evaluations, parameters })
}
