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

#[cfg(test)]
mod tests {
    use super::{drum_tag, excitation};
    use crate::raw::{RawDrum, RawOperation};

    fn drum(frequency: f64, amplitude: Option<f64>, moment: Option<(f64, f64)>) -> RawDrum {
        RawDrum {
            frequency,
            amplitude,
            eccentric_moment: moment.map(|m| m.0),
            drum_mass: moment.map(|m| m.1),
        }
    }

    fn operation(name: &str, speed_kmh: f64, road: &str, hours: f64) -> RawOperation {
        RawOperation {
            name: name.to_owned(),
            speed_kmh,
            road: Some(road.to_owned()),
            gd0: None,
            waviness: None,
            direction: None,
            drum: None,
            hours,
        }
    }

    #[test]
    fn a_drum_point_is_tagged_by_its_frequency_in_hz() {
        assert_eq!(drum_tag(28.0), "28hz");
        assert_eq!(drum_tag(27.5), "27.5hz");
        let (_, tags, _) =
            excitation(None, &[drum(28.0, Some(1e-3), None), drum(35.0, Some(1e-3), None)], &[])
                .unwrap();
        assert_eq!(tags, ["28hz", "35hz"]);
        // 28 and 28.0 are one frequency, one tag.
        let e =
            excitation(None, &[drum(28.0, Some(1e-3), None), drum(28.0, Some(2e-3), None)], &[])
                .unwrap_err()
                .to_string();
        assert_eq!(e, "`drum[1].frequency` = 28.0: duplicate drum frequency");
    }

    #[test]
    fn an_eccentric_moment_over_the_drum_mass_is_the_amplitude() {
        // 2 kg m over 1000 kg: 2 mm.
        let (x, ..) = excitation(None, &[drum(30.0, None, Some((2.0, 1000.0)))], &[]).unwrap();
        assert!((x.drums[0].amplitude - 2e-3).abs() < 1e-15);
        // 1 kg m over 1 kg: 1 m, above the 0.1 m a drum point may have.
        let e =
            excitation(None, &[drum(30.0, None, Some((1.0, 1.0)))], &[]).unwrap_err().to_string();
        assert_eq!(e, "`drum[0].amplitude` = 1.0: must be from 1e-6 to 0.1 m");
    }

    #[test]
    fn an_operation_s_speed_is_in_m_per_s_and_its_road_class_is_iso_8608_s() {
        let d = [drum(28.0, Some(1e-3), None)];
        let (x, _, names) = excitation(None, &d, &[operation("travel", 36.0, "C", 2.0)]).unwrap();
        assert_eq!(names, ["travel"]);
        let op = &x.operations[0];
        // 36 km/h = 10 m/s; class C: G_d(n0) = 256e-6 m^3 (A 16e-6, each class 4 times).
        assert!((op.speed - 10.0).abs() < 1e-12);
        assert!((op.gd0 - 256e-6).abs() < 1e-18);
        assert!((op.hours - 2.0).abs() < 1e-15);
    }

    #[test]
    fn a_day_holds_24_hours_of_operations_and_no_more() {
        let d = [drum(28.0, Some(1e-3), None)];
        let day = [operation("a", 5.0, "B", 12.0), operation("b", 5.0, "B", 12.0)];
        assert!(excitation(None, &d, &day).is_ok());
        let over = [operation("a", 5.0, "B", 12.5), operation("b", 5.0, "B", 12.0)];
        let e = excitation(None, &d, &over).unwrap_err().to_string();
        assert_eq!(
            e,
            "`operation.hours` = 24.5: the operations' hours add up to more than the 24 of a day"
        );
        let twice = [operation("a", 5.0, "B", 1.0), operation("a", 5.0, "B", 1.0)];
        let e = excitation(None, &d, &twice).unwrap_err().to_string();
        assert_eq!(e, "`operation[1].name` = \"a\": two operations of one name");
    }
}
