//! "Did you mean": the known names closest to an unknown one, by edit distance.
//!
//! The distance is the optimal string alignment distance (Damerau-Levenshtein with
//! each substring edited at most once): insertions, deletions, substitutions and
//! transpositions of two adjacent characters each cost 1, so `sga_c1` is one edit
//! from `sag_c1`. A name is suggested when it is within `max(2, len / 3)` edits of
//! the one written (`len` in characters); of several at the least distance, those
//! sharing the longest prefix with it; none when more than [`MAX_SUGGESTED`] remain
//! (`l8` is as close to `l1` as to `l7`: no suggestion is better than a guess).

/// The most names one suggestion offers.
pub(crate) const MAX_SUGGESTED: usize = 3;

/// The optimal string alignment distance between `a` and `b`, by characters.
pub(crate) fn distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    // Three rows of the dynamic programme: i - 2, i - 1 and i.
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur: Vec<usize> = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (prev[j - 1] + cost).min(prev[j] + 1).min(cur[j - 1] + 1);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(before[j - 2] + 1);
            }
            cur[j] = d;
        }
        std::mem::swap(&mut before, &mut prev);
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The farthest a known name may be from `name` to be suggested: `max(2, len / 3)`.
fn reach(name: &str) -> usize {
    (name.chars().count() / 3).max(2)
}

/// The characters `a` and `b` begin with in common.
fn common_prefix(a: &str, b: &str) -> usize {
    a.chars().zip(b.chars()).take_while(|(x, y)| x == y).count()
}

/// The names of `known` to suggest for `name` (see the module's rule), in the order
/// `known` gives them, each once; empty when none is close or too many are.
pub(crate) fn closest<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut seen: Vec<&str> = Vec::new();
    let mut best: Vec<(usize, usize, &str)> = Vec::new();
    for k in known {
        if seen.contains(&k) {
            continue;
        }
        seen.push(k);
        let d = distance(name, k);
        if d <= reach(name) {
            best.push((d, common_prefix(name, k), k));
        }
    }
    let Some(&(d, _, _)) = best.iter().min_by_key(|(d, ..)| *d) else { return Vec::new() };
    best.retain(|b| b.0 == d);
    let longest = best.iter().map(|b| b.1).max().unwrap_or(0);
    best.retain(|b| b.1 == longest);
    if best.len() > MAX_SUGGESTED {
        return Vec::new();
    }
    best.into_iter().map(|(.., k)| k).collect()
}

/// `did you mean "k_c1"?` (`"k_c1" or "k_c2"`, `"a", "b" or "c"`) for `name` among
/// `known`, or `None` when no name is close ([`closest`]).
pub(crate) fn did_you_mean<'a>(
    name: &str,
    known: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let names: Vec<String> = closest(name, known).iter().map(|k| format!("{k:?}")).collect();
    let (last, rest) = names.split_last()?;
    let text =
        if rest.is_empty() { last.clone() } else { format!("{} or {last}", rest.join(", ")) };
    Some(format!("did you mean {text}?"))
}

/// The reason an unknown name is refused: `{head}; did you mean "x"? ({list})`, or
/// `{head}; {list}` when no known name is close (`list` may be empty: then the
/// suggestion alone, or the head alone).
pub(crate) fn unknown<'a>(
    head: &str,
    name: &str,
    known: impl IntoIterator<Item = &'a str>,
    list: &str,
) -> String {
    match (did_you_mean(name, known), list.is_empty()) {
        (Some(s), false) => format!("{head}; {s} ({list})"),
        (Some(s), true) => format!("{head}; {s}"),
        (None, false) => format!("{head}; {list}"),
        (None, true) => head.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Levenshtein distance by the textbook recurrence, full matrix: an
    /// independent reference for the strings without adjacent transpositions.
    fn levenshtein(a: &str, b: &str) -> usize {
        let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
        let mut m = vec![vec![0; b.len() + 1]; a.len() + 1];
        for (i, row) in m.iter_mut().enumerate() {
            row[0] = i;
        }
        for j in 0..=b.len() {
            m[0][j] = j;
        }
        for i in 1..=a.len() {
            for j in 1..=b.len() {
                let sub = m[i - 1][j - 1] + usize::from(a[i - 1] != b[j - 1]);
                m[i][j] = sub.min(m[i - 1][j] + 1).min(m[i][j - 1] + 1);
            }
        }
        m[a.len()][b.len()]
    }

    #[test]
    fn distances_of_known_pairs() {
        // Worked by hand: kitten -> sitting is the classic 3 (two substitutions and
        // an insertion); a transposition costs 1, not Levenshtein's 2; the empty
        // string is as far as the other's length; OSA is not a metric: "ca" -> "abc"
        // is 3 (it may not edit the transposed pair again), where Damerau's is 2.
        for (a, b, d) in [
            ("kitten", "sitting", 3),
            ("sga_c1", "sag_c1", 1),
            ("ks", "k_s", 1),
            ("", "k_c1", 4),
            ("k_c1", "", 4),
            ("k_c1", "k_c1", 0),
            ("ca", "abc", 3),
            ("mc", "cm", 1),
        ] {
            assert_eq!(distance(a, b), d, "{a} -> {b}");
            assert_eq!(distance(b, a), d, "{b} -> {a}: symmetric");
        }
        // Without adjacent transpositions it is Levenshtein's, over every pair of
        // the parameter names (no two of which are a transposition apart).
        let names: Vec<&str> = solver_core::Param::ALL.iter().map(|p| p.name()).collect();
        for a in &names {
            for b in &names {
                let swapped = a.len() == b.len()
                    && a.chars().zip(b.chars()).filter(|(x, y)| x != y).count() == 2
                    && distance(a, b) == 1;
                if !swapped {
                    assert_eq!(distance(a, b), levenshtein(a, b), "{a} -> {b}");
                }
            }
        }
    }

    #[test]
    fn suggestions_follow_the_rule() {
        let params: Vec<&str> = solver_core::Param::ALL.iter().map(|p| p.name()).collect();
        let p = || params.iter().copied();
        // One closest name.
        assert_eq!(closest("ks", p()), ["k_s"]);
        assert_eq!(closest("eta_c", p()), ["eta_c1", "eta_c2"]);
        // k_s, k_d, k_t are one edit from k_c too; the two that begin with it win.
        assert_eq!(closest("k_c", p()), ["k_c1", "k_c2"]);
        assert_eq!(closest("m_driver", p()), Vec::<&str>::new(), "nothing within 2");
        // l8: l1 .. l7 are all one edit away, none nearer: no guess.
        assert_eq!(closest("l8", p()), Vec::<&str>::new());
        // The reach grows with the name: 7 edits for a 21-character name.
        let metrics = ["seat_combined_peak", "seat_peak_acc"];
        assert_eq!(closest("seat_combined_peak_28hz", metrics), ["seat_combined_peak"]);
        assert_eq!(closest("seat_combined_pk", metrics), ["seat_combined_peak"]);
        assert_eq!(did_you_mean("k_c", p()).as_deref(), Some(r#"did you mean "k_c1" or "k_c2"?"#));
        assert_eq!(did_you_mean("ks", p()).as_deref(), Some(r#"did you mean "k_s"?"#));
        assert_eq!(did_you_mean("zzz", p()), None);
        assert_eq!(
            unknown(r#"unknown parameter "ks""#, "ks", p(), "the parameters are ..."),
            r#"unknown parameter "ks"; did you mean "k_s"? (the parameters are ...)"#
        );
        assert_eq!(
            unknown(r#"unknown parameter "zzz""#, "zzz", p(), "the parameters are ..."),
            r#"unknown parameter "zzz"; the parameters are ..."#
        );
    }
}
