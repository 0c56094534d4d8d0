//! Names that are almost right: the "did you mean" hint of every unknown-name error.
//!
//! One rule everywhere (manifest keys, state and task types, joints, datastore entries,
//! robot modules): compare case-insensitively by [`edit_distance`], and suggest the closest
//! candidate only if it is a plausible typo, at most `max(2, len / 3)` edits away.

/// The candidate closest to `name` by [`edit_distance`] (case-insensitive), if close enough
/// to be a plausible typo: at most `max(2, len / 3)` edits, `len` counted in chars of
/// `name`. Of equally close candidates the first wins, so sorted input gives a stable hint.
pub fn closest_name<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let lower = name.to_lowercase();
    let limit = (name.chars().count() / 3).max(2);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(&lower, &c.to_lowercase());
        // Strict `<` keeps the first of equally close candidates.
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

/// Edit distance over chars counting an adjacent swap as one edit (optimal string
/// alignment): typed names go wrong by swaps ("Scirpt") as often as by a wrong letter.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    // d[i * w + j] = distance between a[..i] and b[..j].
    let mut d: Vec<usize> = vec![0; (a.len() + 1) * w];
    for i in 0..=a.len() {
        d[i * w] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(w) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[(i - 1) * w + j] + 1)
                .min(d[i * w + j - 1] + 1)
                .min(d[(i - 1) * w + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[(i - 2) * w + j - 2] + 1);
            }
            d[i * w + j] = best;
        }
    }
    d[a.len() * w + b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_inserts_deletes_substitutions_and_swaps() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("pause", "pause"), 0);
        // k→s, e→i, +g: the textbook 3.
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        // One adjacent swap is one edit (plain Levenshtein would say 2).
        assert_eq!(edit_distance("scirpt", "script"), 1);
        // Counted in chars, not bytes: "δ" is 2 bytes but one substitution.
        assert_eq!(edit_distance("aδc", "abc"), 1);
        // Case counts here; `closest_name` lowers both sides.
        assert_eq!(edit_distance("Nao", "nao"), 1);
    }

    #[test]
    fn closest_name_suggests_typos_only() {
        assert_eq!(
            closest_name("Pase", ["Meta", "Pause", "Parallel"]),
            Some("Pause".into())
        );
        // Case-insensitive: "NAOO" is one deletion from "nao".
        assert_eq!(
            closest_name("NAOO", ["human", "nao", "pepper"]),
            Some("nao".into())
        );
        // 6 chars allow max(2, 6 / 3) = 2 edits; "Xyzzyq" is 5 from "Pause": no hint.
        assert_eq!(closest_name("Xyzzyq", ["Meta", "Pause"]), None);
        assert_eq!(closest_name("anything", std::iter::empty()), None);
        // 12 chars allow 4 edits: "LShoulderPch" is 2 from "LShoulderPitch".
        assert_eq!(
            closest_name("LShoulderPch", ["LShoulderPitch", "RShoulderPitch"]),
            Some("LShoulderPitch".into())
        );
    }

    #[test]
    fn closest_name_keeps_the_first_of_equally_close_candidates() {
        // "cat" is one substitution from both "bat" and "cut".
        assert_eq!(closest_name("cat", ["bat", "cut"]), Some("bat".into()));
        assert_eq!(closest_name("cat", ["cut", "bat"]), Some("cut".into()));
        // A closer candidate later in the list still wins.
        assert_eq!(
            closest_name("cat", ["bat", "cat", "cut"]),
            Some("cat".into())
        );
    }
}
