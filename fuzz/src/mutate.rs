//! Text mutations shared by the targets: positions of attribute values and elements, and
//! the pools of garbage and extreme values they are replaced with.

use gendyn_core::random::SplitMix64;
use std::ops::Range;

/// Uniform index in `0..n` (`n > 0`).
pub fn below(rng: &mut SplitMix64, n: usize) -> usize {
    ((rng.uniform() * n as f64) as usize).min(n.saturating_sub(1))
}

/// One element of a non-empty slice.
pub fn pick<'a, T>(rng: &mut SplitMix64, items: &'a [T]) -> &'a T {
    &items[below(rng, items.len())]
}

/// One string of a non-empty list.
pub fn pick_str<'a>(rng: &mut SplitMix64, items: &[&'a str]) -> &'a str {
    items[below(rng, items.len())]
}

/// True with probability `p`.
pub fn chance(rng: &mut SplitMix64, p: f64) -> bool {
    rng.uniform() < p
}

/// Values a number in the input is replaced with: not numbers, not finite, extreme, the
/// wrong count.
pub const NUMBER_GARBAGE: [&str; 20] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-1",
    "abc",
    "",
    "1 2",
    "0 0 0 0",
    "1e999",
    "0x10",
    "+-1",
    " 3 ",
    "1,2,3",
    "1e300 1e300 1e300",
    "-0",
    "1e-300 0 0",
];

/// Byte ranges of every attribute value (`name="value"` or `name='value'`) in `text`.
pub fn attribute_values(text: &str) -> Vec<Range<usize>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < b.len() {
        if b[i] == b'=' && (b[i + 1] == b'"' || b[i + 1] == b'\'') {
            let q = b[i + 1];
            if let Some(len) = b[i + 2..].iter().position(|&c| c == q) {
                out.push(i + 2..i + 2 + len);
                i += 2 + len;
                continue;
            }
        }
        i += 1;
    }
    out
}

/// The value ranges of attribute `name` in elements `<tag …>` (e.g. `("mass", "value")`).
pub fn values_of(text: &str, tag: &str, name: &str) -> Vec<Range<usize>> {
    elements(text, tag)
        .into_iter()
        .filter_map(|e| {
            let head_end = text[e.clone()].find('>').map_or(e.end, |k| e.start + k);
            let head = &text[e.start..head_end];
            [
                format!(" {name}=\""),
                format!("\t{name}=\""),
                format!("\n{name}=\""),
            ]
            .iter()
            .find_map(|pat| head.find(pat.as_str()).map(|k| (k, pat.len())))
            .and_then(|(k, len)| {
                let start = e.start + k + len;
                text[start..].find('"').map(|l| start..start + l)
            })
        })
        .collect()
}

/// Byte ranges of the elements `<tag …/>` or `<tag …>…</tag>` (not nesting-aware for a tag
/// inside itself, which URDF never has).
pub fn elements(text: &str, tag: &str) -> Vec<Range<usize>> {
    let open = format!("<{tag}");
    let close = format!("</{tag}>");
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = text[from..].find(&open) {
        let start = from + k;
        let after = text.as_bytes().get(start + open.len()).copied();
        if !matches!(after, Some(b' ' | b'\t' | b'\n' | b'\r' | b'>' | b'/')) {
            from = start + open.len();
            continue;
        }
        let Some(head) = text[start..].find('>') else {
            break;
        };
        let head_end = start + head + 1;
        let end = if text[..head_end].ends_with("/>") {
            head_end
        } else {
            match text[head_end..].find(&close) {
                Some(c) => head_end + c + close.len(),
                None => break,
            }
        };
        out.push(start..end);
        from = head_end;
    }
    out
}

/// `text` with `range` replaced by `with`.
pub fn replaced(text: &str, range: Range<usize>, with: &str) -> String {
    format!("{}{with}{}", &text[..range.start], &text[range.end..])
}

/// A char boundary at or before byte `at`.
pub fn boundary(text: &str, mut at: usize) -> usize {
    at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}
