//! The study hash against every field of the study file: each study below is
//! varied one leaf value at a time (every number, flag, string and array element
//! the raw study holds, found by walking its TOML, so a new field of a section is
//! covered as soon as a study here writes it), and every variant that is still a
//! valid study must hash differently, except where the field is one that does not
//! change the results (the description, the output folder).

use study_spec::Study;
use toml::Value;

/// Studies that between them write every section and field of the format.
const STUDIES: [&str; 4] = [
    r#"
name = "everything"
description = "a grid with a day, bounds, robust cases and a search"
[model]
preset = "reference"
[model.params]
h_s = 0.8
eta_c1 = 0.1
[road]
amplitude = 0.01
band = [0.1, 10.0]
[[drum]]
frequency = 28.0
amplitude = 1.9e-3
[[drum]]
frequency = 35.0
eccentric_moment = 3.48
drum_mass = 3870.0
[[operation]]
name = "compaction"
speed_kmh = 4.0
road = "D"
direction = "drum_first"
drum = "28hz"
hours = 5.0
[[operation]]
name = "transport"
speed_kmh = 11.0
gd0 = 6.4e-5
waviness = 2.5
hours = 1.0
[[axis]]
name = "mount_scale"
values = [0.6, 1.0, 1.4]
scale = { k_c1 = 1, k_c2 = 1 }
[[axis]]
name = "seat_damping"
linspace = [300.0, 900.0, 3]
set = "c_s"
[[axis]]
name = "seat_stiffness"
logspace = [8e3, 2e4, 2]
set = ["k_s"]
[rank]
by = "a8"
order = "asc"
top = 5
pareto = ["seat_combined_peak", "cab_pitch_combined_peak"]
[output]
dir = "results/everything"
curves_top = 2
[constraints]
sag_c1 = { max = 0.06 }
sag_s = { min = 0.001, max = 0.2 }
[robust]
metrics = ["a8", "sag_s"]
quantiles = [0.5, 0.9]
exceed = { a8 = 0.5 }
samples = 4
seed = 3
keep_cases = false
nominal = true
[[robust.scenario]]
name = "heavy"
set = { m_s = 130.0 }
factor = { k_d = 0.8 }
[[robust.tolerance]]
params = ["k_c1", "k_c2"]
relative = 0.15
distribution = "uniform"
[optimize]
objective = "a8"
order = "asc"
starts = 2
max_evaluations = 100
tolerance = 1e-5
[[optimize.variable]]
name = "mount_scale"
range = [0.3, 1.5]
scale = { k_c1 = 1, k_c2 = 1 }
[[optimize.variable]]
name = "mount_eta"
range = [0.01, 0.3]
set = ["eta_c1", "eta_c2"]
log = true
[optimize.front]
bound = ["sag_c1", "sag_c2"]
values = [0.04, 0.08]
"#,
    r#"
name = "sampled"
[[drum]]
frequency = 28.0
amplitude = 1.9e-3
[[axis]]
name = "mount_scale"
linspace = [0.5, 1.5, 2]
scale = { k_c1 = 1, k_c2 = 1 }
[sampling]
method = "lhs"
samples = 64
seed = 7
[sensitivity]
method = "sobol"
params = ["m_s", "k_s"]
spread = 0.3
ranges = { c_s = [300.0, 900.0] }
metrics = ["seat_combined_peak"]
samples = 64
bootstrap = 20
confidence = 0.9
seed = 1
"#,
    r#"
name = "elasticities"
[[drum]]
frequency = 28.0
amplitude = 1.9e-3
[sensitivity]
method = "oat"
step = 1e-3
params = ["k_s", "c_s"]
"#,
    r#"
name = "measured"
[[drum]]
frequency = 28.0
amplitude = 1.9e-3
[[operation]]
name = "compaction"
speed_kmh = 4.0
road = "D"
drum = "28hz"
hours = 5.0
[[operation]]
name = "finishing"
speed_kmh = 5.0
road = "C"
hours = 1.0
[[measurement]]
name = "seat"
kind = "record"
file = "measured/seat.csv"
operation = "compaction"
channels = ["seat_z", "seat_x"]
band = [0.5, 80.0]
resolution = 0.05
weight = 1.0
[[measurement]]
name = "psd"
kind = "spectrum"
file = "measured/psd.csv"
operation = "compaction"
[[measurement]]
name = "sweep"
kind = "transmissibility"
file = "measured/t.csv"
input = "drum"
output = "seat"
reference = "cab"
band = [2.0, 60.0]
[[measurement]]
name = "impact"
kind = "modes"
file = "measured/modes.csv"
[calibrate]
starts = 8
seed = 1
max_evaluations = 2000
[[calibrate.parameter]]
name = "k_c1"
range = [4.0e4, 4.0e5]
log = true
[[calibrate.parameter]]
name = "c_s"
range = [100.0, 2000.0]
"#,
];

/// Fields whose value does not change the results, by their path in the file.
const NOT_IN_THE_HASH: [&str; 2] = ["description", "output.dir"];

/// Other values a string leaf may take (the first that keeps the study valid and
/// differs is used): the words of the format's enumerations and a few columns.
const STRINGS: [&str; 22] = [
    "finishing",
    "road",
    "cab",
    "body",
    "cab_pitch",
    "k_c2",
    "desc",
    "asc",
    "normal",
    "uniform",
    "tire_first",
    "drum_first",
    "sobol",
    "lhs",
    "C",
    "E",
    "35hz",
    "seat_combined_peak",
    "sag_c2",
    "cab_pitch_combined_peak",
    "k_d",
    "c_c1",
];

/// Each leaf of `v` with its path.
fn leaves(v: &Value, path: String, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                leaves(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{path}[{i}]"), out);
            }
        }
        leaf => out.push((path, leaf.clone())),
    }
}

/// `root` with the leaf at `path` replaced by `new`.
fn with(root: &Value, path: &str, new: Value) -> Value {
    let mut root = root.clone();
    let mut at = &mut root;
    for part in path.split('.') {
        let (key, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        at = at.get_mut(key).expect("the path exists");
        for i in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            at = at.get_mut(i.parse::<usize>().unwrap()).expect("the index exists");
        }
    }
    *at = new;
    root
}

/// The values a leaf is varied to, in order of preference.
fn variants(leaf: &Value) -> Vec<Value> {
    match leaf {
        Value::Integer(n) => vec![Value::Integer(n + 1), Value::Integer(n - 1)],
        Value::Float(x) => {
            vec![Value::Float(x * 1.1), Value::Float(x * 0.9), Value::Float(x + 0.01)]
        }
        Value::Boolean(b) => vec![Value::Boolean(!b)],
        Value::String(s) => std::iter::once(format!("{s}b"))
            .chain(STRINGS.iter().map(|&w| w.to_owned()))
            .filter(|w| w != s)
            .map(Value::String)
            .collect(),
        other => panic!("a leaf of another kind: {other:?}"),
    }
}

#[test]
fn every_field_of_every_section_changes_the_hash() {
    for text in STUDIES {
        let root: Value = toml::from_str(text).unwrap();
        let base = Study::from_toml(text, "s.toml").unwrap_or_else(|e| panic!("{e}"));
        let hash = base.hash();
        let mut found = Vec::new();
        leaves(&root, String::new(), &mut found);
        let mut unvaried = Vec::new();
        let mut varied = 0;
        for (path, leaf) in &found {
            let study = variants(leaf).into_iter().find_map(|v| {
                let varied = toml::to_string(&with(&root, path, v)).unwrap();
                Study::from_toml(&varied, "s.toml").ok()
            });
            let Some(study) = study else {
                unvaried.push(path.clone());
                continue;
            };
            varied += 1;
            let exempt = NOT_IN_THE_HASH.contains(&path.as_str());
            assert_eq!(study.hash() == hash, exempt, "{}: changing {path}", base.name);
        }
        // Each leaf a valid study can change is changed; the few no variant keeps
        // valid are printed (a sampled study's grid axis is only its range; a
        // measurement's kind, whose fields are the kind's, and the operation a
        // measurement names).
        println!("{}: {varied} fields varied; not varied: {unvaried:?}", base.name);
        assert!(varied >= found.len() * 8 / 10, "{}: only {varied} of {}", base.name, found.len());
    }
}
