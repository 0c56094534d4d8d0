//! Picking signals by name: globs, and close matches for a name that matches nothing.

/// True when `name` matches `pattern`, where `*` stands for any run of characters
/// (including dots and nothing) and every other character stands for itself:
/// `pepper.q.*`, `*.q.HeadYaw`, `task.*.error.0`.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let Some((first, rest)) = pattern.split_once('*') else {
        return pattern == name;
    };
    let Some(mut tail) = name.strip_prefix(first) else {
        return false;
    };
    let mut parts: Vec<&str> = rest.split('*').collect();
    // The piece after the last `*` must end the name; the pieces between stars are found
    // left to right, each as early as possible (which is optimal for `*` alone).
    let last = parts.pop().unwrap_or("");
    for part in parts {
        match tail.find(part) {
            Some(at) => tail = &tail[at + part.len()..],
            None => return false,
        }
    }
    tail.len() >= last.len() && tail.ends_with(last)
}

/// Up to `limit` names from `candidates` closest to `wanted`, nearest first.
///
/// For a glob (`pepper.qd.*`) the candidates are the groups of the names (each name's
/// part up to its last dot, plus `.*`), so the suggestion is a pattern too. A candidate
/// is close when it contains `wanted` (stars removed) or is within an edit distance of
/// about a third of its length.
pub fn close_matches<'a>(
    wanted: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    limit: usize,
) -> Vec<String> {
    let is_glob = wanted.contains('*');
    let mut pool: Vec<String> = Vec::new();
    for name in candidates {
        let candidate = if is_glob {
            match name.rfind('.') {
                Some(dot) => format!("{}.*", &name[..dot]),
                None => continue,
            }
        } else {
            name.to_string()
        };
        if !pool.contains(&candidate) {
            pool.push(candidate);
        }
    }
    let bare = wanted.replace('*', "");
    let lower = wanted.to_lowercase();
    let mut scored: Vec<(usize, String)> = pool
        .into_iter()
        .filter_map(|c| {
            let d = crate::names::edit_distance(&lower, &c.to_lowercase());
            let budget = (wanted.chars().count().max(c.chars().count()) / 3).max(2);
            let contains = !bare.is_empty() && c.to_lowercase().contains(&bare.to_lowercase());
            (d <= budget || contains).then_some((if contains { d.min(budget) } else { d }, c))
        })
        .collect();
    scored.sort();
    scored.into_iter().take(limit).map(|(_, c)| c).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob_match("pepper.q.*", "pepper.q.HeadYaw"));
        assert!(!glob_match("pepper.q.*", "pepper.q_d.HeadYaw"));
        assert!(glob_match("*.q.HeadYaw", "nao.q.HeadYaw"));
        assert!(glob_match("task.*.error.0", "task.posture.error.0"));
        assert!(!glob_match("task.*.error.0", "task.posture.error.01"));
        assert!(glob_match("*", "anything"));
        assert!(glob_match("a*a", "aa"));
        assert!(!glob_match("a*a", "a"));
        assert!(glob_match("exact", "exact"));
        assert!(!glob_match("exact", "exactly"));
    }

    #[test]
    fn suggestions() {
        let names = [
            "pepper.q.HeadYaw",
            "pepper.q.HeadPitch",
            "pepper.q_d.HeadYaw",
        ];
        assert_eq!(
            close_matches("pepper.q.HeadYow", names, 3)[0],
            "pepper.q.HeadYaw"
        );
        let mut globs = close_matches("pepper.qd.*", names, 3);
        globs.sort();
        assert_eq!(globs, vec!["pepper.q.*", "pepper.q_d.*"]);
        assert!(close_matches("zzzzzzzzzzzz", names, 3).is_empty());
    }
}
