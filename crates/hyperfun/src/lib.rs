//! The HyperFun language as wrmr implements it (LANGUAGE.md, with the deviations listed in
//! docs/COMPATIBILITY.md): [`lexer`], [`parser`] into the [`ast`], the [`check`]er into a
//! [`checked::Program`], [`diag`]nostics, the [`library`] of callable names, and the
//! reference interpreter [`interp`].
//!
//! ```
//! use hyperfun::{compile, SourceFile};
//! let source = SourceFile::new("ball.hf", "ball(x[3], a[1]) { array c[3]; c = [0, 0, 0]; ball = hfSphere(x, c, 2); }");
//! let compiled = compile(&source);
//! let program = compiled.program.expect("no errors");
//! let object = program.select(None).unwrap();
//! let at_origin = hyperfun::interp::evaluate(&program, object, &[0.0, 0.0, 0.0], &[], Default::default());
//! assert_eq!(at_origin.f, 4.0);
//! ```

pub mod ast;
pub mod check;
pub mod checked;
pub mod diag;
pub mod interp;
pub mod lexer;
pub mod library;
pub mod params;
pub mod parser;

pub use diag::{Diagnostic, Severity, SourceFile, Span};

/// The largest model source accepted.
pub const MAX_SOURCE_BYTES: usize = 8 << 20;

/// The most diagnostics one file reports: after this many the compiler adds one "too many
/// errors" error (or "too many warnings" warning, when none is an error) and reports no more, so a file full of garbage costs time and bytes in
/// proportion to this, not to its length.
pub const MAX_DIAGNOSTICS: usize = 100;

/// The outcome of compiling one source file: the program if there was no error, and every
/// diagnostic (warnings too) in source order.
#[derive(Debug)]
pub struct Compiled {
    pub program: Option<checked::Program>,
    pub diagnostics: Vec<Diagnostic>,
}

impl Compiled {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// Lexes, parses and checks a model, reporting every independent problem it finds.
pub fn compile(source: &SourceFile) -> Compiled {
    if source.text.len() > MAX_SOURCE_BYTES {
        let d = Diagnostic::error(
            Span::new(0, 0),
            format!("the model is {} bytes long; the limit is {MAX_SOURCE_BYTES}", source.text.len()),
        );
        return Compiled { program: None, diagnostics: vec![d] };
    }
    if let Some(d) = diag::not_hyperfun(&source.text) {
        return Compiled { program: None, diagnostics: vec![d] };
    }
    let mut diagnostics = Vec::new();
    let tokens = lexer::lex(&source.text, &mut diagnostics);
    let ast = parser::parse(&tokens, &mut diagnostics);
    let program = check::check(&ast, &mut diagnostics);
    if ast.objects.len() > 1 && !ast.objects.iter().any(|o| o.name.name == "my_model") {
        let first = &ast.objects[0].name;
        diagnostics.push(Diagnostic::warning(
            first.span,
            format!(
                "no object is named `my_model`, so the first object `{}` is the model; name the main object `my_model`",
                first.text
            ),
        ));
    }
    diagnostics.sort_by_key(|d| d.span.start);
    if diagnostics.len() > MAX_DIAGNOSTICS {
        // Decided before the cut: an error past it still fails the file.
        let failed = diagnostics.iter().any(Diagnostic::is_error);
        let at = diagnostics[MAX_DIAGNOSTICS].span;
        diagnostics.truncate(MAX_DIAGNOSTICS);
        let last = if failed {
            Diagnostic::error(at, format!("too many errors; stopping after the first {MAX_DIAGNOSTICS} problems"))
        } else {
            Diagnostic::warning(at, format!("too many warnings; stopping after the first {MAX_DIAGNOSTICS}"))
        };
        diagnostics.push(last);
    }
    let failed = diagnostics.iter().any(Diagnostic::is_error);
    Compiled { program: (!failed).then_some(program), diagnostics }
}
