//! End-to-end tests of studies with operations and constraints (docs/model.md
//! sections 12-14): the shipped daily-exposure study against an independent
//! evaluation of the three sections, and a sampled study with a Sobol analysis of
//! A(8) through run, shards, merge and rank.

mod common;

use std::path::Path;

use common::{cabsweep, f64s, repo, sharded_and_merged, study_path};
use num_complex::Complex64 as C64;
use polars::prelude::*;
use results::reader::configs;
use solver_core::exposure::{Direction, Operation};
use solver_core::frf::transfer_state_space;
use solver_core::iso2631::{WD, WE, WK};
use solver_core::{Dof, Input, Model, Param, Params};
use study_spec::{Side, Study};

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Nodes and weights of 5-point Gauss-Legendre on [-1, 1].
const GL5: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// The row vectors `g_e` of the seat and the two cab mounts, typed in from the
/// element table of docs/model.md section 2 (over z_s, z_c, phi_c, z_b, phi_b).
fn isolator_rows(p: &Params) -> [[f64; 5]; 3] {
    [[1.0, -1.0, -p.l1, 0.0, 0.0], [0.0, 1.0, p.l2, -1.0, -p.l6], [0.0, 1.0, -p.l3, -1.0, -p.l4]]
}

fn dot(g: &[f64; 5], h: &[C64; 5]) -> C64 {
    g.iter().zip(h).map(|(g, h)| *g * *h).sum()
}

/// `[a_w,z, a_w,x, a_w,pitch, stroke_s, stroke_c1, stroke_c2]` (rms) of `params` under
/// `op`, written out from docs/model.md sections 12-14 by another route than either
/// of cabsweep's: the transfers by the state-space form (a 10x10 complex solve), the
/// weightings by their complex stage products, the road spectrum from ISO 8608's
/// formula, the integral by 5-point Gauss-Legendre on a fixed grid of 0.005 Hz
/// panels (15 900 of them; the narrowest resonances of these rollers are ~0.05 Hz
/// wide, the interference of the two contacts at 3 km/h ~0.3 Hz apart).
fn independent_rms(params: &Params, op: &Operation) -> [f64; 6] {
    let model = Model::new(*params).unwrap();
    let tau = (params.l5 + params.l7) / op.speed;
    let (seat, pitch) = (Dof::Seat.index(), Dof::CabPitch.index());
    let panel = 0.005;
    let panels = ((80.0 - 0.5) / panel) as usize;
    let g = isolator_rows(params);
    let mut sq = [0.0; 6];
    for k in 0..panels {
        let (a, b) = (0.5 + panel * k as f64, 0.5 + panel * (k + 1) as f64);
        for (x, w) in GL5 {
            let f = 0.5 * (a + b) + 0.5 * (b - a) * x;
            let om = 2.0 * std::f64::consts::PI * f;
            let hd = transfer_state_space(&model, Input::Drum, om);
            let ht = transfer_state_space(&model, Input::Road, om);
            let delay = C64::from_polar(1.0, -om * tau);
            let q = |i: usize| match op.direction {
                Direction::DrumFirst => hd[i] + ht[i] * delay,
                Direction::TireFirst => hd[i] * delay + ht[i],
            };
            let gq = op.gd0 * (f / op.speed / 0.1).powf(-op.waviness) / op.speed;
            let s = om.powi(4) * gq;
            let wt = 0.5 * (b - a) * w;
            sq[0] += wt * WK.response(f).0.norm_sqr() * s * q(seat).norm_sqr();
            sq[1] += wt * WD.response(f).0.norm_sqr() * s * (params.h_s * q(pitch)).norm_sqr();
            sq[2] += wt * WE.response(f).0.norm_sqr() * s * q(pitch).norm_sqr();
            let hq: [C64; 5] = std::array::from_fn(q);
            for e in 0..3 {
                sq[3 + e] += wt * dot(&g[e], &hq).norm_sqr() * gq;
            }
        }
    }
    if let Some(d) = op.drum {
        let om = 2.0 * std::f64::consts::PI * d.freq_hz;
        let h = transfer_state_space(&model, Input::Drum, om);
        let acc = |h: C64| om * om * h.norm() * d.amplitude;
        sq[0] += (WK.response(d.freq_hz).0.norm() * acc(h[seat])).powi(2) / 2.0;
        sq[1] += (WD.response(d.freq_hz).0.norm() * acc(params.h_s * h[pitch])).powi(2) / 2.0;
        sq[2] += (WE.response(d.freq_hz).0.norm() * acc(h[pitch])).powi(2) / 2.0;
        for e in 0..3 {
            sq[3 + e] += (dot(&g[e], &h).norm() * d.amplitude).powi(2) / 2.0;
        }
    }
    sq.map(f64::sqrt)
}

/// The static sags `[s, c1, c2]` of docs/model.md section 14, hand-solved: the seat
/// hangs `m_s g` on its spring; the cab and the seat's weight at `l1` stand on the
/// mounts at `+l2` and `-l3` (forces and moments on the cab alone).
fn independent_sag(p: &Params) -> [f64; 3] {
    let g = 9.81;
    let span = p.l2 + p.l3;
    let f1 = g * (p.m_c * p.l3 + p.m_s * (p.l1 + p.l3)) / span;
    let f2 = g * (p.m_c * p.l2 + p.m_s * (p.l2 - p.l1)) / span;
    [p.m_s * g / p.k_s, f1 / p.k_c1, f2 / p.k_c2]
}

/// The maximum over `[lo, hi]` Hz of `q0 |g_e . H_road|` for each isolator: a log grid
/// of 4000 points, then golden-section search around the highest sample to 1e-12 of
/// the frequency, by the state-space transfers.
fn independent_stroke_peak(p: &Params, q0: f64, lo: f64, hi: f64) -> [f64; 3] {
    let model = Model::new(*p).unwrap();
    let g = isolator_rows(p);
    let at = |e: usize, f: f64| {
        let h = transfer_state_space(&model, Input::Road, 2.0 * std::f64::consts::PI * f);
        q0 * dot(&g[e], &h).norm()
    };
    std::array::from_fn(|e| {
        let n = 4000;
        let grid: Vec<f64> = (0..=n).map(|k| lo * (hi / lo).powf(k as f64 / n as f64)).collect();
        let vals: Vec<f64> = grid.iter().map(|&f| at(e, f)).collect();
        let k = (0..=n).max_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap();
        let (mut a, mut b) = (grid[k.saturating_sub(1)], grid[(k + 1).min(n)]);
        let r = (5f64.sqrt() - 1.0) / 2.0;
        while b - a > 1e-12 * b {
            let (x1, x2) = (b - r * (b - a), a + r * (b - a));
            if at(e, x1) < at(e, x2) { a = x1 } else { b = x2 }
        }
        at(e, 0.5 * (a + b)).max(vals[k])
    })
}

fn close(got: Option<f64>, want: f64, what: &str) {
    let got = got.unwrap_or_else(|| panic!("{what}: null"));
    assert!((got - want).abs() <= 1e-6 * want.abs(), "{what}: stored {got}, independent {want}");
}

/// Rows `rows` of the results `out` of `study`: every operation's weighted rms and
/// comfort total, and the day's A(8) and VDV, within 1e-6 of [`independent_rms`]
/// and the formulas of section 13.
fn agrees_with_an_independent_evaluation(study: &Study, out: &Path, rows: &[usize]) {
    let df = configs(out).unwrap();
    for &row in rows {
        let mut params = Params::REFERENCE;
        for q in Param::ALL {
            params.set(q, f64s(&df, q.name())[row].unwrap());
        }
        let (mut z2t, mut x2t, mut z4t, mut x4t) = (0.0, 0.0, 0.0, 0.0);
        for (op, name) in study.excitation.operations.iter().zip(&study.operation_names) {
            let [z, x, pitch, strokes @ ..] = independent_rms(&params, op);
            let col = |what: &str| f64s(&df, &format!("op_{name}_{what}"))[row];
            close(col("seat_z_aw"), z, &format!("row {row} {name} a_w,z"));
            close(col("seat_x_aw"), x, &format!("row {row} {name} a_w,x"));
            close(col("cab_pitch_aw"), pitch, &format!("row {row} {name} a_w,pitch"));
            let av = (x * x + z * z + (0.4 * pitch).powi(2)).sqrt();
            close(col("av"), av, &format!("row {row} {name} a_v"));
            for (e, tag) in ["s", "c1", "c2"].iter().enumerate() {
                let what = format!("row {row} {name} rms stroke {tag}");
                close(col(&format!("stroke_{tag}_rms")), strokes[e], &what);
            }
            (z2t, x2t) = (z2t + z * z * op.hours, x2t + x * x * op.hours);
            z4t += (1.4 * z).powi(4) * op.hours * 3600.0;
            x4t += (1.4 * 1.4 * x).powi(4) * op.hours * 3600.0;
        }
        let (a8z, a8x) = ((z2t / 8.0).sqrt(), 1.4 * (x2t / 8.0).sqrt());
        let day = |c: &str| f64s(&df, c)[row];
        close(day("a8_z"), a8z, "A_z(8)");
        close(day("a8_x"), a8x, "A_x(8)");
        close(day("a8"), a8z.max(a8x), "A(8)");
        close(day("vdv_z"), z4t.powf(0.25), "VDV_z");
        close(day("vdv_x"), x4t.powf(0.25), "VDV_x");
        // Section 14: the sags, the road's stroke over the band, the drum's.
        let exc = &study.excitation;
        let sag = independent_sag(&params);
        let peak =
            independent_stroke_peak(&params, exc.road_amplitude, exc.band.lo_hz, exc.band.hi_hz);
        let model = Model::new(params).unwrap();
        for (e, tag) in ["s", "c1", "c2"].iter().enumerate() {
            close(day(&format!("sag_{tag}")), sag[e], &format!("row {row} sag_{tag}"));
            close(day(&format!("stroke_{tag}_peak")), peak[e], &format!("row {row} stroke peak"));
            for (d, dtag) in exc.drums.iter().zip(&study.drum_tags) {
                let om = 2.0 * std::f64::consts::PI * d.freq_hz;
                let h = transfer_state_space(&model, Input::Drum, om);
                let want = dot(&isolator_rows(&params)[e], &h).norm() * d.amplitude;
                close(day(&format!("stroke_{tag}_drum_{dtag}")), want, "drum stroke");
            }
        }
    }
}

/// Every row of `out`: `feasible` and `violations` as the study's bounds say of
/// the stored values (written out here from docs/study-format.md: a bound
/// `column>=value` or `column<=value` holds of a present value on its side, a
/// failed row is infeasible and violates none); the ranks put every feasible row
/// before every infeasible one; the summary's best are feasible and its counts
/// those of the rows.
fn feasibility_follows_the_bounds(study: &Study, out: &Path) {
    let df = configs(out).unwrap();
    let feasible = df.column("feasible").unwrap().bool().unwrap().clone();
    let violations = df.column("violations").unwrap().str().unwrap().clone();
    let status = df.column("status").unwrap().str().unwrap().clone();
    let mut removed = vec![0u64; study.constraints.len()];
    for row in 0..df.height() {
        let ok = status.get(row) == Some("ok");
        let mut broken = Vec::new();
        for (k, b) in study.constraints.iter().enumerate() {
            let v = f64s(&df, &b.column)[row];
            let (holds, op) = match b.side {
                Side::Min => (v.is_some_and(|v| v >= b.value), ">="),
                Side::Max => (v.is_some_and(|v| v <= b.value), "<="),
            };
            if ok && !holds {
                removed[k] += 1;
                broken.push(format!("{}{op}{}", b.column, b.value));
            }
        }
        assert_eq!(feasible.get(row), Some(ok && broken.is_empty()), "row {row}");
        assert_eq!(violations.get(row), Some(broken.join(",").as_str()), "row {row}");
    }
    let rank_column = results::schema::rankings(study)[0].name.clone();
    let ranks = df.column(&rank_column).unwrap().u64().unwrap();
    let n_feasible = (0..df.height()).filter(|&r| feasible.get(r) == Some(true)).count() as u64;
    for row in 0..df.height() {
        let r = ranks.get(row).unwrap();
        assert_eq!(feasible.get(row) == Some(true), r <= n_feasible, "row {row} rank {r}");
    }
    let summary = common::summary(out);
    let c = &summary.constraints;
    assert_eq!(c.feasible, n_feasible);
    for (b, n) in c.bounds.iter().zip(&removed) {
        assert_eq!(b.removed, *n, "{b:?}");
    }
    let ids = df.column("config_id").unwrap().u64().unwrap();
    for best in &summary.rankings[0].best {
        let id = best.config_id.unwrap();
        let row = (0..df.height()).find(|&r| ids.get(r) == Some(id)).unwrap();
        assert_eq!(feasible.get(row), Some(true), "best config {id}");
    }
}

#[test]
fn the_daily_exposure_study_agrees_with_an_independent_evaluation() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("day");
    let file = study_path("daily-exposure");
    ok(&cabsweep(&["run", p(&file), "--out", p(&out), "-q"]));
    let study = Study::load(&file).unwrap();
    let df = configs(&out).unwrap();
    // The reference roller (mounts and seat 1x, no loss): its compaction is that of
    // docs/model.md section 13, seat a_w,z 1.07264 (6 digits printed: 5e-6).
    let reference = (0..df.height())
        .find(|&r| {
            [("mount_scale", 1.0), ("mount_eta", 0.0), ("seat_scale", 1.0)]
                .iter()
                .all(|&(a, v)| f64s(&df, a)[r] == Some(v))
        })
        .unwrap();
    let z = f64s(&df, "op_compaction_seat_z_aw")[reference].unwrap();
    assert!((z / 1.07264 - 1.0).abs() < 5e-6, "{z}");
    // The reference, the study's best and worst, and a spread of others.
    let a8 = f64s(&df, "a8");
    let order = results::ranking::order_indices(
        &a8.iter().map(|v| v.unwrap()).collect::<Vec<_>>(),
        study_spec::Order::Asc,
    );
    let mut rows = vec![reference, order[0], order[order.len() - 1]];
    rows.extend((0..df.height()).step_by(97));
    agrees_with_an_independent_evaluation(&study, &out, &rows);
    feasibility_follows_the_bounds(&study, &out);
    // One ranking by A(8), written as rank_a8; the summary's verdicts.
    // The best of all is the softest corner; under the study's bounds it is not
    // feasible, and rank 1 goes to the best feasible.
    let ranks = df.column("rank_a8").unwrap().u64().unwrap();
    let feasible = df.column("feasible").unwrap().bool().unwrap();
    assert_eq!(feasible.get(order[0]), Some(false));
    let first = *order.iter().find(|&&r| feasible.get(r) == Some(true)).unwrap();
    assert_eq!(ranks.get(first), Some(1));
    let summary = common::summary(&out);
    let ranking = &summary.rankings[0];
    assert_eq!(ranking.rank_column, "rank_a8");
    assert!(summary.rankings.len() == 1);
    let best = &ranking.best[0];
    assert_eq!(best.config_id, df.column("config_id").unwrap().u64().unwrap().get(first));
    let verdict = |a8: f64| {
        if a8 <= 0.5 {
            "below_action"
        } else if a8 <= 1.15 {
            "between_action_and_limit"
        } else {
            "above_limit"
        }
    };
    let name = |c: &results::summary::Configuration| c.a8_verdict.unwrap().name();
    assert_eq!(name(best), verdict(best.a8.unwrap()));
    let base = &summary.baseline;
    assert_eq!(name(base), verdict(base.a8.unwrap()));
    assert!((base.a8.unwrap() - a8[reference].unwrap()).abs() < 1e-6 * a8[reference].unwrap());
    for plot in ["day-spectra.svg", "daily-exposure.png", "heatmap-a8.png"] {
        assert!(out.join("plots").join(plot).is_file(), "{plot}");
    }
    // Re-ranked under other bounds without recomputing: every row listed meets them,
    // in order; a bound on a column the results lack is refused with the closest.
    let o = cabsweep(&["rank", p(&out), "--constraint", "sag_c1<=0.04", "--top", "400"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("under the study's") && text.contains("and sag_c1<=0.04"), "{text}");
    let feasible = df.column("feasible").unwrap().bool().unwrap();
    let within = (0..df.height())
        .filter(|&r| {
            f64s(&df, "sag_c1")[r].unwrap() <= 0.04
                && f64s(&df, "a8")[r].is_some()
                && feasible.get(r) == Some(true)
        })
        .count();
    assert!(text.contains(&format!("all {within} there are:")), "{within} rows in\n{text}");
    let o = cabsweep(&["rank", p(&out), "--constraint", "sag_c3<=0.04"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the closest are sag_c1, sag_c2"), "{err}");
}

#[test]
fn a_sampled_day_runs_sharded_merged_ranked_and_in_a_sobol_analysis_of_a8() {
    let tmp = tempfile::tempdir().unwrap();
    let file = repo().join("crates/cabsweep/tests/data/day-sampled.toml");
    let study = Study::load(&file).unwrap();
    let full = tmp.path().join("full");
    ok(&cabsweep(&["run", p(&file), "--out", p(&full), "-q", "--chunk-size", "8", "--no-plots"]));
    agrees_with_an_independent_evaluation(&study, &full, &[0, 11, 23]);
    feasibility_follows_the_bounds(&study, &full);
    let merged = sharded_and_merged(&file, tmp.path(), "8", &["--no-plots"], &["--no-plots"]);
    let (a, b) = (configs(&merged).unwrap(), configs(&full).unwrap());
    assert!(a.equals_missing(&b), "merged configs differ from the unsharded run");
    feasibility_follows_the_bounds(&study, &merged);
    let read = |d: &Path| {
        let f = std::fs::File::open(d.join("sensitivity.parquet")).unwrap();
        ParquetReader::new(f).finish().unwrap()
    };
    let (sa, sb) = (read(&merged), read(&full));
    assert!(sa.equals_missing(&sb), "Sobol indices differ between merge and run");
    let strings = |df: &DataFrame, c: &str| -> std::collections::BTreeSet<String> {
        let s = df.column(c).unwrap().str().unwrap();
        (0..s.len()).filter_map(|i| s.get(i).map(str::to_owned)).collect()
    };
    assert_eq!(strings(&sa, "metric"), ["a8", "op_back_seat_x_aw"].map(str::to_owned).into());
    assert_eq!(strings(&sa, "param"), ["h_s", "k_c1", "k_s"].map(str::to_owned).into());
    // Ranked by an operation's metric: one ranking, rank_op_compaction_av.
    assert!(a.column("rank_op_compaction_av").is_ok());
    let o = cabsweep(&["rank", p(&merged), "--by", "a8", "--top", "3"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("a8 (m/s^2, lowest first) under the study's") && text.contains("mounts"));
    assert!(text.contains("top 3:"), "{text}");
    let o = cabsweep(&["rank", p(&merged), "--by", "op_nowhere_av"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown metric"));
}
