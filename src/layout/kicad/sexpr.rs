//! A small S-expression reader for KiCad files: atoms, quoted strings with escapes, lists.
//! Every node keeps its byte offset, so errors can say where; nesting depth is bounded, and no
//! input makes it panic.

/// One node: an atom (bare or quoted, escapes resolved) or a list.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Sexpr {
    /// A bare or quoted atom and its byte offset.
    Atom(String, usize),
    /// A list and the byte offset of its `(`.
    List(Vec<Sexpr>, usize),
}

/// A syntax error: what is wrong and the byte offset where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct SexprError {
    pub(crate) offset: usize,
    pub(crate) what: String,
}

/// Deeper nesting than this is refused (KiCad files nest about 8 deep).
pub(crate) const MAX_DEPTH: usize = 200;

impl Sexpr {
    /// The atom's text, if this is an atom.
    pub(crate) fn atom(&self) -> Option<&str> {
        match self {
            Sexpr::Atom(s, _) => Some(s),
            Sexpr::List(..) => None,
        }
    }

    /// The list's items (empty for an atom).
    pub(crate) fn items(&self) -> &[Sexpr] {
        match self {
            Sexpr::List(v, _) => v,
            Sexpr::Atom(..) => &[],
        }
    }

    /// The list's head atom (`segment` in `(segment ...)`).
    pub(crate) fn head(&self) -> Option<&str> {
        self.items().first().and_then(Sexpr::atom)
    }

    /// The items after the head.
    pub(crate) fn args(&self) -> &[Sexpr] {
        self.items().get(1..).unwrap_or(&[])
    }

    /// The child lists whose head is `name`.
    pub(crate) fn children<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Sexpr> + 'a {
        self.args().iter().filter(move |c| c.head() == Some(name))
    }

    /// The first child list whose head is `name`.
    pub(crate) fn child(&self, name: &str) -> Option<&Sexpr> {
        self.args().iter().find(|c| c.head() == Some(name))
    }

    /// The `k`-th argument as a number.
    pub(crate) fn num(&self, k: usize) -> Option<f64> {
        self.args()
            .get(k)?
            .atom()?
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
    }

    /// The `k`-th argument as an atom.
    pub(crate) fn str_arg(&self, k: usize) -> Option<&str> {
        self.args().get(k)?.atom()
    }

    /// True if a bare atom `word` is among the arguments (`hide`, `locked`).
    pub(crate) fn has_flag(&self, word: &str) -> bool {
        self.args().iter().any(|a| a.atom() == Some(word))
    }
}

/// Parses one top-level expression (whitespace may follow it, nothing else).
pub(crate) fn parse(text: &str) -> Result<Sexpr, SexprError> {
    let b = text.as_bytes();
    let mut pos = skip_ws(b, 0);
    let (node, end) = parse_node(text, pos)?;
    pos = skip_ws(b, end);
    if pos < b.len() {
        return Err(SexprError {
            offset: pos,
            what: "text after the end of the top-level list".into(),
        });
    }
    Ok(node)
}

fn skip_ws(b: &[u8], mut pos: usize) -> usize {
    while pos < b.len() && b[pos].is_ascii_whitespace() {
        pos += 1;
    }
    pos
}

/// Parses the node at `start` (not whitespace) with an explicit stack, so depth costs no
/// recursion; returns the node and the offset just after it.
fn parse_node(text: &str, start: usize) -> Result<(Sexpr, usize), SexprError> {
    let b = text.as_bytes();
    let err = |offset: usize, what: &str| SexprError {
        offset,
        what: what.to_owned(),
    };
    let mut stack: Vec<(Vec<Sexpr>, usize)> = Vec::new();
    let mut pos = start;
    loop {
        pos = skip_ws(b, pos);
        if pos >= b.len() {
            return Err(match stack.last() {
                Some((_, open)) => err(*open, "list not closed: the file ends first"),
                None => err(pos, "empty input: expected an S-expression"),
            });
        }
        let node = match b[pos] {
            b'(' => {
                if stack.len() >= MAX_DEPTH {
                    return Err(err(pos, "lists nested too deeply"));
                }
                stack.push((Vec::new(), pos));
                pos += 1;
                continue;
            }
            b')' => {
                let Some((items, open)) = stack.pop() else {
                    return Err(err(pos, "unexpected `)`"));
                };
                pos += 1;
                Sexpr::List(items, open)
            }
            b'"' => {
                let (s, end) = quoted(text, pos)?;
                let at = pos;
                pos = end;
                Sexpr::Atom(s, at)
            }
            _ => {
                let at = pos;
                while pos < b.len()
                    && !b[pos].is_ascii_whitespace()
                    && !matches!(b[pos], b'(' | b')' | b'"')
                {
                    pos += 1;
                }
                // Only ASCII bytes end an atom, so `at..pos` lies on character boundaries.
                Sexpr::Atom(text.get(at..pos).unwrap_or_default().to_owned(), at)
            }
        };
        match stack.last_mut() {
            Some((items, _)) => items.push(node),
            None => return Ok((node, pos)),
        }
    }
}

/// A quoted string starting at `start` (the `"`); returns its text and the offset after it.
fn quoted(text: &str, start: usize) -> Result<(String, usize), SexprError> {
    let mut out = String::new();
    let mut chars = text.get(start + 1..).unwrap_or_default().char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '"' => return Ok((out, start + 1 + i + 1)),
            '\\' => match chars.next() {
                Some((_, 'n')) => out.push('\n'),
                Some((_, 't')) => out.push('\t'),
                Some((_, 'r')) => out.push('\r'),
                Some((_, e)) => out.push(e),
                None => break,
            },
            c => out.push(c),
        }
    }
    Err(SexprError {
        offset: start,
        what: "string not closed: the file ends first".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_atoms_strings() {
        let s = parse("(a 1.5 \"x \\\"y\\\" z\" (b) ())  \n").unwrap();
        assert_eq!(s.head(), Some("a"));
        assert_eq!(s.num(0), Some(1.5));
        assert_eq!(s.str_arg(1), Some("x \"y\" z"));
        assert!(matches!(s.child("b"), Some(Sexpr::List(_, 19))));
    }

    #[test]
    fn errors_have_offsets() {
        assert_eq!(parse("(a (b)").unwrap_err().offset, 0);
        assert_eq!(parse("(a))").unwrap_err().offset, 3);
        assert_eq!(parse("(a \"bc").unwrap_err().offset, 3);
        assert_eq!(parse("").unwrap_err().offset, 0);
        let deep = "(".repeat(MAX_DEPTH + 1);
        assert!(parse(&deep).unwrap_err().what.contains("deeply"));
    }
}
