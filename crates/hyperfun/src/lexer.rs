//! The HyperFun lexer (LANGUAGE.md §1): tokens with spans, identifiers lower-cased, `--`
//! comments, and numbers read more leniently than the original (docs/COMPATIBILITY.md).

use crate::diag::{Diagnostic, Span};

#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// An identifier, lower-cased: the language is case-insensitive.
    Ident(String),
    Number(f64),
    Str(String),
    Keyword(Keyword),
    LParen,
    RParen,
    LBracket,
    RBracket,
    LBrace,
    RBrace,
    Comma,
    Semi,
    /// `=`: assignment in statements, equality in conditions.
    Eq,
    /// `/=`: not equal.
    Ne,
    Lt,
    Gt,
    Le,
    Ge,
    Caret,
    Plus,
    Minus,
    Tilde,
    Star,
    Slash,
    Amp,
    Pipe,
    Backslash,
    At,
    /// A malformed number or string, already reported.
    Invalid,
    Eof,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keyword {
    Array,
    If,
    Then,
    Else,
    Endif,
    While,
    Loop,
    Endloop,
    And,
    Or,
    Not,
    Xor,
}

impl Keyword {
    fn from_ident(s: &str) -> Option<Keyword> {
        Some(match s {
            "array" => Keyword::Array,
            "if" => Keyword::If,
            "then" => Keyword::Then,
            "else" => Keyword::Else,
            "endif" => Keyword::Endif,
            "while" => Keyword::While,
            "loop" => Keyword::Loop,
            "endloop" => Keyword::Endloop,
            "and" => Keyword::And,
            "or" => Keyword::Or,
            "not" => Keyword::Not,
            "xor" => Keyword::Xor,
            _ => return None,
        })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Keyword::Array => "array",
            Keyword::If => "if",
            Keyword::Then => "then",
            Keyword::Else => "else",
            Keyword::Endif => "endif",
            Keyword::While => "while",
            Keyword::Loop => "loop",
            Keyword::Endloop => "endloop",
            Keyword::And => "and",
            Keyword::Or => "or",
            Keyword::Not => "not",
            Keyword::Xor => "xor",
        }
    }
}

impl Tok {
    /// How the token is named in messages.
    pub fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Number(_) => "a number".into(),
            Tok::Str(_) => "a string".into(),
            Tok::Invalid => "an invalid token".into(),
            Tok::Keyword(k) => format!("`{}`", k.as_str()),
            Tok::Eof => "the end of the file".into(),
            other => format!("`{}`", other.punct()),
        }
    }

    fn punct(&self) -> &'static str {
        match self {
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBracket => "[",
            Tok::RBracket => "]",
            Tok::LBrace => "{",
            Tok::RBrace => "}",
            Tok::Comma => ",",
            Tok::Semi => ";",
            Tok::Eq => "=",
            Tok::Ne => "/=",
            Tok::Lt => "<",
            Tok::Gt => ">",
            Tok::Le => "<=",
            Tok::Ge => ">=",
            Tok::Caret => "^",
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Tilde => "~",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Amp => "&",
            Tok::Pipe => "|",
            Tok::Backslash => "\\",
            Tok::At => "@",
            _ => "?",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub tok: Tok,
    pub span: Span,
    /// The source text of an identifier, as written (for messages).
    pub text: String,
}

/// Splits `src` into tokens ending with `Tok::Eof`. Problems are pushed to `diags` and the
/// lexer goes on, so the parser can report further errors.
pub fn lex(src: &str, diags: &mut Vec<Diagnostic>) -> Vec<Token> {
    let mut lexer = Lexer { src, bytes: src.as_bytes(), pos: 0, tokens: Vec::new(), diags, errors: 0 };
    lexer.run();
    lexer.tokens
}

struct Lexer<'a, 'd> {
    src: &'a str,
    bytes: &'a [u8],
    pos: usize,
    tokens: Vec<Token>,
    diags: &'d mut Vec<Diagnostic>,
    /// Errors about characters pushed so far.
    errors: usize,
}

impl Lexer<'_, '_> {
    fn peek(&self, ahead: usize) -> u8 {
        self.bytes.get(self.pos + ahead).copied().unwrap_or(0)
    }

    fn push(&mut self, tok: Tok, start: usize) {
        self.tokens.push(Token { tok, span: Span::new(start, self.pos), text: String::new() });
    }

    fn run(&mut self) {
        while self.pos < self.bytes.len() {
            let start = self.pos;
            let c = self.bytes[self.pos];
            match c {
                // `\r` too, so files with Windows line ends read as on Windows.
                b' ' | b'\t' | b'\n' | b'\r' | b'\x0c' | b'\x0b' => self.pos += 1,
                b'-' if self.peek(1) == b'-' => {
                    while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                }
                b'a'..=b'z' | b'A'..=b'Z' => self.identifier(),
                b'0'..=b'9' => self.number(),
                b'.' if self.peek(1).is_ascii_digit() => self.number(),
                b'"' => self.string(),
                _ => self.punctuation(c, start),
            }
        }
        let end = self.bytes.len();
        self.tokens.push(Token { tok: Tok::Eof, span: Span::new(end, end), text: String::new() });
    }

    fn punctuation(&mut self, c: u8, start: usize) {
        let two = |this: &Self, next: u8| this.peek(1) == next;
        let (tok, len) = match c {
            b'(' => (Tok::LParen, 1),
            b')' => (Tok::RParen, 1),
            b'[' => (Tok::LBracket, 1),
            b']' => (Tok::RBracket, 1),
            b'{' => (Tok::LBrace, 1),
            b'}' => (Tok::RBrace, 1),
            b',' => (Tok::Comma, 1),
            b';' => (Tok::Semi, 1),
            b'=' => (Tok::Eq, 1),
            b'^' => (Tok::Caret, 1),
            b'+' => (Tok::Plus, 1),
            b'-' => (Tok::Minus, 1),
            b'~' => (Tok::Tilde, 1),
            b'*' => (Tok::Star, 1),
            b'&' => (Tok::Amp, 1),
            b'|' => (Tok::Pipe, 1),
            b'\\' => (Tok::Backslash, 1),
            b'@' => (Tok::At, 1),
            b'/' if two(self, b'=') => (Tok::Ne, 2),
            b'/' => (Tok::Slash, 1),
            b'<' if two(self, b'=') => (Tok::Le, 2),
            b'<' => (Tok::Lt, 1),
            b'>' if two(self, b'=') => (Tok::Ge, 2),
            b'>' => (Tok::Gt, 1),
            _ => {
                let ch = self.src[start..].chars().next().unwrap_or('?');
                self.pos += ch.len_utf8();
                let hint = match ch {
                    '_' => " (names must start with a letter)",
                    '#' => " (comments start with `--`)",
                    '!' => " (`not` negates a condition; `/=` means not equal)",
                    _ => "",
                };
                // Past the cap `compile` drops them anyway; not making them keeps a file of
                // garbage from costing a message per byte. Counted apart from warnings, so
                // that the errors kept still fail the file.
                if self.errors <= crate::MAX_DIAGNOSTICS {
                    self.errors += 1;
                    self.diags.push(Diagnostic::error(
                        Span::new(start, self.pos),
                        format!("unexpected character `{}`{hint}", ch.escape_debug()),
                    ));
                }
                return;
            }
        };
        self.pos += len;
        self.push(tok, start);
    }

    fn identifier(&mut self) {
        let start = self.pos;
        while matches!(self.peek(0), b'a'..=b'z' | b'A'..=b'Z' | b'0'..=b'9' | b'_') {
            self.pos += 1;
        }
        let text = &self.src[start..self.pos];
        let lower = text.to_ascii_lowercase();
        let tok = match Keyword::from_ident(&lower) {
            Some(k) => Tok::Keyword(k),
            None => Tok::Ident(lower),
        };
        self.tokens.push(Token { tok, span: Span::new(start, self.pos), text: text.to_string() });
    }

    fn digits(&mut self) -> usize {
        let start = self.pos;
        while self.peek(0).is_ascii_digit() {
            self.pos += 1;
        }
        self.pos - start
    }

    /// `digits [. [digits]] [e [+-] digits]` or `. digits ...`, converted with correct
    /// rounding. Forms the original rejects (`05`, `1e-05`) are accepted with a warning.
    fn number(&mut self) {
        let start = self.pos;
        let int_digits = self.digits();
        if self.peek(0) == b'.' {
            self.pos += 1;
            self.digits();
        }
        let mut exponent_start = None;
        if matches!(self.peek(0), b'e' | b'E')
            && (self.peek(1).is_ascii_digit() || (matches!(self.peek(1), b'+' | b'-') && self.peek(2).is_ascii_digit()))
        {
            self.pos += if self.peek(1).is_ascii_digit() { 1 } else { 2 };
            exponent_start = Some(self.pos);
            self.digits();
        }
        let text = &self.src[start..self.pos];
        let span = Span::new(start, self.pos);
        let leading_zero = int_digits > 1 && text.starts_with('0');
        let exponent_zero = exponent_start.is_some_and(|e| self.bytes[e] == b'0');
        if leading_zero || exponent_zero {
            self.diags.push(Diagnostic::warning(
                span,
                format!("the original HyperFun rejects the number `{text}` (a leading zero); write it without one to stay portable"),
            ));
        }
        match text.parse::<f64>() {
            Ok(v) => self.push(Tok::Number(v), start),
            Err(_) => {
                self.diags.push(Diagnostic::error(span, format!("malformed number `{text}`")));
                self.push(Tok::Invalid, start);
            }
        }
    }

    fn string(&mut self) {
        let start = self.pos;
        self.pos += 1;
        while self.pos < self.bytes.len() && !matches!(self.bytes[self.pos], b'"' | b'\n') {
            self.pos += 1;
        }
        if self.peek(0) == b'"' {
            self.pos += 1;
            let text = self.src[start + 1..self.pos - 1].to_string();
            self.push(Tok::Str(text), start);
        } else {
            self.diags.push(Diagnostic::error(
                Span::new(start, self.pos),
                "unterminated string: strings end with `\"` on the same line",
            ));
            self.push(Tok::Invalid, start);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(src: &str) -> (Vec<Tok>, Vec<Diagnostic>) {
        let mut diags = Vec::new();
        let tokens = lex(src, &mut diags);
        (tokens.into_iter().map(|t| t.tok).collect(), diags)
    }

    #[test]
    fn identifiers_are_lower_cased_and_keywords_recognised() {
        let (t, d) = toks("My_Model IF EndLoop hfSphere x1");
        assert!(d.is_empty());
        assert_eq!(
            t,
            vec![
                Tok::Ident("my_model".into()),
                Tok::Keyword(Keyword::If),
                Tok::Keyword(Keyword::Endloop),
                Tok::Ident("hfsphere".into()),
                Tok::Ident("x1".into()),
                Tok::Eof
            ]
        );
    }

    #[test]
    fn comments_run_to_the_end_of_the_line() {
        let (t, _) = toks("a--b c\nd");
        assert_eq!(t, vec![Tok::Ident("a".into()), Tok::Ident("d".into()), Tok::Eof]);
    }

    #[test]
    fn numbers() {
        let (t, d) = toks("1 1. .5 2.25e3 1e-5 3E+2");
        assert!(d.is_empty(), "{d:?}");
        let values: Vec<f64> = t.iter().filter_map(|t| if let Tok::Number(v) = t { Some(*v) } else { None }).collect();
        assert_eq!(values, vec![1.0, 1.0, 0.5, 2250.0, 1e-5, 300.0]);
        // The value is correctly rounded, unlike the original's digit-by-digit conversion.
        let (t, _) = toks("0.1");
        assert_eq!(t[0], Tok::Number(0.1));
    }

    #[test]
    fn numbers_the_original_rejects_are_accepted_with_a_warning() {
        let (t, d) = toks("1e-05 05 1e0");
        assert_eq!(t[..3], [Tok::Number(1e-5), Tok::Number(5.0), Tok::Number(1.0)]);
        assert_eq!(d.len(), 3);
        assert!(d.iter().all(|d| !d.is_error()));
    }

    #[test]
    fn an_e_without_digits_is_a_name() {
        let (t, _) = toks("2e");
        assert_eq!(t, vec![Tok::Number(2.0), Tok::Ident("e".into()), Tok::Eof]);
    }

    #[test]
    fn operators() {
        let (t, d) = toks("/= / <= < >= > = ^ ~ \\ @ & | { } [ ] ( ) , ;");
        assert!(d.is_empty());
        use Tok::*;
        assert_eq!(
            t,
            vec![
                Ne, Slash, Le, Lt, Ge, Gt, Eq, Caret, Tilde, Backslash, At, Amp, Pipe, LBrace, RBrace, LBracket,
                RBracket, LParen, RParen, Comma, Semi, Eof
            ]
        );
    }

    #[test]
    fn carriage_returns_are_whitespace() {
        let (t, d) = toks("a\r\nb");
        assert!(d.is_empty());
        assert_eq!(t.len(), 3);
    }

    #[test]
    fn bad_characters_are_reported_and_skipped() {
        let (t, d) = toks("a # é _b \"open");
        assert_eq!(d.len(), 4, "{d:?}");
        assert!(d[0].message.contains("`#`"));
        assert!(d[2].message.contains("start with a letter"));
        assert!(d[3].message.contains("unterminated"));
        assert_eq!(t, vec![Tok::Ident("a".into()), Tok::Ident("b".into()), Tok::Invalid, Tok::Eof]);
    }

    #[test]
    fn strings() {
        let (t, d) = toks("\"file.dat\"");
        assert!(d.is_empty());
        assert_eq!(t[0], Tok::Str("file.dat".into()));
    }
}
