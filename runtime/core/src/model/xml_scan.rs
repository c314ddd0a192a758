//! A linear scan of an XML document's structure, run before the XML parsers.
//!
//! The parsers the loaders use recurse once per nested element (and one of them takes
//! quadratic time on deep nesting), so a file with thousands of nested elements would
//! overflow the stack. This scan walks the text once, without recursion, and refuses what
//! no robot description needs, naming the line:
//! - elements nested deeper than [`MAX_ELEMENT_DEPTH`];
//! - NUL characters (not allowed anywhere in XML);
//! - anything but white space, comments and processing instructions after the root
//!   element's end (a second root, trailing text), which one parser silently ignored.
//!
//! Everything else (unterminated tags, mismatched names, bad attributes) is left to the
//! parsers, which report it.

/// The deepest element nesting a description may have (URDF needs 4: `robot`, `link`,
/// `inertial`, `inertia`).
pub const MAX_ELEMENT_DEPTH: usize = 64;

/// Check the document's structure as the module docs say. `Err` is the reason, with its
/// line.
pub(crate) fn check_structure(text: &str) -> Result<(), String> {
    let bytes = text.as_bytes();
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(format!(
            "line {}: NUL character in the document",
            line_of(bytes, at)
        ));
    }
    let mut depth = 0usize;
    let mut root_closed = false;
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] != b'<' {
            if root_closed && !bytes[i].is_ascii_whitespace() {
                return Err(format!(
                    "line {}: text after the root element's end",
                    line_of(bytes, i)
                ));
            }
            i += 1;
            continue;
        }
        let rest = &text[i..];
        let skip_past = |end: &str| rest.find(end).map(|k| i + k + end.len());
        let next = if rest.starts_with("<!--") {
            skip_past("-->")
        } else if rest.starts_with("<![CDATA[") {
            if root_closed {
                return Err(format!(
                    "line {}: CDATA after the root element's end",
                    line_of(bytes, i)
                ));
            }
            skip_past("]]>")
        } else if rest.starts_with("<?") {
            skip_past("?>")
        } else if rest.starts_with("<!") {
            // A document type declaration; an internal subset ends with `]>`.
            match (rest.find('['), rest.find('>')) {
                (Some(b), Some(g)) if b < g => skip_past("]>"),
                _ => skip_past(">"),
            }
        } else if rest.starts_with("</") {
            depth = depth.saturating_sub(1);
            if depth == 0 {
                root_closed = true;
            }
            skip_past(">")
        } else {
            if root_closed {
                return Err(format!(
                    "line {}: an element after the root element's end (a document has one root)",
                    line_of(bytes, i)
                ));
            }
            let end = tag_end(bytes, i + 1);
            match end {
                // A self-closing root element is the whole document.
                Some(end) if bytes[end - 1] == b'/' => root_closed |= depth == 0,
                Some(_) => {
                    depth += 1;
                    if depth > MAX_ELEMENT_DEPTH {
                        return Err(format!(
                            "line {}: elements nested more than {MAX_ELEMENT_DEPTH} deep",
                            line_of(bytes, i)
                        ));
                    }
                }
                None => {}
            }
            end.map(|e| e + 1)
        };
        match next {
            Some(n) => i = n,
            // Unterminated: the parser names it.
            None => return Ok(()),
        }
    }
    Ok(())
}

/// The index of the `>` that ends the tag whose name starts at `from`, skipping quoted
/// attribute values (which may hold `>` and `/`).
fn tag_end(bytes: &[u8], from: usize) -> Option<usize> {
    let mut quote = None;
    for (k, &b) in bytes.iter().enumerate().skip(from) {
        match quote {
            Some(q) if b == q => quote = None,
            Some(_) => {}
            None if b == b'"' || b == b'\'' => quote = Some(b),
            None if b == b'>' => return Some(k),
            None => {}
        }
    }
    None
}

/// The 1-based line of byte `at`. Called once, on the error path.
fn line_of(bytes: &[u8], at: usize) -> usize {
    1 + bytes[..at].iter().filter(|&&b| b == b'\n').count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(depth: usize, inner: &str) -> String {
        format!(
            "<robot name=\"r\">{}{inner}{}</robot>",
            "<a>".repeat(depth - 1),
            "</a>".repeat(depth - 1)
        )
    }

    #[test]
    fn depth_at_the_bound_passes_and_one_more_is_refused_with_its_line() {
        assert!(check_structure(&nested(MAX_ELEMENT_DEPTH, "")).is_ok());
        let e = check_structure(&nested(MAX_ELEMENT_DEPTH + 1, "")).unwrap_err();
        assert!(
            e.contains("line 1") && e.contains("nested more than 64"),
            "{e}"
        );
        let e = check_structure(&format!("\n\n{}", nested(30_000, ""))).unwrap_err();
        assert!(e.starts_with("line 3:"), "{e}");
    }

    #[test]
    fn comments_cdata_quotes_and_self_closing_tags_do_not_count() {
        let inner = "<!-- <a><a><a> --><![CDATA[<a><a>]]><b x=\"a>b/\" y='<c>'/><?pi <a> ?>";
        assert!(check_structure(&nested(MAX_ELEMENT_DEPTH, inner)).is_ok());
        let doc = "<?xml version=\"1.0\"?>\n<!DOCTYPE robot [ <!ENTITY e \"x\"> ]>\n<robot/>\n<!-- end -->\n  ";
        assert!(check_structure(doc).is_ok());
    }

    #[test]
    fn content_after_the_root_and_nul_are_refused() {
        let e =
            check_structure("<robot name=\"r\"></robot>\n<robot name=\"s\"></robot>").unwrap_err();
        assert!(e.starts_with("line 2:") && e.contains("one root"), "{e}");
        let e = check_structure("<robot name=\"r\"></robot>\ngarbage").unwrap_err();
        assert!(e.contains("text after the root"), "{e}");
        let e = check_structure("<robot name=\"r\">\n\0</robot>").unwrap_err();
        assert!(e.starts_with("line 2:") && e.contains("NUL"), "{e}");
    }
}
