//! The recursive-descent parser (LANGUAGE.md §2–§3): the original grammar and precedence,
//! with error recovery at statements and objects so one run reports many errors, and
//! bounds on nesting so no input can exhaust the stack.

use crate::ast::*;
use crate::diag::{Diagnostic, Span};
use crate::lexer::{Keyword, Tok, Token};

/// Deepest nesting of parentheses, signs and blocks the parser recurses through.
pub const MAX_NESTING: usize = 200;
/// Tallest expression tree (long operator chains nest to the left without recursion).
pub const MAX_EXPR_DEPTH: u32 = 1000;

/// The diagnostic is already recorded; unwind to the nearest recovery point.
struct Bail;
type PResult<T> = Result<T, Bail>;

pub fn parse(tokens: &[Token], diags: &mut Vec<Diagnostic>) -> Program {
    let mut parser = Parser { tokens, pos: 0, diags, nesting: 0, object: String::new() };
    parser.program()
}

struct Parser<'t, 'd> {
    tokens: &'t [Token],
    pos: usize,
    diags: &'d mut Vec<Diagnostic>,
    nesting: usize,
    /// The lower-cased name of the object being parsed: its final assignment ends the body.
    object: String,
}

impl Parser<'_, '_> {
    fn tok(&self) -> &Tok {
        &self.tokens[self.pos].tok
    }

    fn peek_at(&self, i: usize) -> &Tok {
        &self.tokens[i.min(self.tokens.len() - 1)].tok
    }

    fn span(&self) -> Span {
        self.tokens[self.pos].span
    }

    fn prev_span(&self) -> Span {
        self.tokens[self.pos.saturating_sub(1)].span
    }

    fn bump(&mut self) -> &Token {
        let t = &self.tokens[self.pos];
        if self.pos + 1 < self.tokens.len() {
            self.pos += 1;
        }
        t
    }

    fn at(&self, tok: &Tok) -> bool {
        self.tok() == tok
    }

    fn at_keyword(&self, k: Keyword) -> bool {
        *self.tok() == Tok::Keyword(k)
    }

    fn eat(&mut self, tok: &Tok) -> bool {
        let found = self.at(tok);
        if found {
            self.bump();
        }
        found
    }

    fn error<T>(&mut self, span: Span, message: impl Into<String>) -> PResult<T> {
        let d = Diagnostic::error(span, message);
        // A second error at the same place is a consequence of the first.
        if self.diags.last().map(|l| l.span.start) != Some(span.start) {
            self.diags.push(d);
        }
        Err(Bail)
    }

    fn expected<T>(&mut self, what: &str) -> PResult<T> {
        let found = self.tok().describe();
        self.error(self.span(), format!("expected {what}, found {found}"))
    }

    fn expect(&mut self, tok: Tok, what: &str) -> PResult<Span> {
        if self.at(&tok) {
            Ok(self.bump().span)
        } else {
            self.expected(what)
        }
    }

    fn expect_keyword(&mut self, k: Keyword) -> PResult<()> {
        if self.at_keyword(k) {
            self.bump();
            Ok(())
        } else {
            self.expected(&format!("`{}`", k.as_str()))
        }
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.tok().clone() {
            Tok::Ident(name) => {
                let t = self.bump();
                Ok(Ident { name, text: t.text.clone(), span: t.span })
            }
            _ => self.expected(what),
        }
    }

    fn enter(&mut self) -> PResult<()> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            self.nesting -= 1;
            return self.error(self.span(), format!("nested too deeply (more than {MAX_NESTING} levels)"));
        }
        Ok(())
    }

    fn nested<T>(&mut self, f: impl FnOnce(&mut Self) -> PResult<T>) -> PResult<T> {
        self.enter()?;
        let result = f(self);
        self.nesting -= 1;
        result
    }

    fn node(&mut self, kind: ExprKind, span: Span) -> PResult<Expr> {
        let e = Expr::new(kind, span);
        if e.depth > MAX_EXPR_DEPTH {
            return self.error(
                span,
                format!("expression too deep (more than {MAX_EXPR_DEPTH} levels); split it into several assignments"),
            );
        }
        Ok(e)
    }

    /// Skips to just after the next `;`, or to a token that ends a block or surely starts a
    /// statement (a keyword, or the object's final assignment), so a missing `;` costs only
    /// one statement.
    fn recover_statement(&mut self) {
        let start = self.pos;
        loop {
            match self.tok() {
                Tok::Semi => {
                    self.bump();
                    return;
                }
                Tok::RBrace | Tok::Eof => return,
                Tok::Keyword(Keyword::Endif | Keyword::Else | Keyword::Endloop) => return,
                Tok::Keyword(Keyword::If | Keyword::While | Keyword::Array) if self.pos > start => return,
                Tok::Ident(n) if *n == self.object && *self.peek_at(self.pos + 1) == Tok::Eq => return,
                _ => {
                    self.bump();
                }
            }
        }
    }

    /// Skips past the `}` that closes the current object (or to the end of the file).
    fn recover_object(&mut self, in_body: bool) {
        if !in_body {
            while !matches!(self.tok(), Tok::LBrace | Tok::Eof) {
                self.bump();
            }
        }
        while !matches!(self.tok(), Tok::RBrace | Tok::Eof) {
            self.bump();
        }
        self.eat(&Tok::RBrace);
    }

    fn program(&mut self) -> Program {
        let mut objects = Vec::new();
        while !self.at(&Tok::Eof) {
            let mut in_body = false;
            let start = self.pos;
            match self.object(&mut in_body) {
                Ok(o) => objects.push(o),
                Err(Bail) => {
                    self.recover_object(in_body);
                    if self.pos == start {
                        self.bump();
                    }
                }
            }
        }
        if objects.is_empty() && !self.diags.iter().any(|d| d.is_error()) {
            let _ = self.error::<()>(
                self.span(),
                "the file defines no object; a model looks like `my_model(x[3], a[1]) { my_model = ...; }`",
            );
        }
        Program { objects }
    }

    fn object(&mut self, in_body: &mut bool) -> PResult<Object> {
        let name = self.ident("an object name, as in `my_model(x[3], a[1])`")?;
        self.expect(Tok::LParen, "`(` after the object name")?;
        let x = self.header_array("x", "the coordinate array `x[N]` as the first parameter")?;
        self.expect(Tok::Comma, "`,` and the parameter array `a[M]`")?;
        let a = self.header_array("a", "the parameter array `a[M]` as the second parameter")?;
        let s = if self.eat(&Tok::Comma) {
            Some(self.header_array("s", "the attribute array `s[K]` as the third parameter")?)
        } else {
            None
        };
        self.expect(Tok::RParen, "`)` after the parameters")?;
        self.expect(Tok::LBrace, "`{` to open the object's body")?;
        *in_body = true;
        self.object = name.name.clone();

        let mut arrays = Vec::new();
        let mut body = Vec::new();
        let result = loop {
            match self.tok().clone() {
                Tok::Keyword(Keyword::Array) => {
                    if !body.is_empty() {
                        let _ = self.error::<()>(
                            self.span(),
                            "array declarations must come before the first statement of the object",
                        );
                    }
                    if self.array_decls(&mut arrays).is_err() {
                        self.recover_statement();
                    }
                }
                Tok::Ident(n) if n == name.name => break self.final_assignment(&name),
                Tok::RBrace => {
                    let _ = self.error::<()>(
                        self.span(),
                        format!("the object `{}` has no final assignment `{} = ...;`", name.text, name.text),
                    );
                    break None;
                }
                Tok::Eof => {
                    self.expected::<()>("the final assignment and `}`").ok();
                    return Err(Bail);
                }
                _ => self.statement_or_recover(&mut body),
            }
        };
        let end = self.span();
        if !self.eat(&Tok::RBrace) {
            let _ = self.error::<()>(
                end,
                format!(
                    "expected `}}` after the final assignment to `{}`: it must be the last statement of the object",
                    name.text
                ),
            );
            return Err(Bail);
        }
        let span = name.span.to(end);
        Ok(Object { name, x, a, s, arrays, body, result, span })
    }

    /// `name = expr;` ending the body; `None` (reported) if it is malformed.
    fn final_assignment(&mut self, name: &Ident) -> Option<Expr> {
        let parsed = (|| {
            self.bump();
            self.expect(Tok::Eq, &format!("`=` after `{}`", name.text))?;
            let value = self.expr(None)?;
            self.expect(Tok::Semi, "`;` after the final assignment")?;
            Ok(value)
        })();
        match parsed {
            Ok(value) => Some(value),
            Err(Bail) => {
                self.recover_statement();
                None
            }
        }
    }

    fn header_array(&mut self, expected: &str, what: &str) -> PResult<ArrayDecl> {
        match self.tok() {
            Tok::Ident(n) if n == expected => {}
            _ => return self.expected(what),
        }
        let name = self.ident(what)?;
        self.array_size(name)
    }

    fn array_size(&mut self, name: Ident) -> PResult<ArrayDecl> {
        self.expect(Tok::LBracket, &format!("`[` and the size of `{}`", name.text))?;
        let Tok::Number(size) = *self.tok() else {
            return self.expected(&format!("a number for the size of `{}`", name.text));
        };
        let size_span = self.bump().span;
        self.expect(Tok::RBracket, "`]`")?;
        Ok(ArrayDecl { name, size, size_span })
    }

    fn array_decls(&mut self, arrays: &mut Vec<ArrayDecl>) -> PResult<()> {
        self.bump();
        loop {
            let name = self.ident("an array name")?;
            arrays.push(self.array_size(name)?);
            if !self.eat(&Tok::Comma) {
                break;
            }
        }
        self.expect(Tok::Semi, "`;` or `,` after the array declaration")?;
        Ok(())
    }

    fn statement_or_recover(&mut self, out: &mut Vec<Stmt>) {
        let start = self.pos;
        match self.statement() {
            Ok(s) => out.push(s),
            Err(Bail) => {
                // Keep a broken `v = ...;` as an assignment so later uses of `v` are not
                // reported as unknown names too.
                if let (Tok::Ident(name), Tok::Eq) = (&self.tokens[start].tok, self.peek_at(start + 1)) {
                    let t = &self.tokens[start];
                    let target = Ident { name: name.clone(), text: t.text.clone(), span: t.span };
                    out.push(Stmt::Assign { target, value: Expr::new(ExprKind::Number(f64::NAN), t.span) });
                }
                self.recover_statement();
                if self.pos == start {
                    self.bump();
                }
            }
        }
    }

    /// Statements up to one of `ends` (not consumed).
    fn block(&mut self, ends: &[Keyword], opener: &str) -> PResult<Vec<Stmt>> {
        let mut out = Vec::new();
        loop {
            match self.tok().clone() {
                Tok::Keyword(k) if ends.contains(&k) => return Ok(out),
                Tok::RBrace | Tok::Eof => {
                    let end = ends.last().map_or("", |k| k.as_str());
                    return self.expected(&format!("`{end}` to close this `{opener}`"));
                }
                // The object's final assignment right after an unclosed block.
                Tok::Ident(n) if n == self.object && self.final_assignment_follows() => {
                    let end = ends.last().map_or("", |k| k.as_str());
                    return self.expected(&format!("`{end}` to close this `{opener}`"));
                }
                Tok::Ident(n) if n == self.object => {
                    let span = self.span();
                    let _ = self.error::<()>(
                        span,
                        format!(
                            "the assignment to the object's name `{n}` must be the final statement of the object, outside `if` and `while`; assign a variable here and use it in the final statement"
                        ),
                    );
                    self.bump();
                    self.recover_statement();
                }
                _ => self.statement_or_recover(&mut out),
            }
        }
    }

    /// Whether the statement starting here is followed by the `}` that closes the object.
    fn final_assignment_follows(&self) -> bool {
        let rest = &self.tokens[self.pos..];
        let semi = rest.iter().position(|t| matches!(t.tok, Tok::Semi | Tok::RBrace | Tok::Eof));
        semi.is_some_and(|i| rest[i].tok == Tok::Semi && rest.get(i + 1).is_some_and(|t| t.tok == Tok::RBrace))
    }

    fn statement(&mut self) -> PResult<Stmt> {
        match self.tok().clone() {
            Tok::Keyword(Keyword::If) => self.nested(|p| p.if_statement()),
            Tok::Keyword(Keyword::While) => self.nested(|p| p.while_statement()),
            Tok::Ident(_) => self.assignment(),
            Tok::Keyword(Keyword::Array) => {
                self.error(self.span(), "array declarations must come before the first statement of the object")
            }
            _ => self.expected("a statement (an assignment, `if` or `while`)"),
        }
    }

    fn if_statement(&mut self) -> PResult<Stmt> {
        self.bump();
        let cond = self.condition_then(Keyword::Then)?;
        let then = self.block(&[Keyword::Else, Keyword::Endif], "if")?;
        let otherwise = if self.at_keyword(Keyword::Else) {
            self.bump();
            self.block(&[Keyword::Endif], "if")?
        } else {
            Vec::new()
        };
        self.expect_keyword(Keyword::Endif)?;
        self.expect(Tok::Semi, "`;` after `endif`")?;
        Ok(Stmt::If { cond, then, otherwise })
    }

    fn while_statement(&mut self) -> PResult<Stmt> {
        let span = self.bump().span;
        let cond = self.condition_then(Keyword::Loop)?;
        let body = self.block(&[Keyword::Endloop], "while")?;
        self.expect_keyword(Keyword::Endloop)?;
        self.expect(Tok::Semi, "`;` after `endloop`")?;
        Ok(Stmt::While { cond, body, span })
    }

    /// A condition and its `then` / `loop`. A malformed condition is reported and skipped up
    /// to the keyword, so the block after it is still checked.
    fn condition_then(&mut self, keyword: Keyword) -> PResult<Expr> {
        let parsed = self.condition().and_then(|c| self.expect_keyword(keyword).map(|()| c));
        parsed.or_else(|Bail| {
            while !matches!(self.tok(), Tok::Semi | Tok::RBrace | Tok::Eof) && !self.at_keyword(keyword) {
                self.bump();
            }
            if self.at_keyword(keyword) {
                self.bump();
                // A placeholder condition keeps the statement; the error is already reported.
                Ok(Expr::new(ExprKind::Number(0.0), self.prev_span()))
            } else {
                Err(Bail)
            }
        })
    }

    fn assignment(&mut self) -> PResult<Stmt> {
        let target = self.ident("a name")?;
        match self.tok() {
            Tok::LBracket => {
                self.bump();
                let index = self.expr(None)?;
                self.expect(Tok::RBracket, "`]` after the index")?;
                self.expect(Tok::Eq, "`=`")?;
                let value = self.expr(None)?;
                self.expect(Tok::Semi, "`;` after the assignment")?;
                Ok(Stmt::AssignItem { target, index, value })
            }
            Tok::Eq => {
                self.bump();
                if self.at(&Tok::LBracket) {
                    return self.list_assignment(target);
                }
                let value = self.expr(None)?;
                self.expect(Tok::Semi, "`;` after the assignment")?;
                Ok(Stmt::Assign { target, value })
            }
            Tok::LParen => self.error(
                target.span,
                format!("a call is not a statement; assign its value, as in `t = {}(...);`", target.text),
            ),
            _ => self.expected(&format!("`=` after `{}`", target.text)),
        }
    }

    /// `arr = [e1, ..., eN];` (the original allows only signed numbers as items).
    fn list_assignment(&mut self, target: Ident) -> PResult<Stmt> {
        let open = self.bump().span;
        let mut items = Vec::new();
        loop {
            items.push(self.expr(None)?);
            if !self.eat(&Tok::Comma) {
                break;
            }
        }
        let close = self.expect(Tok::RBracket, "`,` or `]` in the list")?;
        self.expect(Tok::Semi, "`;` after the list")?;
        Ok(Stmt::AssignList { target, items, span: open.to(close) })
    }

    // Conditions: cond = cmp {(and|or) cmp}; cmp = batom {relop batom};
    // batom = not batom | ( cond ) | expr.

    fn condition(&mut self) -> PResult<Expr> {
        let mut lhs = self.comparison()?;
        loop {
            let op = match self.tok() {
                Tok::Keyword(Keyword::And) => LogicOp::And,
                Tok::Keyword(Keyword::Or) => LogicOp::Or,
                Tok::Keyword(Keyword::Xor) => {
                    return self.error(self.span(), "`xor` is reserved but not an operator; use `and`, `or` and `not`")
                }
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.comparison()?;
            let span = lhs.span.to(rhs.span);
            lhs = self.node(ExprKind::Logic { op, lhs: Box::new(lhs), rhs: Box::new(rhs) }, span)?;
        }
    }

    fn comparison(&mut self) -> PResult<Expr> {
        let mut lhs = self.condition_atom()?;
        loop {
            let op = match self.tok() {
                Tok::Eq => CompareOp::Eq,
                Tok::Ne => CompareOp::Ne,
                Tok::Lt => CompareOp::Lt,
                Tok::Gt => CompareOp::Gt,
                Tok::Le => CompareOp::Le,
                Tok::Ge => CompareOp::Ge,
                _ => return Ok(lhs),
            };
            self.bump();
            if self.at(&Tok::Eq) {
                return self.error(self.span(), "`=` already means equality in a condition; write `a = b`");
            }
            let rhs = self.condition_atom()?;
            let span = lhs.span.to(rhs.span);
            lhs = self.node(ExprKind::Compare { op, lhs: Box::new(lhs), rhs: Box::new(rhs) }, span)?;
        }
    }

    fn condition_atom(&mut self) -> PResult<Expr> {
        self.nested(|p| match p.tok() {
            Tok::Keyword(Keyword::Not) => {
                let start = p.bump().span;
                let operand = p.condition_atom()?;
                let span = start.to(operand.span);
                p.node(ExprKind::Not(Box::new(operand)), span)
            }
            Tok::LParen => {
                let open = p.bump().span;
                let mut inner = p.condition()?;
                let close = p.expect(Tok::RParen, "`)`")?;
                inner.span = open.to(close);
                let plain = !matches!(inner.kind, ExprKind::Compare { .. } | ExprKind::Logic { .. } | ExprKind::Not(_));
                // `(a+b)*2 > c`: the original rejects it; a parenthesised expression that goes
                // on with an operator is read as the start of that expression.
                if plain && binary_level(p.tok()).is_some() {
                    p.expr(Some(inner))
                } else {
                    Ok(inner)
                }
            }
            _ => p.expr(None),
        })
    }

    // Expressions: the six set and additive operators share one level, then `* /`, then `^`
    // (left-associative), then unary operators, which bind tighter than `^`. `pre` is an
    // already parsed primary to continue from.

    fn expr(&mut self, pre: Option<Expr>) -> PResult<Expr> {
        self.binary_chain(pre, Level::Additive)
    }

    fn binary_chain(&mut self, pre: Option<Expr>, level: Level) -> PResult<Expr> {
        let mut lhs = self.operand(pre, level)?;
        while let Some((l, op)) = binary_level(self.tok()) {
            if l != level {
                break;
            }
            self.bump();
            let rhs = self.operand(None, level)?;
            let span = lhs.span.to(rhs.span);
            lhs = self.node(ExprKind::Binary { op, lhs: Box::new(lhs), rhs: Box::new(rhs) }, span)?;
        }
        Ok(lhs)
    }

    fn operand(&mut self, pre: Option<Expr>, level: Level) -> PResult<Expr> {
        match level {
            Level::Additive => self.binary_chain(pre, Level::Multiplicative),
            Level::Multiplicative => self.binary_chain(pre, Level::Power),
            Level::Power => {
                let signed = pre.is_none() && is_sign(self.tok());
                let operand = self.unary(pre)?;
                if signed && matches!(self.tok(), Tok::Caret) {
                    self.caret_after_sign_warning(operand.span);
                }
                Ok(operand)
            }
        }
    }

    fn caret_after_sign_warning(&mut self, span: Span) {
        self.diags.push(Diagnostic::warning(
            span,
            "a sign binds tighter than `^` in HyperFun, so `-x^2` is `(-x)^2`; write `-(x^2)` or `0 - x^2` for the negated power",
        ));
    }

    fn unary(&mut self, pre: Option<Expr>) -> PResult<Expr> {
        if let Some(p) = pre {
            return Ok(p);
        }
        let op = match self.tok() {
            Tok::Minus => UnaryOp::Neg,
            Tok::Plus => UnaryOp::Plus,
            Tok::Tilde => UnaryOp::Complement,
            _ => return self.primary(),
        };
        let start = self.bump().span;
        let operand = self.nested(|p| p.unary(None))?;
        let span = start.to(operand.span);
        self.node(ExprKind::Unary { op, operand: Box::new(operand) }, span)
    }

    fn primary(&mut self) -> PResult<Expr> {
        let span = self.span();
        match self.tok().clone() {
            Tok::Number(v) => {
                self.bump();
                Ok(Expr::new(ExprKind::Number(v), span))
            }
            Tok::Str(s) => {
                self.bump();
                Ok(Expr::new(ExprKind::Str(s), span))
            }
            Tok::LParen => self.nested(|p| {
                p.bump();
                let mut inner = p.expr(None)?;
                let close = p.expect(Tok::RParen, "`)`")?;
                inner.span = span.to(close);
                Ok(inner)
            }),
            // Already reported by the lexer.
            Tok::Invalid => {
                self.bump();
                Err(Bail)
            }
            // The final assignment after a statement that lacks its value.
            Tok::Ident(n) if n == self.object && *self.peek_at(self.pos + 1) == Tok::Eq => {
                self.expected("an expression")
            }
            Tok::Ident(_) => {
                let id = self.ident("a name")?;
                match self.tok() {
                    Tok::LBracket => self.nested(|p| {
                        p.bump();
                        let index = p.expr(None)?;
                        let close = p.expect(Tok::RBracket, "`]` after the index")?;
                        p.node(ExprKind::Index { array: id.clone(), index: Box::new(index) }, span.to(close))
                    }),
                    Tok::LParen => self.nested(|p| {
                        p.bump();
                        let mut args = Vec::new();
                        if !p.at(&Tok::RParen) {
                            loop {
                                args.push(p.expr(None)?);
                                if !p.eat(&Tok::Comma) {
                                    break;
                                }
                            }
                        }
                        let close = p.expect(Tok::RParen, "`,` or `)` in the argument list")?;
                        p.node(ExprKind::Call { callee: id.clone(), args }, span.to(close))
                    }),
                    _ => Ok(Expr::new(ExprKind::Name(id), span)),
                }
            }
            Tok::Eq if matches!(self.peek_at(self.pos + 1), Tok::Eq) => {
                self.error(span, "`==` is not HyperFun: `=` is the equality in a condition")
            }
            _ => self.expected("an expression"),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Level {
    Additive,
    Multiplicative,
    Power,
}

fn binary_level(tok: &Tok) -> Option<(Level, BinaryOp)> {
    Some(match tok {
        Tok::Plus => (Level::Additive, BinaryOp::Add),
        Tok::Minus => (Level::Additive, BinaryOp::Sub),
        Tok::Pipe => (Level::Additive, BinaryOp::Union),
        Tok::Amp => (Level::Additive, BinaryOp::Intersection),
        Tok::Backslash => (Level::Additive, BinaryOp::Difference),
        Tok::At => (Level::Additive, BinaryOp::Product),
        Tok::Star => (Level::Multiplicative, BinaryOp::Mul),
        Tok::Slash => (Level::Multiplicative, BinaryOp::Div),
        Tok::Caret => (Level::Power, BinaryOp::Pow),
        _ => return None,
    })
}

fn is_sign(tok: &Tok) -> bool {
    matches!(tok, Tok::Minus | Tok::Plus | Tok::Tilde)
}
