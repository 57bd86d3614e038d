//! The HyperFun language as wrmr implements it: lexer, parser, checker, diagnostics, the
//! library of callable names, and a reference interpreter.

pub mod library;
