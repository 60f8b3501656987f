//! Measurements of the user's roller (docs/model.md section 15): what a study's
//! `[[measurement]]` and `[calibrate]` say, validated, and the measured files they
//! name, read into numbers ([`read`]) with every refusal naming the file, the row
//! and the column.
//!
//! The study holds the measurements' paths; their files are read by the caller
//! (`cabsweep run` and `validate`, relative to the study file), so that a study
//! read back from a results folder needs none of them.

use std::path::{Path, PathBuf};

use solver_core::predicted::{Channel, Reference};
use solver_core::{Dof, Input, Param};

/// One `[[measurement]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// Its name (letters, digits, `-`, `_`).
    pub name: String,
    /// Its file, as written (relative to the study file).
    pub file: PathBuf,
    /// What it measured.
    pub kind: Kind,
    /// The band compared, Hz, ends included.
    pub band: (f64, f64),
    /// Its weight `w_m` in the fit.
    pub weight: f64,
}

/// What a measurement measured, with what only that kind has.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A time record of accelerations during an operation.
    Record {
        /// The operation it was taken in (index into the study's operations).
        operation: usize,
        /// The channels compared (`None`: every channel column of the file).
        channels: Option<Vec<Channel>>,
        /// The Welch resolution, Hz.
        resolution: f64,
    },
    /// One-sided acceleration PSDs during an operation.
    Spectrum {
        /// The operation it was taken in.
        operation: usize,
        /// The channels compared (`None`: every channel column of the file).
        channels: Option<Vec<Channel>>,
    },
    /// The magnitude of one coordinate over another under one input.
    Transmissibility {
        /// The input.
        input: Input,
        /// The coordinate measured.
        output: Dof,
        /// What it is relative to.
        reference: Reference,
    },
    /// Natural frequencies (and damping ratios) of a modal test.
    Modes,
}

impl Kind {
    /// Its name in the study file.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Record { .. } => "record",
            Kind::Spectrum { .. } => "spectrum",
            Kind::Transmissibility { .. } => "transmissibility",
            Kind::Modes => "modes",
        }
    }

    /// The operation a record or spectrum was taken in.
    pub fn operation(&self) -> Option<usize> {
        match self {
            Kind::Record { operation, .. } | Kind::Spectrum { operation, .. } => Some(*operation),
            _ => None,
        }
    }
}

/// `[calibrate]`: the parameters fitted to the measurements (section 15.3).
#[derive(Clone, Debug, PartialEq)]
pub struct Calibrate {
    /// Starts of the fit: the baseline and a keyed Latin hypercube of the box.
    pub starts: usize,
    /// The seed of the hypercube.
    pub seed: u64,
    /// Evaluations of the residuals at most per start.
    pub max_evaluations: usize,
    /// The parameters fitted.
    pub parameters: Vec<Calibrated>,
}

/// One `[[calibrate.parameter]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibrated {
    /// The parameter.
    pub param: Param,
    /// Its range.
    pub lo: f64,
    /// Its range's top.
    pub hi: f64,
    /// Varied as `u = ln theta` (else `u = theta`).
    pub log: bool,
}

impl Calibrated {
    /// `u` of `theta`.
    pub fn u(&self, theta: f64) -> f64 {
        if self.log { theta.ln() } else { theta }
    }

    /// `theta` of `u`.
    pub fn theta(&self, u: f64) -> f64 {
        if self.log { u.exp() } else { u }
    }
}

/// A measured file, read.
#[derive(Clone, Debug, PartialEq)]
pub enum Data {
    /// A record: its sampling rate and channels.
    Record {
        /// `1 / dt`, Hz.
        fs: f64,
        /// The channels compared, each with its samples.
        channels: Vec<(Channel, Vec<f64>)>,
    },
    /// Spectra: their frequencies and channels' PSDs.
    Spectrum {
        /// Hz, increasing.
        f: Vec<f64>,
        /// The channels compared, each with its PSD, (m/s^2)^2/Hz or (rad/s^2)^2/Hz.
        channels: Vec<(Channel, Vec<f64>)>,
    },
    /// A transmissibility.
    Transmissibility {
        /// Hz, increasing.
        f: Vec<f64>,
        /// Its magnitude.
        magnitude: Vec<f64>,
    },
    /// Modes.
    Modes(Vec<MeasuredMode>),
}

/// One row of a modes file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredMode {
    /// The coordinate of largest `M_ii |v_i|^2` in its shape.
    pub dominant: Dof,
    /// Hz.
    pub natural_hz: f64,
    /// Its damping ratio, if measured.
    pub zeta: Option<f64>,
}

/// The largest acceleration a record may hold, m/s^2 (or rad/s^2): a larger one is
/// of other units (mm/s^2, g's in thousandths) or a broken sensor.
pub const MAX_ACCELERATION: f64 = 1e3;

/// How far a record's steps may stray from their median, relative: the rounding
/// of a `t` written to finite digits passes, a gap or a repeated sample does not.
pub const UNIFORM_WITHIN: f64 = 1e-2;

/// The most rows a measured file may have (a day at 10 kHz: 8.6e8 is not one).
pub const MAX_ROWS: usize = 50_000_000;

/// A measured file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{}{}{}: {reason}", file.display(), row.map(|r| format!(", row {r}")).unwrap_or_default(), column.as_ref().map(|c| format!(", column `{c}`")).unwrap_or_default())]
pub struct FileError {
    /// The file, as found from the study's folder.
    pub file: PathBuf,
    /// The row of the file (1 is the header), if one is at fault.
    pub row: Option<usize>,
    /// The column, if one is at fault.
    pub column: Option<String>,
    /// What is wrong.
    pub reason: String,
}

/// The file of measurement `m` of a study in folder `dir`, read and checked.
pub fn read(dir: &Path, m: &Measurement) -> Result<Data, FileError> {
    let path = dir.join(&m.file);
    let fail = |row: Option<usize>, column: Option<&str>, reason: String| FileError {
        file: path.clone(),
        row,
        column: column.map(str::to_owned),
        reason,
    };
    let table = Table::read(&path).map_err(|(row, reason)| fail(row, None, reason))?;
    let need = |name: &str| -> Result<usize, FileError> {
        table.index(name).ok_or_else(|| {
            let had = table.header.join(", ");
            fail(Some(1), Some(name), format!("no such column (the header has: {had})"))
        })
    };
    let numbers = |j: usize| -> Result<Vec<f64>, FileError> {
        table.numbers(j).map_err(|(row, reason)| fail(Some(row), Some(&table.header[j]), reason))
    };
    // The channel columns besides the column `index` (`t`, `f`); with `channels`
    // given, other columns are ignored, else each must be a channel.
    let channels =
        |wanted: &Option<Vec<Channel>>, index: &str| -> Result<Vec<(Channel, usize)>, FileError> {
            let mut out = Vec::new();
            for (j, name) in table.header.iter().enumerate().filter(|(_, h)| *h != index) {
                match Channel::from_name(name) {
                    Some(c) => out.push((c, j)),
                    None if wanted.is_some() => {}
                    None => {
                        return Err(fail(
                            Some(1),
                            Some(name),
                            format!("an unknown channel; channels are {}", channel_names()),
                        ));
                    }
                }
            }
            match wanted {
                None if out.is_empty() => {
                    Err(fail(Some(1), None, format!("no channel column ({})", channel_names())))
                }
                None => Ok(out),
                Some(w) => w
                    .iter()
                    .map(|c| {
                        out.iter().find(|(d, _)| d == c).copied().ok_or_else(|| {
                            fail(
                                Some(1),
                                Some(c.name()),
                                format!(
                                    "no such column, which `channels` of measurement {:?} names",
                                    m.name
                                ),
                            )
                        })
                    })
                    .collect(),
            }
        };
    match &m.kind {
        Kind::Record { channels: wanted, resolution, .. } => {
            let t = numbers(need("t")?)?;
            let columns = channels(wanted, "t")?;
            if t.len() < 2 {
                return Err(fail(None, Some("t"), "a record needs at least two rows".into()));
            }
            // The median step: one gap does not move it.
            let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            steps.sort_by(f64::total_cmp);
            let dt = steps[steps.len() / 2];
            if dt <= 0.0 {
                return Err(fail(Some(table.line(1)), Some("t"), "must increase".into()));
            }
            for (i, w) in t.windows(2).enumerate() {
                if ((w[1] - w[0]) / dt - 1.0).abs() > UNIFORM_WITHIN {
                    let reason = format!(
                        "t is not uniform: a step of {:e} s where the record's is {dt:e} s (a gap or a repeated sample; resample the record)",
                        w[1] - w[0]
                    );
                    return Err(fail(Some(table.line(i + 1)), Some("t"), reason));
                }
            }
            // The rate from the whole span: the steps' rounding averages out.
            let fs = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
            if fs <= solver_core::measured::MIN_SAMPLING_HZ {
                let reason = format!(
                    "samples at {fs} Hz; a record must be sampled above {} Hz, twice the band's top of 80 Hz",
                    solver_core::measured::MIN_SAMPLING_HZ
                );
                return Err(fail(None, Some("t"), reason));
            }
            let l = solver_core::measured::segment_length(fs, *resolution).unwrap_or(usize::MAX);
            if t.len() < l {
                let reason = format!(
                    "{} samples are shorter than one Welch segment of {l} ({} s at {resolution} Hz resolution)",
                    t.len(),
                    l as f64 / fs
                );
                return Err(fail(None, None, reason));
            }
            let mut out = Vec::new();
            for (c, j) in columns {
                let x = numbers(j)?;
                if let Some(i) = x.iter().position(|v| v.abs() > MAX_ACCELERATION) {
                    let reason = format!(
                        "{} is above {MAX_ACCELERATION} in magnitude: not m/s^2 (or rad/s^2)?",
                        x[i]
                    );
                    return Err(fail(Some(table.line(i)), Some(c.name()), reason));
                }
                out.push((c, x));
            }
            Ok(Data::Record { fs, channels: out })
        }
        Kind::Spectrum { channels: wanted, .. } => {
            let f = increasing(&numbers(need("f")?)?)
                .map_err(|(i, r)| fail(Some(table.line(i)), Some("f"), r))?;
            let mut out = Vec::new();
            for (c, j) in channels(wanted, "f")? {
                let s = numbers(j)?;
                if let Some(i) = s.iter().position(|v| *v < 0.0) {
                    return Err(fail(
                        Some(table.line(i)),
                        Some(c.name()),
                        format!("a PSD of {} is negative", s[i]),
                    ));
                }
                out.push((c, s));
            }
            Ok(Data::Spectrum { f, channels: out })
        }
        Kind::Transmissibility { .. } => {
            let f = increasing(&numbers(need("f")?)?)
                .map_err(|(i, r)| fail(Some(table.line(i)), Some("f"), r))?;
            let magnitude = numbers(need("magnitude")?)?;
            if let Some(i) = magnitude.iter().position(|v| *v < 0.0) {
                return Err(fail(
                    Some(table.line(i)),
                    Some("magnitude"),
                    format!("a magnitude of {} is negative", magnitude[i]),
                ));
            }
            Ok(Data::Transmissibility { f, magnitude })
        }
        Kind::Modes => {
            let dom = need("dominant")?;
            let hz = numbers(need("natural_hz")?)?;
            let zeta = table.index("zeta").map(numbers).transpose()?;
            let mut modes = Vec::new();
            for (i, &natural_hz) in hz.iter().enumerate() {
                let name = table.rows[i][dom].trim();
                let dominant =
                    Dof::ALL.into_iter().find(|d| d.name() == name).ok_or_else(|| {
                        let names: Vec<&str> = Dof::ALL.iter().map(|d| d.name()).collect();
                        fail(
                            Some(table.line(i)),
                            Some("dominant"),
                            format!(
                                "{name:?} is no coordinate; coordinates are {}",
                                names.join(", ")
                            ),
                        )
                    })?;
                if natural_hz <= 0.0 {
                    return Err(fail(
                        Some(table.line(i)),
                        Some("natural_hz"),
                        "must be > 0".into(),
                    ));
                }
                let zeta = zeta.as_ref().map(|z| z[i]);
                if let Some(z) = zeta.filter(|z| !(*z > 0.0 && *z < 1.0)) {
                    return Err(fail(
                        Some(table.line(i)),
                        Some("zeta"),
                        format!("{z} is no damping ratio of a mode (0 < zeta < 1)"),
                    ));
                }
                modes.push(MeasuredMode { dominant, natural_hz, zeta });
            }
            if modes.len() > solver_core::model::NDOF {
                return Err(fail(
                    None,
                    None,
                    format!("{} modes; the model has {}", modes.len(), solver_core::model::NDOF),
                ));
            }
            Ok(Data::Modes(modes))
        }
    }
}

/// The channels' names, for messages.
fn channel_names() -> String {
    Channel::ALL.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ")
}

/// `f`, if it increases strictly from above 0; else the data row where it does not.
fn increasing(f: &[f64]) -> Result<Vec<f64>, (usize, String)> {
    if let Some(i) = f.iter().position(|v| *v <= 0.0) {
        return Err((i, format!("{} Hz: frequencies must be > 0", f[i])));
    }
    if let Some(i) = f.windows(2).position(|w| w[1] <= w[0]) {
        return Err((
            i + 1,
            format!("{} Hz after {} Hz: frequencies must increase", f[i + 1], f[i]),
        ));
    }
    Ok(f.to_vec())
}

/// A CSV file with a header row: its header and its cells, as text.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    /// The file's line of each row (blank lines are skipped, and counted).
    lines: Vec<usize>,
}

impl Table {
    /// The file at `path`; a row (of the file) and why, when it cannot be read.
    fn read(path: &Path) -> Result<Self, (Option<usize>, String)> {
        // From its metadata, before it is opened: a FIFO or a device would block.
        let meta = std::fs::metadata(path).map_err(|e| (None, format!("cannot read: {e}")))?;
        if !meta.is_file() {
            return Err((None, "is not a regular file (a CSV file of the measurement)".into()));
        }
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| (None, format!("cannot read: {e}")))?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| (Some(1), format!("cannot read the header: {e}")))?
            .iter()
            .map(str::to_owned)
            .collect();
        if let Some(dup) = header.iter().enumerate().find(|(i, h)| header[..*i].contains(h)) {
            return Err((Some(1), format!("column `{}` appears twice", dup.1)));
        }
        let (mut rows, mut lines) = (Vec::new(), Vec::new());
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(|e| {
                let row = e.position().map(|p| p.line() as usize).unwrap_or(i + 2);
                (Some(row), format!("{e}"))
            })?;
            if rows.len() == MAX_ROWS {
                return Err((Some(i + 2), format!("more than {MAX_ROWS} rows")));
            }
            lines.push(record.position().map_or(i + 2, |p| p.line() as usize));
            rows.push(record.iter().map(str::to_owned).collect());
        }
        if rows.is_empty() {
            return Err((Some(2), "no data rows below the header".into()));
        }
        Ok(Self { header, rows, lines })
    }

    /// The file's line of data row `i`.
    fn line(&self, i: usize) -> usize {
        self.lines[i]
    }

    /// The column named `name`.
    fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Column `j` as finite numbers; else the row (of the file) and why.
    fn numbers(&self, j: usize) -> Result<Vec<f64>, (usize, String)> {
        self.rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let cell = r[j].as_str();
                match cell.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err((self.line(i), format!("{cell:?} is not a finite number"))),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(channels: Option<Vec<Channel>>) -> Measurement {
        Measurement {
            name: "r".into(),
            file: "r.csv".into(),
            kind: Kind::Record { operation: 0, channels, resolution: 0.5 },
            band: (0.5, 80.0),
            weight: 1.0,
        }
    }

    fn write(dir: &Path, text: &str) {
        std::fs::write(dir.join("r.csv"), text).unwrap();
    }

    /// A record of `n` rows at 200 Hz with `t` and `seat_z`, `seat_x`.
    fn uniform(n: usize) -> String {
        let mut s = String::from("t,seat_z,seat_x\n");
        for i in 0..n {
            s.push_str(&format!("{},{},{}\n", i as f64 / 200.0, (i as f64).sin(), 0.0));
        }
        s
    }

    #[test]
    fn a_record_reads_its_rate_and_the_channels_asked_for() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), &uniform(1000));
        let Data::Record { fs, channels } =
            read(dir.path(), &record(Some(vec![Channel::SeatX]))).unwrap()
        else {
            panic!("a record")
        };
        assert!((fs - 200.0).abs() < 1e-9);
        assert_eq!(channels.len(), 1);
        assert_eq!(channels[0].0, Channel::SeatX);
        let Data::Record { channels, .. } = read(dir.path(), &record(None)).unwrap() else {
            panic!()
        };
        assert_eq!(
            channels.iter().map(|c| c.0).collect::<Vec<_>>(),
            [Channel::SeatZ, Channel::SeatX]
        );
    }

    #[test]
    fn a_bad_file_is_refused_naming_its_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let at = |text: &str, m: &Measurement| {
            write(dir.path(), text);
            let e = read(dir.path(), m).unwrap_err();
            (e.row, e.column.clone(), e.to_string())
        };
        let good = uniform(1000);
        // Not uniform: the step at data row 10 (file row 12) doubled.
        let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
        lines[11] = format!("{},0,0", 11.0 / 200.0);
        let (row, col, msg) = at(&lines.join("\n"), &record(None));
        assert_eq!((row, col.as_deref()), (Some(12), Some("t")), "{msg}");
        assert!(msg.contains("not uniform"), "{msg}");
        // A cell that is no number.
        let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
        lines[5] = format!("{},abc,0", 4.0 / 200.0);
        let (row, col, msg) = at(&lines.join("\n"), &record(None));
        assert_eq!((row, col.as_deref()), (Some(6), Some("seat_z")), "{msg}");
        // A missing column, an unknown channel, a channel asked for and absent.
        let (_, col, msg) = at("time,seat_z\n0,1\n", &record(None));
        assert_eq!(col.as_deref(), Some("t"), "{msg}");
        let (_, col, _) = at("t,seat_y\n0,1\n0.005,1\n", &record(None));
        assert_eq!(col.as_deref(), Some("seat_y"));
        let (_, col, _) = at(&good, &record(Some(vec![Channel::CabPitch])));
        assert_eq!(col.as_deref(), Some("cab_pitch"));
        // Too slow, too large (mm/s^2).
        let slow: String = std::iter::once("t,seat_z".to_owned())
            .chain((0..1000).map(|i| format!("{},0", i as f64 / 100.0)))
            .collect::<Vec<_>>()
            .join("\n");
        let (_, _, msg) = at(&slow, &record(None));
        assert!(msg.contains("sampled above 160 Hz"), "{msg}");
        let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
        lines[7] = format!("{},1500,0", 6.0 / 200.0);
        let (row, col, _) = at(&lines.join("\n"), &record(None));
        assert_eq!((row, col.as_deref()), (Some(8), Some("seat_z")));
        // A negative PSD.
        let spectrum =
            Measurement { kind: Kind::Spectrum { operation: 0, channels: None }, ..record(None) };
        let (row, col, _) = at("f,seat_z\n1,0.1\n2,-0.1\n", &spectrum);
        assert_eq!((row, col.as_deref()), (Some(3), Some("seat_z")));
        // The message: file, row, column.
        assert!(msg_of(dir.path()).starts_with(&format!(
            "{}, row 3, column `seat_z`: ",
            dir.path().join("r.csv").display()
        )));
    }

    #[test]
    fn a_logger_s_file_reads_as_written() {
        // t rounded to 6 decimals at 300 Hz (steps 3.333e-3 +- 5e-7), t not first,
        // a column `channels` does not name, a blank line before a bad cell: the
        // record reads, its rate from the whole span to the last t's rounding over
        // the span (5e-7 s in 4 s: 1e-6 allowed), and the bad row is the file's line.
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("seat_z,t,temperature\n");
        for i in 0..1200 {
            text.push_str(&format!("{},{:.6},21.5\n", (i as f64).sin(), i as f64 / 300.0));
        }
        write(dir.path(), &text);
        let m = record(Some(vec![Channel::SeatZ]));
        let Data::Record { fs, channels } = read(dir.path(), &m).unwrap() else { panic!() };
        assert!((fs / 300.0 - 1.0).abs() < 1e-6, "{fs}");
        assert_eq!(channels[0].1.len(), 1200);
        // Every column a channel unless `channels` says: `temperature` is refused.
        let e = read(dir.path(), &record(None)).unwrap_err();
        assert_eq!(e.column.as_deref(), Some("temperature"));
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        lines.insert(3, String::new());
        lines[6] = format!("x,{:.6},21.5", 4.0 / 300.0);
        write(dir.path(), &lines.join("\n"));
        let e = read(dir.path(), &m).unwrap_err();
        assert_eq!((e.row, e.column.as_deref()), (Some(7), Some("seat_z")), "{e}");
        // Exactly 160 Hz is refused: the rate must exceed it.
        let slow: String = std::iter::once("t,seat_z".to_owned())
            .chain((0..2000).map(|i| format!("{},0", i as f64 / 160.0)))
            .collect::<Vec<_>>()
            .join("\n");
        write(dir.path(), &slow);
        assert!(read(dir.path(), &record(None)).unwrap_err().to_string().contains("above 160 Hz"));
    }

    fn msg_of(dir: &Path) -> String {
        let spectrum =
            Measurement { kind: Kind::Spectrum { operation: 0, channels: None }, ..record(None) };
        read(dir, &spectrum).unwrap_err().to_string()
    }
}
