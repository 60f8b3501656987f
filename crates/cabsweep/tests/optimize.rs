//! `[optimize]`: the best design between the grid points, against optima known
//! otherwise (a closed form on the only active bound, a golden-section search of an
//! interior minimum), on the shipped study (never worse than the grid, a monotone
//! front), the same on one thread or two, and once for a sharded study, in the merge.

mod common;

use std::path::Path;

use common::{cabsweep, run, study_path, summary};
use results::summary::{OptimizeSummary, Optimum};

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The reference roller's day of studies/daily-exposure.toml: its drum points and
/// its three operations, for a study of its own.
fn day() -> String {
    let text = std::fs::read_to_string(study_path("daily-exposure")).unwrap();
    let from = text.find("[model]").unwrap();
    let to = text.find("[[axis]]").unwrap();
    text[from..to].to_owned()
}

fn optimize_of(dir: &Path) -> OptimizeSummary {
    summary(dir).optimize.expect("an [optimize] section")
}

fn best(o: &OptimizeSummary) -> &Optimum {
    o.best.as_ref().expect("an optimum")
}

#[test]
fn an_optimum_on_its_only_active_bound_is_where_the_sag_reaches_it() {
    // A(8) falls as the mounts soften (at the reference seat, no loss: 1.17 at 1.5x,
    // 0.345 at 0.3x), and their sag grows as 1 / s: bounded by 8 cm, the optimum
    // is the softest mounts that sag 8 cm, s* = sag(1) / 0.08, a closed form of the
    // statics (the mounts' static deflection is their load over their stiffness).
    // Tolerances: the sag on its bound within 1e-6 (it is held 1e-7 inside it), the
    // stiffness within 1e-6 of s*.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("on-the-bound.toml");
    let study = format!(
        "name = \"on-the-bound\"\n{}\n[[axis]]\nname = \"mount_scale\"\nvalues = [0.3, 0.6, 0.9, 1.2, 1.5]\nscale = {{ k_c1 = 1, k_c2 = 1 }}\n[rank]\nby = \"a8\"\n[constraints]\nsag_c1 = {{ max = 0.08 }}\n[optimize]\nobjective = \"a8\"\ntolerance = 1e-9\n",
        day()
    );
    std::fs::write(&file, study).unwrap();
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots", "--no-report"]);
    let s = summary(&out);
    let o = s.optimize.as_ref().unwrap();
    let b = best(o);
    assert!(b.feasible && b.converged, "{b:?}");
    let sag1 = s.baseline.value("sag_c1").unwrap();
    let expected = sag1 / 0.08;
    let scale = b.variables["mount_scale"];
    assert!((scale / expected - 1.0).abs() < 1e-6, "mount_scale {scale}, closed form {expected}");
    let sag = b.configuration.value("sag_c1").unwrap();
    assert!(sag <= 0.08 && (sag - 0.08).abs() < 1e-6 * 0.08, "sag {sag}");
    assert_eq!(b.binding, ["sag_c1<=0.08"]);
    // `rank --optimum --format toml`: the optimum as a [model.params] block, read
    // back by the study parser to its parameters exactly (it is to be entered again).
    let o = cabsweep(&["rank", p(&out), "--optimum", "--format", "toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let block = String::from_utf8_lossy(&o.stdout).into_owned();
    let drum = "[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n";
    let again = study_spec::Study::from_toml(
        &format!("name = \"again\"\n[model]\npreset = \"reference\"\n{block}{drum}"),
        "again.toml",
    )
    .unwrap_or_else(|e| panic!("{e}\n{block}"));
    let study = study_spec::Study::load(&file).unwrap();
    let want = study.optimize.as_ref().unwrap().params(&study, &[scale]);
    for q in solver_core::Param::ALL {
        assert_eq!(again.base.get(q).to_bits(), want.get(q).to_bits(), "{q} in\n{block}");
    }
}

#[test]
fn an_interior_optimum_equals_a_golden_section_search_of_the_same_column() {
    // The mounts' loss factor at 1.5x their stiffness: A(8) falls from 1.17 at eta 0
    // to a minimum near 1.4 and rises again (measured on a 0.05 grid). A golden-section
    // search of A(8) in eta (the sweep's route, to 1e-10 in eta) against the
    // optimisation's: the minimum to 1e-9 of its value, its eta to 1e-3 (a flat
    // minimum: A(8) changes by 1e-7 within 1e-3 of it).
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("interior.toml");
    let study = day().replace("[model.params]\n", "[model.params]\nk_c1 = 1.95e5\nk_c2 = 1.95e5\n");
    let study = format!(
        "name = \"interior\"\n{study}\n[rank]\nby = \"a8\"\n[optimize]\nobjective = \"a8\"\ntolerance = 1e-10\nstarts = 1\n[[optimize.variable]]\nname = \"loss\"\nrange = [0.5, 1.7]\nset = [\"eta_c1\", \"eta_c2\"]\n"
    );
    std::fs::write(&file, &study).unwrap();
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots", "--no-report"]);
    let o = optimize_of(&out);
    let b = best(&o);
    let (eta, a8) = (b.variables["loss"], b.configuration.value("a8").unwrap());

    let s = study_spec::Study::from_toml(&study, "interior.toml").unwrap();
    let mut scratch = solver_core::fast::Scratch::default();
    let mut f = |eta: f64| {
        let mut params = s.base;
        (params.eta_c1, params.eta_c2) = (eta, eta);
        let model = solver_core::Model::new(params).unwrap();
        let m = solver_core::fast::evaluate(&model, &s.excitation, &mut scratch).unwrap();
        study_spec::Metric::A8.of(&m, 0).unwrap()
    };
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.5, 1.7);
    while hi - lo > 1e-10 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(x1) < f(x2) { hi = x2 } else { lo = x1 }
    }
    let golden = 0.5 * (lo + hi);
    let min = f(golden);
    assert!((1.2..1.6).contains(&golden), "an interior minimum: {golden}");
    assert!((a8 / min - 1.0).abs() < 1e-9, "a8 {a8} against {min}");
    assert!((eta - golden).abs() < 1e-3, "eta {eta} against {golden}");
}

#[test]
fn the_shipped_optimisation_beats_the_grid_its_front_is_monotone_and_threads_do_not_matter() {
    let tmp = tempfile::tempdir().unwrap();
    let study = study_path("what-it-takes");
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    run(&study, &one, &["--no-plots", "--no-report", "--threads", "1"]);
    run(&study, &two, &["--threads", "2"]);
    let o = optimize_of(&two);
    let b = best(&o);
    assert!(b.feasible && b.converged && o.unconverged == 0, "{b:?}");
    // Never worse than a feasible point of the grid, which the searches start from.
    let df = results::reader::configs(&two).unwrap();
    let a8 = df.column("a8").unwrap().f64().unwrap().clone();
    let feasible = df.column("feasible").unwrap().bool().unwrap().clone();
    let grid = (0..df.height())
        .filter(|&i| feasible.get(i) == Some(true))
        .filter_map(|i| a8.get(i))
        .fold(f64::INFINITY, f64::min);
    let optimum = b.configuration.value("a8").unwrap();
    assert!(optimum <= grid, "{optimum} against the grid's {grid}");
    assert_eq!(o.grid_best.as_ref().and_then(|g| g.value("a8")), Some(grid));
    // The front: monotone as the sag relaxes, each point at least the grid's under it.
    let front = o.front.as_ref().unwrap();
    assert!(front.monotone);
    let values: Vec<f64> = front
        .points
        .iter()
        .map(|p| p.optimum.as_ref().unwrap().configuration.value("a8").unwrap())
        .collect();
    for (w, pt) in values.windows(2).zip(&front.points) {
        assert!(w[1] <= w[0] * (1.0 + 1e-6), "{values:?}");
        assert!(w[0] <= pt.grid_best.unwrap_or(f64::INFINITY), "{pt:?}");
    }
    assert!(front.target.as_ref().unwrap().reached_at.is_some());
    // One thread or two: the same evaluations and optima, bit for bit.
    let o = cabsweep(&["compare", p(&one), p(&two)]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    // The report says what it takes, and draws the trade-off.
    let html = std::fs::read_to_string(two.join("report.html")).unwrap();
    assert!(html.contains("id=\"optimize\"") && html.contains("<figure id=\"fig-trade-off\""));
    assert!(html.contains("must be allowed up to"), "the sentence a reviewer reads");
}

#[test]
fn a_sharded_study_is_optimised_once_in_the_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let study = study_path("what-it-takes");
    let whole = tmp.path().join("whole");
    run(&study, &whole, &["--no-plots", "--no-report"]);
    let merged =
        common::sharded_and_merged(&study, tmp.path(), "64", &["--no-plots"], &["--no-plots"]);
    for shard in ["s0", "s1"] {
        let d = tmp.path().join(shard);
        assert!(summary(&d).optimize.is_none() && !d.join("optimum.parquet").exists(), "{shard}");
    }
    let o = cabsweep(&["compare", p(&whole), p(&merged)]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    // rank lists the optima.
    let o = cabsweep(&["rank", p(&merged), "--optimum"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("seat_damping") && text.contains("sag_c1<=0.06"), "{text}");
}

#[test]
fn a_bound_on_the_objective_does_not_move_the_front_s_crossing() {
    // The front traces A(8) against the mounts' sag; a bound a8 <= 0.5 in
    // [constraints] must not cut it: the front's searches leave the objective's own
    // bound out, so the crossing of 0.5 is interpolated between the same two points
    // as without the bound (the same searches: equal to the bit), and a point above
    // 0.5 says it breaks the bound. Below the sag the stiffest mounts of the range
    // give (0.0498 m / 1.5 = 0.0332 m) no design is feasible, and the point says why:
    // its closest design sags that much (1e-6 relative: the search ends within its
    // tolerance of the range's end).
    let tmp = tempfile::tempdir().unwrap();
    let study = |name: &str, bound: &str| {
        let file = tmp.path().join(format!("{name}.toml"));
        let text = format!(
            "name = \"{name}\"\n{}\n[[axis]]\nname = \"mount_scale\"\nvalues = [0.3, 0.6, 0.9, 1.2, 1.5]\nscale = {{ k_c1 = 1, k_c2 = 1 }}\n[[axis]]\nname = \"seat_damping\"\nvalues = [400.0, 1500.0]\nset = \"c_s\"\n[rank]\nby = \"a8\"\n[constraints]\nsag_s = {{ max = 0.11 }}\n{bound}\n[optimize]\nobjective = \"a8\"\nstarts = 2\n[optimize.front]\nbound = [\"sag_c1\"]\nvalues = [0.03, 0.06, 0.09, 0.12, 0.15]\n",
            day()
        );
        std::fs::write(&file, text).unwrap();
        let out = tmp.path().join(name);
        run(&file, &out, &["--no-plots", "--no-report"]);
        optimize_of(&out).front.expect("a front")
    };
    let free = study("free", "");
    let bounded = study("bounded", "a8 = { max = 0.5 }");
    let objective = |f: &results::summary::TradeOff| -> Vec<Option<u64>> {
        f.points
            .iter()
            .map(|p| {
                let o = p.optimum.as_ref().filter(|o| o.feasible)?;
                o.configuration.value("a8").map(f64::to_bits)
            })
            .collect()
    };
    assert_eq!(objective(&free), objective(&bounded), "the same front with the bound");
    let (a, b) = (free.target.unwrap(), bounded.target.unwrap());
    let at = b.reached_at.expect("a crossing between two feasible points");
    assert_eq!(a.reached_at.map(f64::to_bits), Some(at.to_bits()));
    let above: Vec<&results::summary::FrontPoint> = bounded
        .points
        .iter()
        .filter(|p| p.optimum.as_ref().is_some_and(|o| o.feasible))
        .filter(|p| p.optimum.as_ref().unwrap().configuration.value("a8").unwrap() > 0.5)
        .collect();
    assert!(!above.is_empty(), "a point above 0.5, so the bound would have cut the front");
    for p in &above {
        assert_eq!(p.breaks_objective_bounds, ["a8<=0.5"], "{p:?}");
        assert!(p.value < at, "the crossing is past every point above 0.5");
    }
    let tightest = &bounded.points[0];
    let o = tightest.optimum.as_ref().expect("the closest design");
    assert!(!o.feasible);
    let sag = o.broken.iter().find(|b| b.bound == "sag_c1<=0.03").expect("it breaks the sag");
    let stiffest = summary(&tmp.path().join("bounded")).baseline.value("sag_c1").unwrap() / 1.5;
    assert!((sag.value / stiffest - 1.0).abs() < 1e-6, "{} against {stiffest}", sag.value);
}

#[test]
fn a_finish_cut_short_replays_the_searches_whose_parts_it_listed() {
    // A finish that did not end (its manifest neither ranked nor complete) is run
    // again by --resume: the searches whose parts are listed and whole are replayed
    // from them, a damaged one is searched again, and either way the folder holds
    // what the uninterrupted run wrote (`compare`: exit 0, the numbers to the bit).
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("replay.toml");
    let study = format!(
        "name = \"replay\"\n{}\n[[axis]]\nname = \"mount_scale\"\nvalues = [0.3, 0.9, 1.5]\nscale = {{ k_c1 = 1, k_c2 = 1 }}\n[rank]\nby = \"a8\"\n[constraints]\nsag_c1 = {{ max = 0.08 }}\n[optimize]\nobjective = \"a8\"\nstarts = 2\n",
        day()
    );
    std::fs::write(&file, study).unwrap();
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    run(&file, &whole, &["--no-plots", "--no-report"]);
    run(&file, &cut, &["--no-plots", "--no-report"]);
    let searches = common::unfinish(&cut)["optimize"]["parts"].as_array().unwrap().len();
    // Two starts and the relaxation of the binding sag bound.
    assert_eq!(searches, 3);
    let resume = |dir: &Path| {
        let o =
            cabsweep(&["run", p(&file), "--out", p(dir), "--resume", "--no-plots", "--no-report"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let said = resume(&cut);
    assert!(said.contains("3 of 3 optimisation searches replayed"), "{said}");
    let same = |dir: &Path| {
        let o = cabsweep(&["compare", p(&whole), p(dir)]);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
        let (a, b) = (optimize_of(&whole), optimize_of(dir));
        assert_eq!(a.best, b.best);
        assert_eq!(
            (a.searches, a.evaluations, a.relaxations),
            (b.searches, b.evaluations, b.relaxations)
        );
    };
    same(&cut);
    // A part damaged: dropped on resume, its search run again; the others replayed.
    common::unfinish(&cut);
    let part = std::fs::read_dir(cut.join("optimize-evaluations")).unwrap().next().unwrap();
    std::fs::write(part.unwrap().path(), b"not parquet").unwrap();
    let said = resume(&cut);
    assert!(said.contains("2 of 3 optimisation searches replayed"), "{said}");
    same(&cut);
}
