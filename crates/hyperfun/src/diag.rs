//! Source files, spans and diagnostics: what went wrong and where, rendered as
//! `FILE:LINE:COL: error: MESSAGE` with the source line and a caret.

use std::fmt::Write as _;

/// A byte range in a source file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub span: Span,
    pub message: String,
}

impl Diagnostic {
    pub fn error(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Error, span, message: message.into() }
    }

    pub fn warning(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Warning, span, message: message.into() }
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// A 1-based line and column; the column counts characters, not bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineCol {
    pub line: usize,
    pub col: usize,
}

/// A named source text with its line index.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        SourceFile { name: name.into(), text, line_starts }
    }

    pub fn line_col(&self, offset: usize) -> LineCol {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let col = self.text[start..floor_char_boundary(&self.text, offset)].chars().count() + 1;
        LineCol { line: line + 1, col }
    }

    /// The text of a 1-based line, without its line break.
    pub fn line_text(&self, line: usize) -> &str {
        let start = self.line_starts[line - 1];
        let end = self.line_starts.get(line).map_or(self.text.len(), |&e| e - 1);
        self.text[start..end].trim_end_matches('\r')
    }

    /// `FILE:LINE:COL: SEVERITY: MESSAGE`, the source line, and a caret under the span. A line
    /// longer than [`SHOWN_LINE_CHARS`] is shown as that many characters around the column,
    /// with `...` where it is cut, so a report's size does not grow with its lines' length.
    pub fn render(&self, d: &Diagnostic) -> String {
        let at = self.line_col(d.span.start);
        let full = self.line_text(at.line);
        let mut out = format!("{}:{}:{}: {}: {}\n", self.name, at.line, at.col, d.severity.as_str(), d.message);
        let (mut line, mut col) = (full.to_string(), at.col);
        if full.chars().nth(SHOWN_LINE_CHARS).is_some() {
            let from = (at.col - 1).saturating_sub(SHOWN_LINE_CHARS / 2);
            let shown: String = full.chars().skip(from).take(SHOWN_LINE_CHARS).collect();
            let cut_end = full.chars().nth(from + SHOWN_LINE_CHARS).is_some();
            let lead = if from > 0 { "..." } else { "" };
            col = at.col - from + lead.len();
            line = format!("{lead}{shown}{}", if cut_end { "..." } else { "" });
        }
        // Keep tabs in the indentation so the caret lines up in any terminal.
        let indent: String = line.chars().take(col - 1).map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
        let rest = line.chars().count().saturating_sub(col - 1);
        let width = self.text[d.span.start.min(self.text.len())..floor_char_boundary(&self.text, d.span.end)]
            .chars()
            .take_while(|&c| c != '\n')
            .take(rest.max(1))
            .count()
            .clamp(1, rest.max(1));
        let _ = writeln!(out, "{line}\n{indent}{}", "^".repeat(width));
        out
    }

    /// Renders every diagnostic, in order.
    pub fn render_all(&self, diagnostics: &[Diagnostic]) -> String {
        diagnostics.iter().map(|d| self.render(d)).collect()
    }
}

/// The most characters of a source line a rendered diagnostic shows.
pub const SHOWN_LINE_CHARS: usize = 160;

/// An error for a text that is plainly not HyperFun, so it gets one clear hint rather than an
/// error per line: today a Fidget `.vm` file, whose first clause reads like `_0 var-x`.
pub fn not_hyperfun(text: &str) -> Option<Diagnostic> {
    let (offset, line) = text
        .split_inclusive('\n')
        .scan(0, |at, line| {
            let start = *at;
            *at += line.len();
            Some((start, line.trim()))
        })
        .find(|(_, line)| !line.is_empty() && !line.starts_with('#'))?;
    let mut words = line.split_ascii_whitespace();
    let id = words.next()?;
    let op = words.next()?;
    let is_id = id.len() > 1 && id.starts_with('_') && id[1..].bytes().all(|b| b.is_ascii_alphanumeric());
    let is_op = op.bytes().all(|b| b.is_ascii_lowercase() || b == b'-');
    (is_id && is_op).then(|| {
        Diagnostic::error(
            Span::new(offset, offset + line.len()),
            "this looks like a Fidget .vm file, not HyperFun; `wrmr bench mesh` and `wrmr bench eval` read .vm files",
        )
    })
}

fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based_in_characters() {
        let file = SourceFile::new("m.hf", "ab\n-- é\ncd é x");
        assert_eq!(file.line_col(0), LineCol { line: 1, col: 1 });
        assert_eq!(file.line_col(3), LineCol { line: 2, col: 1 });
        let x = file.text.rfind('x').unwrap();
        assert_eq!(file.line_col(x), LineCol { line: 3, col: 6 });
    }

    #[test]
    fn render_shows_the_line_and_a_caret() {
        let file = SourceFile::new("m.hf", "m(x[3], a[1])\n{\n\tr = foo + 1;\n}\n");
        let start = file.text.find("foo").unwrap();
        let d = Diagnostic::error(Span::new(start, start + 3), "unknown name `foo`");
        assert_eq!(file.render(&d), "m.hf:3:6: error: unknown name `foo`\n\tr = foo + 1;\n\t    ^^^\n");
    }

    #[test]
    fn render_shows_a_window_of_a_long_line() {
        let text = format!("{}$${}", "a".repeat(500), "b".repeat(500));
        let file = SourceFile::new("m.hf", text);
        let d = Diagnostic::error(Span::new(500, 501), "unexpected character `$`");
        let rendered = file.render(&d);
        let lines: Vec<&str> = rendered.lines().collect();
        assert_eq!(lines[0], "m.hf:1:501: error: unexpected character `$`");
        assert_eq!(lines[1], format!("...{}$${}...", "a".repeat(80), "b".repeat(78)));
        assert_eq!(lines[2], format!("{}^", " ".repeat(83)));
    }

    #[test]
    fn a_vm_file_is_not_hyperfun() {
        assert!(not_hyperfun("# prospero\n_0 var-x\n_1 const 2.5\n_2 add _0 _1\n").is_some());
        assert!(not_hyperfun("m(x[3], a[1]) { m = 1; }").is_none());
        assert!(not_hyperfun("").is_none());
    }

    #[test]
    fn render_at_end_of_file() {
        let file = SourceFile::new("m.hf", "m(x[3]");
        let d = Diagnostic::error(Span::new(6, 6), "expected `,`");
        assert_eq!(file.render(&d), "m.hf:1:7: error: expected `,`\nm(x[3]\n      ^\n");
    }
}
