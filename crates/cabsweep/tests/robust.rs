//! `[robust]`: the scenarios against separate runs of the study (bit for bit), the
//! statistics against their definitions recomputed from the kept cases, the draws'
//! distributions, the Monte Carlo convergence of an exceedance share, the robust
//! columns by the reference route, and the same files after kill -9 and resume and
//! from merged shards.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{cabsweep, f64s, run, study_path, summary};
use polars::prelude::*;
use results::manifest::Manifest;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The reference roller with one drum point, for studies without a day.
const PLAIN: &str =
    "[model]\npreset = \"reference\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n";

/// The reference roller's day of studies/daily-exposure.toml (its drum points and
/// three operations), for a study of its own.
fn day() -> String {
    let text = std::fs::read_to_string(study_path("daily-exposure")).unwrap();
    let from = text.find("[model]").unwrap();
    let to = text.find("[[axis]]").unwrap();
    text[from..to].to_owned()
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, format!("name = \"{name}\"\n{text}")).unwrap();
    file
}

fn configs(dir: &Path) -> DataFrame {
    results::store::read_configs(dir, None)
        .unwrap()
        .sort(["config_id"], Default::default())
        .unwrap()
}

fn bits(v: &[Option<f64>]) -> Vec<Option<u64>> {
    v.iter().map(|x| x.map(f64::to_bits)).collect()
}

const AXIS: &str = "[[axis]]\nname = \"mount_scale\"\nvalues = [0.6, 0.8, 1.0, 1.2, 1.4]\nscale = { k_c1 = 1, k_c2 = 1 }\n";

#[test]
fn scenarios_without_draws_equal_separate_runs_of_the_study_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let robust = write(
        tmp.path(),
        "scenarios",
        &format!(
            "{PLAIN}{AXIS}[rank]\nby = \"seat_combined_peak_28hz_worst\"\n[constraints]\nsag_s_worst = {{ max = 0.11 }}\n[robust]\nmetrics = [\"seat_combined_peak_28hz\", \"sag_s\"]\nexceed = {{ seat_combined_peak_28hz = 2.5 }}\nnominal = false\n[[robust.scenario]]\nname = \"heavy\"\nset = {{ m_s = 130.0 }}\n[[robust.scenario]]\nname = \"soft_seat\"\nfactor = {{ c_s = 0.5 }}\n[optimize]\nobjective = \"seat_combined_peak_28hz_worst\"\nstarts = 2\n"
        ),
    );
    let out = tmp.path().join("robust");
    run(&robust, &out, &["--no-plots", "--no-report"]);
    let df = configs(&out);
    // Each scenario as a study of its own: the reference's c_s (700 N s/m) halved is
    // 350 exactly.
    let mut own = Vec::new();
    for (name, params) in [("heavy", "m_s = 130.0"), ("soft_seat", "c_s = 350.0")] {
        let with = PLAIN.replace("[[drum]]", &format!("[model.params]\n{params}\n[[drum]]"));
        let study = write(tmp.path(), name, &format!("{with}{AXIS}"));
        let dir = tmp.path().join(name);
        run(&study, &dir, &["--no-plots", "--no-report"]);
        let separate = configs(&dir);
        for m in ["seat_combined_peak_28hz", "sag_s"] {
            let sc = f64s(&df, &format!("sc_{name}_{m}"));
            assert_eq!(bits(&sc), bits(&f64s(&separate, m)), "sc_{name}_{m}");
        }
        own.push(f64s(&separate, "seat_combined_peak_28hz"));
    }
    // Without draws and with `nominal = false`, the statistics are over the two
    // written scenarios alone (the rule before the configuration itself was one; their definitions:
    // the largest, the mean, NumPy's linear quantile, the share above 2.5; the mean
    // and the median of two values within 1e-15 relative).
    let (worst, mean, q50, q95, exceed, cases) = (
        f64s(&df, "seat_combined_peak_28hz_worst"),
        f64s(&df, "seat_combined_peak_28hz_mean"),
        f64s(&df, "seat_combined_peak_28hz_q50"),
        f64s(&df, "seat_combined_peak_28hz_q95"),
        f64s(&df, "seat_combined_peak_28hz_p_exceed"),
        f64s(&df, "robust_cases"),
    );
    for i in 0..df.height() {
        let (a, b) = (own[0][i].unwrap(), own[1][i].unwrap());
        let (lo, hi) = (a.min(b), a.max(b));
        assert_eq!(worst[i], Some(hi));
        assert!((mean[i].unwrap() - (a + b) / 2.0).abs() <= 1e-15 * hi);
        assert!((q50[i].unwrap() - (a + b) / 2.0).abs() <= 1e-15 * hi);
        assert!((q95[i].unwrap() - (lo + 0.95 * (hi - lo))).abs() <= 1e-15 * hi);
        let above = f64::from(u8::from(a > 2.5) + u8::from(b > 2.5)) / 2.0;
        assert_eq!(exceed[i], Some(above));
        assert_eq!(cases[i], Some(2.0));
    }
    // Ranked by the worst case, bounded by the worst sag, optimised on the worst case:
    // rank 1 is the smallest worst among the feasible, and the optimum no worse.
    let s = summary(&out);
    let r = &s.rankings[0];
    assert_eq!(r.rank_column, "rank_seat_combined_peak_28hz_worst");
    let feasible: Vec<f64> = (0..df.height())
        .filter(|&i| df.column("feasible").unwrap().bool().unwrap().get(i) == Some(true))
        .map(|i| worst[i].unwrap())
        .collect();
    let best = feasible.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(r.best[0].value("seat_combined_peak_28hz_worst"), Some(best));
    let o = s.optimize.as_ref().and_then(|o| o.best.as_ref()).expect("an optimum");
    let optimum = o.configuration.value("seat_combined_peak_28hz_worst").unwrap();
    assert!(o.feasible && optimum <= best * (1.0 + 1e-9), "{optimum} against {best}");
    let robust = s.robust.as_ref().expect("a robust section");
    assert_eq!((robust.cases_per_configuration, robust.statistics_over), (2, 2));
    assert_eq!(robust.failed_cases, 0);
    // `rank` orders by a robust column as by any other.
    let o = cabsweep(&["rank", p(&out), "--by", "seat_combined_peak_28hz_q50", "--top", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_robust_columns_agree_with_the_reference_route() {
    // The best configuration of a study with draws, its cases evaluated again by the
    // reference route (faer, 1000 points per decade): every robust column within
    // 1e-9 relative, as the routes agree on each case.
    let text = format!(
        "name = \"check\"\n{PLAIN}{AXIS}[robust]\nmetrics = [\"seat_combined_peak_28hz\", \"cab_pitch_peak_acc\"]\nsamples = 16\n[[robust.scenario]]\nname = \"heavy\"\nset = {{ m_s = 130.0 }}\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n"
    );
    let study = study_spec::Study::from_toml(&text, "check.toml").unwrap();
    let schema = results::schema::Schema::configs(&study);
    let eval = runner::evaluate::Evaluator::of(&study, &schema);
    let c = study.config(3);
    let mut scratch = Default::default();
    let check = runner::verify::check(&eval, 3, 3, c.axis_values, c.params, &mut scratch, true);
    assert!(check.robust_checked);
    let names = runner::verify::quantities(&schema.metrics);
    let mut robust = 0;
    for (k, &d) in check.deviations.iter().enumerate() {
        assert!(d <= 1e-9, "{} off by {d:e}", names[k]);
        robust += usize::from(schema.metrics.get(k).is_some_and(|m| m.name.ends_with("_q95")));
    }
    assert_eq!(robust, 2, "both metrics' q95 checked");
    assert_eq!(check.cases_checked, 2 * 17, "every case: the nominal and heavy, 16 draws each");
}

#[test]
fn the_check_of_many_cases_is_bounded_to_a_keyed_sample_and_agrees() {
    // 3000 draws in two scenarios (the nominal and heavy): 6002 cases, of which the
    // reference route evaluates a keyed sample of MAX_CASES (the same on every call, each
    // once), every robust column within 1e-9 of its metric over them.
    let text = format!(
        "name = \"many\"\n{PLAIN}{AXIS}[robust]\nmetrics = [\"seat_combined_peak_28hz\"]\nsamples = 3000\n[[robust.scenario]]\nname = \"heavy\"\nset = {{ m_s = 130.0 }}\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n"
    );
    let study = study_spec::Study::from_toml(&text, "many.toml").unwrap();
    let schema = results::schema::Schema::configs(&study);
    let eval = runner::evaluate::Evaluator::of(&study, &schema);
    let c = study.config(3);
    let mut scratch = Default::default();
    let check = runner::verify::check(&eval, 3, 3, c.axis_values, c.params, &mut scratch, true);
    assert_eq!(check.cases_checked, runner::verify::MAX_CASES);
    let picked = runner::verify::sampled_cases(3, 6002);
    assert_eq!(picked, runner::verify::sampled_cases(3, 6002), "keyed: the same sample");
    assert!(
        picked.windows(2).all(|w| w[0] < w[1]) && picked.len() == runner::verify::MAX_CASES,
        "each once"
    );
    assert!(*picked.last().unwrap() < 6002);
    let names = runner::verify::quantities(&schema.metrics);
    for (k, &d) in check.deviations.iter().enumerate() {
        assert!(d <= 1e-9, "{} off by {d:e}", names[k]);
    }
}

#[test]
fn the_statistics_and_the_draws_follow_their_definitions_on_the_kept_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write(
        tmp.path(),
        "kept",
        &format!(
            "{PLAIN}[[axis]]\nname = \"mount_scale\"\nvalues = [0.7, 1.0, 1.3]\nscale = {{ k_c1 = 1, k_c2 = 1 }}\n[robust]\nmetrics = [\"seat_combined_peak_28hz\", \"cab_pitch_combined_peak_28hz\"]\nquantiles = [0.05, 0.5, 0.95]\nexceed = {{ seat_combined_peak_28hz = 2.6 }}\nsamples = 64\nseed = 7\nkeep_cases = true\nnominal = false\n[[robust.scenario]]\nname = \"heavy\"\nset = {{ m_s = 130.0 }}\n[[robust.scenario]]\nname = \"light\"\nset = {{ m_s = 60.0 }}\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n[[robust.tolerance]]\nparams = \"k_s\"\nrelative = 0.1\ndistribution = \"normal\"\n"
        ),
    );
    let out = tmp.path().join("out");
    run(&study, &out, &["--no-plots", "--no-report"]);
    let df = configs(&out);
    let cases = results::store::read_sources(
        &results::store::sources(
            &out,
            &Manifest::read(&out).unwrap(),
            results::layout::Phase::Cases,
        ),
        None,
    )
    .unwrap();
    assert_eq!(cases.height(), 3 * 2 * 65, "3 configurations, 2 scenarios, 64 draws and their own");
    let col =
        |df: &DataFrame, n: &str| f64s(df, n).into_iter().map(Option::unwrap).collect::<Vec<f64>>();
    // The indices are integers (UInt64, as configs/'s config_id), a null draw a
    // scenario's own evaluation.
    let u64s = |n: &str| -> Vec<Option<u64>> {
        cases.column(n).unwrap().u64().expect("an integer index").iter().collect()
    };
    let index = |n: &str| u64s(n).into_iter().map(|x| x.unwrap() as usize).collect::<Vec<usize>>();
    let (config, scenario, draw) = (index("config_id"), index("scenario"), u64s("draw"));
    let (k1, k2, ks, ms) =
        (col(&cases, "k_c1"), col(&cases, "k_c2"), col(&cases, "k_s"), col(&cases, "m_s"));
    let (cfg_k1, cfg_k2, cfg_ks) = (col(&df, "k_c1"), col(&df, "k_c2"), col(&df, "k_s"));
    // The uniform tolerance: one u per draw for both mounts, within +-0.15, one draw in
    // each of the 64 strata of its range per configuration and scenario (1e-12
    // relative: u is recovered from a product and a quotient).
    let mut strata = std::collections::BTreeMap::<(usize, usize), Vec<usize>>::new();
    let mut normal = Vec::new();
    for i in 0..cases.height() {
        let c = config[i];
        let driver: f64 = if scenario[i] == 0 { 130.0 } else { 60.0 };
        assert_eq!(ms[i].to_bits(), driver.to_bits(), "the scenario's driver");
        let u = k1[i] / cfg_k1[c] - 1.0;
        let v = ks[i] / cfg_ks[c] - 1.0;
        let Some(_) = draw[i] else {
            assert!(u.abs() < 1e-15 && v.abs() < 1e-15, "a scenario's own case has no draw");
            continue;
        };
        assert!((k2[i] / cfg_k2[c] - 1.0 - u).abs() < 1e-12, "one draw for both mounts");
        assert!(u.abs() <= 0.15 * (1.0 + 1e-12), "u = {u}");
        let k = (((u + 0.15) / 0.3) * 64.0).floor().clamp(0.0, 63.0) as usize;
        strata.entry((c, scenario[i])).or_default().push(k);
        normal.push(v);
    }
    for (key, mut ks) in strata {
        ks.sort_unstable();
        assert_eq!(ks, (0..64).collect::<Vec<_>>(), "{key:?}: one draw per stratum");
    }
    // The normal tolerance: over its 384 draws, mean 0 and standard deviation 0.1
    // within a plain Monte Carlo standard error (0.1 / sqrt(384) = 0.005 for the mean,
    // about 3.6 % of 0.1 for the sd; the strata make both errors smaller).
    let n = normal.len() as f64;
    let mean = normal.iter().sum::<f64>() / n;
    let sd = (normal.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 0.005 && (sd / 0.1 - 1.0).abs() < 0.036, "mean {mean}, sd {sd}");
    // The statistics of each configuration recomputed by polars from its draws that
    // were evaluated: the largest and the exceedance share exactly, the mean and
    // NumPy's linear quantiles within 1e-12 relative (another summation order).
    let status = cases.column("status").unwrap().str().unwrap().clone();
    for m in ["seat_combined_peak_28hz", "cab_pitch_combined_peak_28hz"] {
        let values = col(&cases, m);
        for c in 0..3 {
            let mask: BooleanChunked = (0..cases.height())
                .map(|i| Some(config[i] == c && draw[i].is_some() && status.get(i) == Some("ok")))
                .collect();
            let own = cases.filter(&mask).unwrap();
            let x = own.column(m).unwrap().f64().unwrap().clone();
            let row = |column: &str| f64s(&df, column)[c].unwrap();
            let close = |w: f64, g: f64| (w - g).abs() <= 1e-12 * w.abs();
            assert_eq!(x.max().unwrap().to_bits(), row(&format!("{m}_worst")).to_bits());
            assert!(close(x.mean().unwrap(), row(&format!("{m}_mean"))));
            for (q, name) in [(0.05, "q5"), (0.5, "q50"), (0.95, "q95")] {
                let want = x.quantile(q, QuantileMethod::Linear).unwrap().unwrap();
                let got = row(&format!("{m}_{name}"));
                assert!(close(want, got), "{m}_{name}: {got} against {want} from the cases");
            }
            assert_eq!(row("robust_cases") as usize, x.len());
            if m == "seat_combined_peak_28hz" {
                let above = (0..x.len()).filter_map(|i| x.get(i)).filter(|&v| v > 2.6).count();
                let share = above as f64 / own.height() as f64;
                assert_eq!(row(&format!("{m}_p_exceed")).to_bits(), share.to_bits());
            }
        }
        // A scenario's own case is its sc_ column, bit for bit.
        for (j, s) in ["heavy", "light"].iter().enumerate() {
            let sc = col(&df, &format!("sc_{s}_{m}"));
            for i in (0..cases.height()).filter(|&i| draw[i].is_none() && scenario[i] == j) {
                assert_eq!(values[i].to_bits(), sc[config[i]].to_bits());
            }
        }
    }
}

/// The exceedance share of the one configuration of a study with `samples` draws.
fn exceedance(dir: &Path, samples: u64, limit: f64) -> f64 {
    let study = write(
        dir,
        &format!("mc-{samples}"),
        &format!(
            "{PLAIN}[robust]\nmetrics = [\"seat_combined_peak_28hz\"]\nexceed = {{ seat_combined_peak_28hz = {limit:?} }}\nsamples = {samples}\nseed = 3\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n[[robust.tolerance]]\nparams = \"k_s\"\nrelative = 0.1\ndistribution = \"normal\"\n[[robust.tolerance]]\nparams = \"c_s\"\nrelative = 0.2\n"
        ),
    );
    let out = dir.join(format!("mc-{samples}"));
    run(&study, &out, &["--no-plots", "--no-report"]);
    f64s(&configs(&out), "seat_combined_peak_28hz_p_exceed")[0].unwrap()
}

#[test]
fn an_exceedance_share_of_64_draws_is_within_its_binomial_error_of_4096() {
    // The limit at the reference roller's own value, so that about half the cases are
    // above it (p(1 - p) near its largest). Three binomial standard errors of each
    // estimate, sqrt(p (1 - p) / N), bound their difference (the strata only make the
    // 64-draw estimate's error smaller).
    let tmp = tempfile::tempdir().unwrap();
    let base = write(tmp.path(), "base", PLAIN);
    let out = tmp.path().join("base");
    run(&base, &out, &["--no-plots", "--no-report"]);
    let limit = f64s(&configs(&out), "seat_combined_peak_28hz")[0].unwrap();
    let (few, many) = (exceedance(tmp.path(), 64, limit), exceedance(tmp.path(), 4096, limit));
    let p = many.clamp(0.05, 0.95);
    let bound = 3.0 * ((p * (1.0 - p) / 64.0).sqrt() + (p * (1.0 - p) / 4096.0).sqrt());
    assert!(many > 0.05 && many < 0.95, "the limit is inside the spread: {many}");
    assert!((few - many).abs() <= bound, "{few} at 64 draws, {many} at 4096 (bound {bound})");
}

/// A day study with its cases kept, small chunks: many parts to kill between.
fn kept_day(dir: &Path) -> std::path::PathBuf {
    write(
        dir,
        "kept-day",
        &format!(
            "{}[[axis]]\nname = \"mount_scale\"\nlinspace = [0.4, 1.4, 12]\nscale = {{ k_c1 = 1, k_c2 = 1 }}\n[[axis]]\nname = \"seat_scale\"\nvalues = [0.6, 1.0]\nscale = {{ k_s = 1 }}\n[rank]\nby = \"a8_q95\"\n[robust]\nmetrics = [\"a8\"]\nexceed = {{ a8 = 0.5 }}\nsamples = 16\nkeep_cases = true\n[[robust.scenario]]\nname = \"heavy\"\nset = {{ m_s = 130.0 }}\n[[robust.scenario]]\nname = \"cold\"\nfactor = {{ k_c1 = 1.8, k_c2 = 1.8 }}\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n",
            day()
        ),
    )
}

#[test]
fn kill_9_and_resume_and_three_merged_shards_hold_the_same_results() {
    let tmp = tempfile::tempdir().unwrap();
    let study = kept_day(tmp.path());
    let full = tmp.path().join("full");
    run(&study, &full, &["--no-plots", "--no-report", "--chunk-size", "2"]);
    let m = Manifest::read(&full).unwrap();
    let cases = m.cases.as_ref().expect("the cases are kept");
    assert_eq!(
        (cases.len(), cases.parts.len()),
        (24 * 51, 12),
        "51 cases each (the nominal, heavy and cold scenarios, each its own and 16 draws), a part per chunk"
    );
    // Killed once two parts are listed, resumed: the same results, cases too.
    let killed = tmp.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", p(&study), "--out", p(&killed), "-q", "--chunk-size", "1", "--no-plots"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while Manifest::read(&killed).map_or(0, |m| m.configs.parts.len()) < 2 {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let m = Manifest::read(&killed).unwrap();
    assert!(!m.ranked, "killed mid-sweep");
    assert_eq!(m.configs.parts.len(), m.cases.as_ref().unwrap().parts.len(), "listed in pairs");
    let args =
        ["run", p(&study), "--out", p(&killed), "-q", "--no-plots", "--no-report", "--resume"];
    let o = cabsweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 24 configurations in chunks of one, each chunk's cases a part beside it.
    let kept = m.configs.parts.len();
    let each = format!("kept {kept} of 24 parts, computed {}", 24 - kept);
    let said = format!("configurations: {each}; robust cases: {each}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&said), "{said:?} in {err}");
    let same = |a: &Path, b: &Path| {
        let o = cabsweep(&["compare", p(a), p(b)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    };
    same(&full, &killed);
    // Three shards, merged.
    let mut dirs = Vec::new();
    for i in 0..3 {
        let dir = tmp.path().join(format!("s{i}"));
        let shard = format!("{i}/3");
        run(&study, &dir, &["--no-plots", "--no-report", "--chunk-size", "3", "--shard", &shard]);
        dirs.push(dir);
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["merge", "--out", p(&merged), "-q", "--no-plots", "--no-report"];
    args.extend(dirs.iter().map(|d| p(d)));
    let o = cabsweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same(&full, &merged);
}

#[test]
fn a_ranking_by_a_robust_statistic_is_judged_by_it_and_the_cases_hold_the_bounds() {
    // Ranked by a8_q95: the verdict of each best is on a8_q95 (not on the nominal
    // A(8)), in the summary and on stdout alike; the nominal configuration is a case
    // of its own (the scenario `nominal`, first, its own evaluation the
    // configuration's to the bit); and the share of the cases that meet every bound,
    // and that break each column's, are the counts of its kept cases (exact: a ratio
    // of two counts).
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(kept_day(tmp.path())).unwrap().replace(
        "[robust]",
        "[constraints]\nsag_c1 = { max = 0.06 }\nop_compaction_stroke_s_rms = { max = 0.013 }\n[robust]",
    );
    let study = write(tmp.path(), "judged", &text[text.find('\n').unwrap() + 1..]);
    let out = tmp.path().join("out");
    let o = cabsweep(&["run", p(&study), "--out", p(&out), "--no-plots", "--no-report"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let s = summary(&out);
    let best = &s.rankings[0].best;
    assert!(!best.is_empty());
    for c in best {
        let v = c.verdict.as_ref().expect("a verdict");
        let q95 = c.value("a8_q95").unwrap();
        assert_eq!((v.column.as_str(), v.value.to_bits()), ("a8_q95", q95.to_bits()));
        assert_eq!(v.verdict, Some(solver_core::exposure::Verdict::of(q95)));
        assert!(v.words.contains("of the cases"), "{}", v.words);
        assert_eq!(v.short == "q95: passes", q95 <= 0.5, "{v:?}");
    }
    let first = best[0].verdict.as_ref().unwrap();
    assert!(stdout.contains(&first.words), "stdout judges as the summary does:\n{stdout}");
    // `rank` too: the answer first, and each row's verdict by the same rule.
    let o = cabsweep(&["rank", p(&out), "--top", "3"]);
    let ranked = String::from_utf8_lossy(&o.stdout);
    assert!(ranked.starts_with("the baseline: A(8) "), "{ranked}");
    assert!(ranked.contains(&format!("by a8_q95: {}", first.words)), "{ranked}");
    assert!(ranked.contains(&first.short), "the verdict column: {ranked}");
    let r = s.robust.as_ref().unwrap();
    assert_eq!(r.scenarios[0].name, "nominal");
    assert_eq!(r.statistics_over, 3 * 16, "(2 scenarios + the nominal) x 16 draws");

    let df = configs(&out);
    let m = Manifest::read(&out).unwrap();
    let sources = results::store::sources(&out, &m, results::layout::Phase::Cases);
    let cases = results::store::read_sources(&sources, None).unwrap();
    let u64s = |n: &str| -> Vec<Option<u64>> {
        cases.column(n).unwrap().u64().expect("an integer index").iter().collect()
    };
    let (config, scenario, draw) = (u64s("config_id"), u64s("scenario"), u64s("draw"));
    let (a8, cfg_a8) = (f64s(&cases, "a8"), f64s(&df, "a8"));
    let (sag, stroke) = (f64s(&cases, "sag_c1"), f64s(&cases, "op_compaction_stroke_s_rms"));
    let status = cases.column("status").unwrap().str().unwrap().clone();
    for c in 0..df.height() {
        let own = (0..cases.height())
            .find(|&i| config[i] == Some(c as u64) && scenario[i] == Some(0) && draw[i].is_none())
            .expect("the nominal scenario's own case");
        assert_eq!(a8[own].map(f64::to_bits), cfg_a8[c].map(f64::to_bits), "config {c}");
        let drawn: Vec<usize> = (0..cases.height())
            .filter(|&i| config[i] == Some(c as u64) && draw[i].is_some())
            .filter(|&i| status.get(i) == Some("ok"))
            .collect();
        let n = drawn.len() as f64;
        let share = |f: &dyn Fn(usize) -> bool| drawn.iter().filter(|&&i| f(i)).count() as f64 / n;
        let sag_breaks = |i: usize| sag[i].is_none_or(|v| v > 0.06);
        let stroke_breaks = |i: usize| stroke[i].is_none_or(|v| v > 0.013);
        let row = |name: &str| f64s(&df, name)[c].unwrap();
        assert_eq!(
            row("p_feasible").to_bits(),
            share(&|i| !sag_breaks(i) && !stroke_breaks(i)).to_bits()
        );
        assert_eq!(row("sag_c1_p_break").to_bits(), share(&sag_breaks).to_bits());
        let stroke_share = share(&stroke_breaks);
        assert_eq!(row("op_compaction_stroke_s_rms_p_break").to_bits(), stroke_share.to_bits());
    }
}

#[test]
fn an_optimum_on_its_bound_says_how_many_of_its_cases_break_it() {
    // The optimum of A(8) under sag_c1 <= 0.06 sits on the bound (the mounts as soft
    // as it allows; held 1e-7 inside it). The mounts' stiffness drawn +-15 % in 16
    // strata: the sag is the load over the stiffness, so the 8 draws of the softer
    // half sag past the bound and the 8 of the stiffer half do not: exactly half of
    // the cases break it, and the run says so beside the optimum.
    let tmp = tempfile::tempdir().unwrap();
    let study = write(
        tmp.path(),
        "on-its-bound",
        &format!(
            "{}{AXIS}[rank]\nby = \"a8\"\n[constraints]\nsag_c1 = {{ max = 0.06 }}\n[robust]\nmetrics = [\"a8\"]\nsamples = 16\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n[optimize]\nobjective = \"a8\"\nstarts = 1\n",
            day()
        ),
    );
    let out = tmp.path().join("out");
    let o = cabsweep(&["run", p(&study), "--out", p(&out), "--no-plots", "--no-report"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    let b = s.optimize.as_ref().and_then(|o| o.best.as_ref()).expect("an optimum");
    assert_eq!(b.binding, ["sag_c1<=0.06"], "{b:?}");
    let half = 0.5f64.to_bits();
    assert_eq!(b.configuration.value("sag_c1_p_break").map(f64::to_bits), Some(half));
    assert_eq!(b.configuration.value("p_feasible").map(f64::to_bits), Some(half));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("its cases against the bounds: p_feasible = 50 %, sag_c1_p_break = 50 %"),
        "{stdout}"
    );
}

/// One configuration of the reference roller's day in three scenarios with `samples`
/// draws each (and the nominal scenario): 4 (1 + samples) cases.
fn one_configuration_of_many_cases(dir: &Path, samples: u64) -> std::path::PathBuf {
    write(
        dir,
        "many-cases",
        &format!(
            "{}[robust]\nmetrics = [\"a8\"]\nsamples = {samples}\n[[robust.scenario]]\nname = \"heavy\"\nset = {{ m_s = 130.0 }}\n[[robust.scenario]]\nname = \"light\"\nset = {{ m_s = 60.0 }}\n[[robust.scenario]]\nname = \"cold\"\nfactor = {{ k_c1 = 1.8, k_c2 = 1.8 }}\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n",
            day()
        ),
    )
}

#[test]
fn one_configuration_of_many_cases_finishes_soon_and_stops_at_once_on_ctrl_c() {
    // 1 configuration x 3 scenarios x 3000 draws (12004 cases of a day): the whole
    // run, its check of the cases included (a keyed sample of 128 by both routes),
    // takes about 9 s on one thread of a release build and about twice that in this
    // test build. Bound at 40 s, which a check that grows with the draws misses (all
    // 12004 by the reference route would be minutes; the former sample of 512 took
    // 27 s in a release build).
    let tmp = tempfile::tempdir().unwrap();
    let study = one_configuration_of_many_cases(tmp.path(), 3000);
    let out = tmp.path().join("out");
    let start = Instant::now();
    run(&study, &out, &["--threads", "1"]);
    assert!(start.elapsed() < Duration::from_secs(40), "{:?}", start.elapsed());
    // The statistics over the 12000 draws (each scenario's own case apart).
    assert_eq!(f64s(&configs(&out), "robust_cases"), [Some(12000.0)]);
    assert_eq!(summary(&out).verification.robust_cases, 128);
    // 30000 draws: 120004 cases, about 20 s on one thread, and a chunk of their own.
    // The first Ctrl-C stops among them within a second (it looks every 64 cases),
    // nothing written of that configuration; a resume computes it.
    let study = one_configuration_of_many_cases(tmp.path(), 30000);
    let out = tmp.path().join("many");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", p(&study), "--out", p(&out), "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while Manifest::read(&out).is_err() {
        assert!(Instant::now() < deadline, "no manifest");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    let c = format!("kill -INT {}", child.id());
    assert!(Command::new("sh").args(["-c", &c]).status().unwrap().success());
    let signalled = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(signalled.elapsed() < Duration::from_secs(1), "still running 1 s after Ctrl-C");
        std::thread::sleep(Duration::from_millis(5));
    };
    assert_eq!(status.code(), Some(130));
    let mut text = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut text).unwrap();
    assert!(text.contains("--resume"), "{text}");
    let manifest = Manifest::read(&out).unwrap();
    assert!(manifest.configs.parts.is_empty() && !manifest.complete, "nothing of it written");
}
