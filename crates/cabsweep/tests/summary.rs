//! summary.json as a type: written and read back the same for every shipped study;
//! `compare` tells one ulp apart and names where.

mod common;

use std::path::Path;

use common::{cabsweep, repo, run};
use polars::prelude::*;
use results::manifest::Manifest;
use results::store::{part_path, read_part};
use results::summary::Summary;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn every_shipped_study_writes_a_summary_that_reads_back_as_itself() {
    // The small studies whole; the overnight ones as one shard of many (the shard's
    // summary has every section but the sensitivity analysis, which baseline-elasticities
    // and the Sobol test data cover). The summary, read back, equals itself written
    // again (serde's round trip), and its file is that serialisation, byte for byte.
    let tmp = tempfile::tempdir().unwrap();
    let mut studies: Vec<_> = std::fs::read_dir(repo().join("studies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    studies.push(repo().join("crates/cabsweep/tests/data/sobol-small.toml"));
    studies.sort();
    for study in &studies {
        let name = study.file_stem().unwrap().to_str().unwrap();
        let out = tmp.path().join(name);
        let big = ["overnight", "speed", "robust"].iter().any(|b| name.starts_with(b));
        let shard: &[&str] = if big { &["--shard", "3/4000"] } else { &[] };
        run(study, &out, &[&["--no-plots", "--no-report"], shard].concat());
        let s = Summary::read(&out).unwrap_or_else(|e| panic!("{name}: {e}"));
        let text = serde_json::to_string_pretty(&s).unwrap();
        let back: Summary = serde_json::from_str(&text).unwrap();
        if back != s {
            let again = serde_json::to_string_pretty(&back).unwrap();
            let first = text.lines().zip(again.lines()).find(|(a, b)| a != b);
            panic!("{name}: the summary read back differs: {first:?}");
        }
        let file = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert_eq!(file.trim_end(), text, "{name}: the file is the type's serialisation");
        assert_eq!(s.format, results::summary::FORMAT);
        assert_eq!(s.study, name);
    }
}

#[test]
fn compare_finds_one_ulp_and_names_its_column_and_row_and_cannot_read_is_2() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let flags = ["--no-plots", "--no-report", "--chunk-size", "64"];
    run(&repo().join("studies/seat-tuning.toml"), &a, &flags);
    // b: a copy, every file as it is.
    let copy = |from: &Path, to: &Path| {
        let status = std::process::Command::new("cp").arg("-r").arg(from).arg(to).status();
        assert!(status.unwrap().success());
    };
    copy(&a, &b);
    let o = cabsweep(&["compare", p(&a), p(&b)]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));

    // One float of one row of the second part, one ulp up, written back as the writer
    // writes parts.
    let m = Manifest::read(&b).unwrap();
    let part = &m.configs.parts[1];
    let path = part_path(&b, results::layout::Phase::Configs, part);
    let mut df = read_part(&path, None).unwrap();
    let row = 5usize;
    let column = "seat_combined_peak_28hz";
    let values: Vec<Option<f64>> = df.column(column).unwrap().f64().unwrap().iter().collect();
    let mut changed = values.clone();
    changed[row] = changed[row].map(|v| f64::from_bits(v.to_bits() + 1));
    df.with_column(Column::new(column.into(), changed)).unwrap();
    let mut f = std::fs::File::create(&path).unwrap();
    results::writer::write_parquet(&mut f, &mut df).unwrap();
    drop(f);
    // The manifest holds the new part's digest, as the run that wrote it would have:
    // compare reads it as results, and finds what differs in them.
    let manifest = b.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    let digest = results::store::digest(&std::fs::read(&path).unwrap());
    m["configs"]["parts"][1]["digest"] = digest.into();
    std::fs::write(&manifest, m.to_string()).unwrap();
    let o = cabsweep(&["compare", p(&a), p(&b)]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let id = part.first_id + row as u64;
    let at = format!("column `{column}` differs at row {} (config_id {id})", id);
    assert!(out.contains(&at), "{out}");

    // A folder that is not one: 2, naming it.
    let none = tmp.path().join("none");
    let o = cabsweep(&["compare", p(&a), p(&none)]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none"));
}

#[test]
fn a_summary_of_another_format_or_shape_is_refused_naming_the_formats() {
    // The summary of seat-tuning rewritten with another `format` (its digest in the
    // manifest updated, so that the digest passes and the format is what is
    // checked), then without one, then with an unknown field: each refused, the
    // format ones naming what was found and what this build reads, and `report`
    // exits 1 on it (an incompatible folder). The file as written reads back.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    run(&repo().join("studies/seat-tuning.toml"), &out, &["--no-plots", "--no-report"]);
    assert!(Summary::read(&out).is_ok());
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rewrite = |json: &serde_json::Value| {
        let bytes = serde_json::to_string_pretty(json).unwrap();
        std::fs::write(out.join("summary.json"), &bytes).unwrap();
        let mut m = Manifest::read(&out).unwrap();
        m.tables.insert("summary.json".to_owned(), results::store::digest(bytes.as_bytes()));
        std::fs::write(out.join("manifest.json"), serde_json::to_string_pretty(&m).unwrap())
            .unwrap();
    };
    let next = results::summary::FORMAT + 1;
    json["format"] = next.into();
    rewrite(&json);
    let e = Summary::read(&out).unwrap_err().to_string();
    let expected =
        format!("is in format {next}, this cabsweep reads format {}", results::summary::FORMAT);
    assert!(e.contains(&expected) && e.contains("--resume"), "{e}");
    let o = cabsweep(&["report", p(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains(&expected));
    json.as_object_mut().unwrap().remove("format");
    rewrite(&json);
    let e = Summary::read(&out).unwrap_err().to_string();
    assert!(e.contains("is in format 1"), "{e}");
    json["format"] = results::summary::FORMAT.into();
    json["a_section_of_another_build"] = serde_json::json!({});
    rewrite(&json);
    let e = Summary::read(&out).unwrap_err().to_string();
    assert!(e.contains("a_section_of_another_build"), "{e}");
}
