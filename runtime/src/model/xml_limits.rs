//! A linear pre-scan of URDF text that bounds what the XML parser will be given: file
//! size, element nesting depth, element count, attributes per element and name lengths.
//! The parser behind `urdf-rs` recurses per nesting level and cannot be told a limit, so
//! a file nested 50,000 deep would overflow the stack, and its time grows quadratically
//! with the depth; this scan rejects such input first, in one pass over the bytes.

use super::ModelError;

/// The limits of [`check`]; the defaults are far above any real robot description
/// (Baxter's URDF: 49 kB, depth 5, 1011 elements, at most 6 attributes on one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct XmlLimits {
    /// Bytes of text.
    pub max_bytes: usize,
    /// Element nesting depth (`<robot>` is depth 1).
    pub max_depth: usize,
    /// Elements in the whole document.
    pub max_elements: usize,
    /// Attributes on one element.
    pub max_attributes: usize,
    /// Length of an element or attribute name, and of an attribute value (bytes).
    pub max_name_len: usize,
    pub max_value_len: usize,
}

impl Default for XmlLimits {
    fn default() -> Self {
        Self {
            max_bytes: 256 << 20,
            max_depth: 256,
            max_elements: 4_000_000,
            max_attributes: 256,
            max_name_len: 4096,
            max_value_len: 1 << 20,
        }
    }
}

fn limit(what: &'static str, limit: usize, line: usize) -> ModelError {
    ModelError::XmlLimit { what, limit, line }
}

impl XmlLimits {
    /// Checks a text's size in bytes (a file's, before reading it).
    pub fn check_size(&self, bytes: u64) -> Result<(), ModelError> {
        if bytes > self.max_bytes as u64 {
            return Err(limit("bytes of text", self.max_bytes, 1));
        }
        Ok(())
    }
}

/// Scans `text` and fails on the first limit it passes, naming the limit and the line.
/// Well-formedness beyond what the limits need is left to the parser.
pub fn check(text: &str, lim: &XmlLimits) -> Result<(), ModelError> {
    let b = text.as_bytes();
    lim.check_size(b.len() as u64)?;
    let (mut i, mut line, mut depth, mut elements) = (0usize, 1usize, 0usize, 0usize);
    let find = |from: usize, pat: &[u8]| -> Option<usize> {
        b.get(from..)?
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|p| from + p)
    };
    let count_lines = |from: usize, to: usize| b[from..to].iter().filter(|&&c| c == b'\n').count();
    while i < b.len() {
        if b[i] == b'\n' {
            line += 1;
            i += 1;
            continue;
        }
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        // comments, CDATA, processing instructions and declarations hold no elements
        let skip_to = |open: &[u8], close: &[u8]| -> Option<Option<usize>> {
            if b[i..].starts_with(open) {
                Some(find(i + open.len(), close).map(|e| e + close.len()))
            } else {
                None
            }
        };
        let special = skip_to(b"<!--", b"-->")
            .or_else(|| skip_to(b"<![CDATA[", b"]]>"))
            .or_else(|| skip_to(b"<?", b"?>"))
            .or_else(|| skip_to(b"<!", b">"));
        if let Some(end) = special {
            // an unterminated one is the parser's error to report
            let end = end.unwrap_or(b.len());
            line += count_lines(i, end);
            i = end;
            continue;
        }
        let closing = b.get(i + 1) == Some(&b'/');
        let name_start = i + 1 + usize::from(closing);
        let mut j = name_start;
        while j < b.len() && !matches!(b[j], b' ' | b'\t' | b'\r' | b'\n' | b'>' | b'/') {
            j += 1;
        }
        if j - name_start > lim.max_name_len {
            return Err(limit("bytes in an element name", lim.max_name_len, line));
        }
        // the rest of the tag: attributes, with quoted values that may hold '>'
        let (mut attrs, mut quote, mut value_start) = (0usize, None::<u8>, 0usize);
        let mut attr_name_len = 0usize;
        let mut attr_start = j;
        let mut self_closing = false;
        while j < b.len() {
            let c = b[j];
            if c == b'\n' {
                line += 1;
            }
            match quote {
                Some(q) if c == q => {
                    if j - value_start > lim.max_value_len {
                        return Err(limit(
                            "bytes in an attribute value",
                            lim.max_value_len,
                            line,
                        ));
                    }
                    quote = None;
                }
                Some(_) => {}
                None => match c {
                    b'"' | b'\'' => {
                        quote = Some(c);
                        value_start = j + 1;
                    }
                    b'=' => {
                        // the XML parser behind urdf-rs panics on a declaration of the
                        // reserved prefix `xmlns` (fuzzing found it): refuse it here
                        let name = text[attr_start..j].trim();
                        if name == "xmlns:xmlns" {
                            return Err(ModelError::ReservedNamespace {
                                line,
                                name: name.to_string(),
                            });
                        }
                        attrs += 1;
                        if attrs > lim.max_attributes {
                            return Err(limit(
                                "attributes on one element",
                                lim.max_attributes,
                                line,
                            ));
                        }
                        if attr_name_len > lim.max_name_len {
                            return Err(limit(
                                "bytes in an attribute name",
                                lim.max_name_len,
                                line,
                            ));
                        }
                        attr_name_len = 0;
                        attr_start = j + 1;
                    }
                    b'>' => {
                        self_closing = j > 0 && b[j - 1] == b'/';
                        break;
                    }
                    b' ' | b'\t' | b'\r' | b'\n' => {}
                    _ => attr_name_len += 1,
                },
            }
            j += 1;
        }
        if quote.is_some() && j - value_start > lim.max_value_len {
            return Err(limit(
                "bytes in an attribute value",
                lim.max_value_len,
                line,
            ));
        }
        if closing {
            depth = depth.saturating_sub(1);
        } else {
            elements += 1;
            if elements > lim.max_elements {
                return Err(limit("elements", lim.max_elements, line));
            }
            if !self_closing {
                depth += 1;
                if depth > lim.max_depth {
                    return Err(limit("levels of element nesting", lim.max_depth, line));
                }
            }
        }
        i = j + 1;
    }
    Ok(())
}
