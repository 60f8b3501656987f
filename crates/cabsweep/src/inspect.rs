//! `cabsweep inspect`: modes and resonant peaks of the reference roller, as text.

use std::fmt::Write as _;

use anyhow::{Context, Result};
use solver_core::metrics::Metrics;
use solver_core::{Dof, Excitation, Model, Params, SearchOptions, evaluate};

use crate::Outcome;
use crate::cli::InspectArgs;

/// Runs `cabsweep inspect`.
pub fn run(args: &InspectArgs) -> Result<Outcome> {
    if let Some(file) = &args.record {
        return record(file, args.resolution, args.spectrum);
    }
    let exc = Excitation::reference();
    let mut out = String::new();
    writeln!(
        out,
        "Reference roller; road {} m over {}-{} Hz; drum {}",
        exc.road_amplitude,
        exc.band.lo_hz,
        exc.band.hi_hz,
        exc.drums
            .iter()
            .map(|d| format!("{} Hz at {} mm", d.freq_hz, d.amplitude * 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    for &alpha in &args.alpha {
        let params = Params::REFERENCE.with_alpha(alpha);
        let model = Model::new(params).with_context(|| format!("alpha = {alpha}"))?;
        let metrics = evaluate(&model, &exc, SearchOptions::default())
            .with_context(|| format!("evaluating alpha = {alpha}"))?;
        write_report(&mut out, alpha, &exc, &metrics)?;
    }
    print!("{out}");
    Ok(Outcome::Success)
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.prec$}"))
}

fn write_report(out: &mut String, alpha: f64, exc: &Excitation, m: &Metrics) -> std::fmt::Result {
    writeln!(out, "\n== alpha = {alpha} (k_c1 = k_c2 x {alpha}, m_c / {alpha}) ==")?;
    writeln!(out, "modes:")?;
    writeln!(
        out,
        "  {:>4} {:>10} {:>8}  {:<12} {:>6}",
        "#", "f_n [Hz]", "zeta", "dominant", "share"
    )?;
    for (k, mode) in m.modes.iter().enumerate() {
        let kind = if mode.overdamped { "  (overdamped)" } else { "" };
        writeln!(
            out,
            "  {:>4} {:>10.4} {:>8.4}  {:<12} {:>5.1}%{kind}",
            k + 1,
            mode.natural_hz,
            mode.zeta,
            mode.dominant.name(),
            100.0 * mode.dominant_share
        )?;
    }
    writeln!(out, "resonant peaks (road), drum response and combined peak:")?;
    let tags: Vec<String> = exc.drums.iter().map(|d| format!("{}Hz", d.freq_hz)).collect();
    write!(out, "  {:<10} {:>9} {:>11} {:>11}", "output", "peak [Hz]", "peak acc", "band max")?;
    for t in &tags {
        write!(out, " {:>13} {:>13}", format!("drum {t}"), format!("combined {t}"))?;
    }
    writeln!(out, "  unit")?;
    for dof in [Dof::Seat, Dof::CabPitch] {
        let o = m.output(dof);
        write!(
            out,
            "  {:<10} {:>9} {:>11} {:>11.4}",
            dof.name(),
            opt(o.road.peak.map(|p| p.freq_hz), 5),
            opt(o.road.peak.map(|p| p.value), 4),
            o.road.band_max.value
        )?;
        for d in &o.drum {
            write!(out, " {:>13.6} {:>13}", d.acc, opt(d.combined_peak, 4))?;
        }
        writeln!(out, "  {}", dof.acc_unit())?;
    }
    let aw = |c: &solver_core::metrics::Comfort| {
        c.aw.iter().zip(&tags).map(|(a, t)| format!("{a:.4} ({t})")).collect::<Vec<_>>().join(", ")
    };
    writeln!(
        out,
        "ISO 2631-1 a_w: seat (Wk) {} m/s^2; cab pitch (We) {} rad/s^2",
        aw(&m.seat_comfort),
        aw(&m.cab_pitch_comfort)
    )?;
    Ok(())
}

/// `inspect --record FILE`: a record's weighted rms, VDV and Welch spectrum, as a
/// meter gives them.
fn record(file: &std::path::Path, resolution: f64, whole: bool) -> Result<Outcome> {
    if !(resolution > 0.0 && resolution.is_finite()) {
        return Err(crate::usage(format!(
            "--resolution {resolution}: must be a number of Hz above 0"
        )));
    }
    use solver_core::measured::{segment_length, vdv, weighted_rms, welch};
    use study_spec::measurement::{Data, Kind, Measurement, read};
    let spec = Measurement {
        name: "record".into(),
        file: file.to_owned(),
        kind: Kind::Record { operation: 0, channels: None, resolution },
        band: (0.5, 80.0),
        weight: 1.0,
    };
    let Data::Record { fs, channels } = read(std::path::Path::new(""), &spec)? else {
        unreachable!("a record's data")
    };
    let n = channels[0].1.len();
    let l = segment_length(fs, resolution)
        .with_context(|| format!("--resolution {resolution}: must be a number of Hz above 0"))?;
    let mut out = String::new();
    writeln!(out, "{}: {n} samples at {fs:.3} Hz ({:.1} s)", file.display(), n as f64 / fs)?;
    let mut spectra = Vec::new();
    for (c, x) in &channels {
        let w = c.weighting();
        writeln!(
            out,
            "  {:<9} a_w {:.4} {} ({}), VDV {:.4} {} over the record",
            c.name(),
            weighted_rms(x, fs, w),
            if c.name() == "cab_pitch" { "rad/s^2" } else { "m/s^2" },
            w.name,
            vdv(x, fs, w),
            if c.name() == "cab_pitch" { "rad/s^1.75" } else { "m/s^1.75" },
        )?;
        spectra.push(welch(x, fs, l).context("a record shorter than one Welch segment")?);
    }
    let step = fs / l as f64;
    if whole {
        let names: Vec<&str> = channels.iter().map(|c| c.0.name()).collect();
        writeln!(out, "f,{}", names.join(","))?;
        for k in 0..spectra[0].len() {
            let row: Vec<String> = spectra.iter().map(|s| format!("{:e}", s[k])).collect();
            writeln!(out, "{},{}", k as f64 * step, row.join(","))?;
        }
    } else {
        writeln!(
            out,
            "Welch spectrum ({l} samples a segment, {step:.4} Hz steps), rms per 1/3 octave (m/s^2):"
        )?;
        let mut header = format!("  {:>8}", "Hz");
        for (c, _) in &channels {
            header.push_str(&format!(" {:>10}", c.name()));
        }
        writeln!(out, "{header}")?;
        let mut centre: f64 = 0.5;
        while centre <= 80.0 {
            let (lo, hi) = (centre / 2f64.powf(1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
            let mut line = format!("  {centre:>8.2}");
            for s in &spectra {
                let power: f64 = (0..s.len())
                    .filter(|&k| (lo..hi).contains(&(k as f64 * step)))
                    .map(|k| s[k] * step)
                    .sum();
                line.push_str(&format!(" {:>10.4e}", power.sqrt()));
            }
            writeln!(out, "{line}")?;
            centre *= 2f64.powf(1.0 / 3.0);
        }
    }
    print!("{out}");
    Ok(Outcome::Success)
}
