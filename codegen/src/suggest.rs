//! "Did you mean" for unknown names (links, joints, functions, keys): the closest
//! candidate by edit distance, else the list of candidates.

/// Levenshtein distance, for "did you mean".
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            cur.push(
                (prev[j] + usize::from(ca != *cb))
                    .min(prev[j + 1] + 1)
                    .min(cur[j] + 1),
            );
        }
        prev = cur;
    }
    prev[b.len()]
}

/// "; did you mean `x`?" for the closest link, else the list of links.
pub fn suggestion<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    suggestion_among(name, candidates, "links")
}

/// "; did you mean `x`?" for the closest candidate, else "; {what} are: …".
pub fn suggestion_among<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    what: &str,
) -> String {
    let all: Vec<&str> = candidates.into_iter().collect();
    match all.iter().min_by_key(|c| distance(name, c)) {
        Some(best) if distance(name, best) <= 2.max(name.len() / 3) => {
            format!("; did you mean `{best}`?")
        }
        _ if all.is_empty() => format!("; there are no {what}"),
        _ => format!("; {what} are: {}", all.join(", ")),
    }
}
