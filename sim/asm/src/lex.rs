//! Tokens: whitespace-separated, with `\` and `( … )` comments removed.
//!
//! One pass over the text: columns are counted as the scan goes, so the time
//! is linear in the length of a line however many tokens it holds.

/// One token and where it starts (1-based line and column).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Token<'a> {
    /// The text.
    pub text: &'a str,
    /// Line, from 1.
    pub line: u32,
    /// Column, from 1.
    pub col: u32,
}

/// Split `src` into tokens. An unclosed `(` comment runs to the end of the
/// file; the caller reports it from the returned flag.
pub fn tokens(src: &str) -> (Vec<Token<'_>>, Option<(u32, u32)>) {
    let mut out = Vec::new();
    let mut open_paren = None;
    let mut in_paren = false;
    for (ln, line) in src.lines().enumerate() {
        let mut rest = line;
        // Characters before `rest`: the column of its first one, less 1.
        let mut before = 0usize;
        loop {
            let trimmed = rest.trim_start();
            before += rest[..rest.len() - trimmed.len()].chars().count();
            rest = trimmed;
            if rest.is_empty() {
                break;
            }
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            let text = &rest[..end];
            let col = before as u32 + 1;
            if in_paren {
                if text.ends_with(')') {
                    in_paren = false;
                    open_paren = None;
                }
            } else if text == "\\" {
                break;
            } else if text == "(" {
                in_paren = true;
                open_paren = Some((ln as u32 + 1, col));
            } else {
                out.push(Token { text, line: ln as u32 + 1, col });
            }
            before += text.chars().count();
            rest = &rest[end..];
        }
    }
    (out, if in_paren { open_paren } else { None })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_positions() {
        let (t, open) = tokens("dup ( a comment ) +\n  \\ all of this\n drop");
        let got: Vec<_> = t.iter().map(|t| (t.text, t.line, t.col)).collect();
        assert_eq!(got, [("dup", 1, 1), ("+", 1, 19), ("drop", 3, 2)]);
        assert_eq!(open, None);
        assert_eq!(tokens("( never closed").1, Some((1, 1)));
    }

    #[test]
    fn columns_count_characters() {
        let (t, _) = tokens("\u{e9}t\u{e9} \u{2003}dup\t+");
        let got: Vec<_> = t.iter().map(|t| (t.text, t.col)).collect();
        assert_eq!(got, [("\u{e9}t\u{e9}", 1), ("dup", 6), ("+", 10)]);
    }

    #[test]
    fn one_megabyte_line_lexes_in_one_pass() {
        let line = "dup ".repeat(1 << 18);
        let (t, open) = tokens(&line);
        assert_eq!(t.len(), 1 << 18);
        assert_eq!(t.last().map(|t| (t.line, t.col)), Some((1, (1 << 20) - 3)));
        assert_eq!(open, None);
    }
}
