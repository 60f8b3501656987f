//! `[road]`, `[[drum]]` and `[[operation]]`: the excitation, the drum points' tags and
//! the operations' names (which name result columns).

use solver_core::exposure::{Direction, Operation, RoadClass};
use solver_core::peaks::Band;
use solver_core::{DrumPoint, Excitation};

use super::values::{invalid, positive, ranges, within};
use crate::ErrorKind;
use crate::raw::{RawDrum, RawOperation, RawRoad};

/// The most `[[drum]]` operating points (a roller has two or three): each gives a
/// column per metric that depends on it.
const MAX_DRUMS: usize = 100;

/// The most `[[operation]]`s of a day: each gives columns of its own.
const MAX_OPERATIONS: usize = 100;

/// The tag of a drum point in result columns: its frequency in Hz, `28hz`, `27.5hz`.
pub fn drum_tag(freq_hz: f64) -> String {
    format!("{freq_hz}hz")
}

/// The excitation of `[road]`, `[[drum]]` and `[[operation]]`, with the drum points'
/// tags and the operations' names (parallel to its drums and operations).
pub(super) fn excitation(
    road: Option<&RawRoad>,
    raw_drums: &[RawDrum],
    raw_operations: &[RawOperation],
) -> Result<(Excitation, Vec<String>, Vec<String>), ErrorKind> {
    let (road_amplitude, band) = match road {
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

    if raw_drums.len() > MAX_DRUMS {
        return Err(invalid(
            "drum",
            raw_drums.len(),
            format!(
                "at most {MAX_DRUMS} [[drum]] operating points (each gives a column per metric that depends on it)"
            ),
        ));
    }
    if raw_operations.len() > MAX_OPERATIONS {
        return Err(invalid(
            "operation",
            raw_operations.len(),
            format!("at most {MAX_OPERATIONS} [[operation]]s (each gives columns of its own)"),
        ));
    }
    if raw_drums.is_empty() {
        return Err(invalid(
            "drum",
            Vec::<f64>::new(),
            "at least one [[drum]] operating point is required (frequency and amplitude)",
        ));
    }
    let mut drums = Vec::new();
    let mut drum_tags = Vec::new();
    for (i, d) in raw_drums.iter().enumerate() {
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
    for (i, o) in raw_operations.iter().enumerate() {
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
    let excitation = Excitation { road_amplitude, band, drums, operations };
    Ok((excitation, drum_tags, operation_names))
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

/// Drum point `i`: its frequency and amplitude, each within its range.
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
