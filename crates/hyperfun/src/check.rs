//! The checker: resolves every name of the syntax tree (variables by their first assignment
//! in the text, arrays, library functions, earlier objects), checks arity, argument kinds and
//! array sizes, and reports every independent error it finds.

use std::collections::{HashMap, HashSet};

use crate::ast;
use crate::checked::{self, Arg, ArrayInfo, Expr, ExprKind, Stmt, A, S, X};
use crate::diag::{Diagnostic, Span};
use crate::library::{self, hf_round, Function, Param};

/// The largest array, and the most array items one program may declare in all, so that no
/// model can exhaust memory while it is evaluated.
pub const MAX_ARRAY_SIZE: usize = 1 << 20;
pub const MAX_TOTAL_ARRAY_ITEMS: usize = 1 << 22;

pub fn check(program: &ast::Program, diags: &mut Vec<Diagnostic>) -> checked::Program {
    let all_names: HashSet<&str> = program.objects.iter().map(|o| o.name.name.as_str()).collect();
    let mut checker = Checker { diags, objects: Vec::new(), object_index: HashMap::new(), all_names, total_items: 0 };
    for object in &program.objects {
        checker.object(object);
    }
    checked::Program { objects: checker.objects }
}

struct Checker<'a, 'd> {
    diags: &'d mut Vec<Diagnostic>,
    objects: Vec<checked::Object>,
    /// Objects checked so far, by lower-cased name.
    object_index: HashMap<String, usize>,
    all_names: HashSet<&'a str>,
    total_items: usize,
}

/// The names of one object's body.
struct Scope<'o> {
    object: &'o ast::Object,
    arrays: Vec<ArrayInfo>,
    array_index: HashMap<String, usize>,
    vars: Vec<String>,
    var_index: HashMap<String, usize>,
    /// Every name assigned anywhere in the body, to tell "used before assigned" from "unknown".
    assigned: HashSet<String>,
}

impl<'o> Scope<'o> {
    fn array(&self, name: &str) -> Option<usize> {
        self.array_index.get(name).copied()
    }
}

impl Checker<'_, '_> {
    fn error(&mut self, span: Span, message: impl Into<String>) {
        self.diags.push(Diagnostic::error(span, message));
    }

    fn object(&mut self, object: &ast::Object) {
        let name = &object.name;
        if library::lookup(&name.name).is_some() {
            self.error(name.span, format!("`{}` is a library function and cannot name an object", name.text));
        }
        if self.object_index.contains_key(&name.name) {
            self.error(
                name.span,
                format!("an object named `{}` is already defined (object names must be unique)", name.text),
            );
        }

        let mut scope = Scope {
            object,
            arrays: Vec::new(),
            array_index: HashMap::new(),
            vars: Vec::new(),
            var_index: HashMap::new(),
            assigned: HashSet::new(),
        };
        let implicit_s = ast::ArrayDecl {
            name: ast::Ident { name: "s".into(), text: "s".into(), span: object.a.name.span },
            size: 1.0,
            size_span: object.a.size_span,
        };
        for decl in [&object.x, &object.a, object.s.as_ref().unwrap_or(&implicit_s)] {
            self.declare_array(&mut scope, decl);
        }
        for decl in &object.arrays {
            self.array_declaration(&mut scope, decl);
        }
        collect_assigned(&object.body, &mut scope.assigned);

        let body = self.statements(&mut scope, &object.body);
        let result = match &object.result {
            Some(e) => self.value(&mut scope, e),
            None => Expr { kind: ExprKind::Const(f64::NAN), span: object.span },
        };
        let index = self.objects.len();
        self.object_index.entry(name.name.clone()).or_insert(index);
        self.objects.push(checked::Object {
            name: name.text.clone(),
            arrays: scope.arrays,
            vars: scope.vars,
            body,
            result,
            span: object.span,
        });
    }

    fn array_declaration(&mut self, scope: &mut Scope, decl: &ast::ArrayDecl) {
        let id = &decl.name;
        let problem = if matches!(id.name.as_str(), "x" | "a" | "s") {
            Some(format!("`{}` is a parameter array of every object and cannot be declared again", id.text))
        } else if library::lookup(&id.name).is_some() {
            Some(format!("`{}` is a library function and cannot name an array", id.text))
        } else if id.name == scope.object.name.name {
            Some(format!("`{}` is the object's name and cannot name an array", id.text))
        } else if scope.array(&id.name).is_some() {
            Some(format!("the array `{}` is declared twice", id.text))
        } else {
            None
        };
        match problem {
            Some(message) => self.error(id.span, message),
            None => self.declare_array(scope, decl),
        }
    }

    fn declare_array(&mut self, scope: &mut Scope, decl: &ast::ArrayDecl) {
        let rounded = hf_round(decl.size);
        let size = if !(1.0..=MAX_ARRAY_SIZE as f64).contains(&rounded) {
            self.error(
                decl.size_span,
                format!(
                    "the size of `{}` must be a whole number from 1 to {MAX_ARRAY_SIZE}, not {}",
                    decl.name.text, decl.size
                ),
            );
            1
        } else {
            rounded as usize
        };
        self.total_items += size;
        if self.total_items > MAX_TOTAL_ARRAY_ITEMS && self.total_items - size <= MAX_TOTAL_ARRAY_ITEMS {
            self.error(
                decl.size_span,
                format!("the model declares more than {MAX_TOTAL_ARRAY_ITEMS} array items in all"),
            );
        }
        scope.array_index.insert(decl.name.name.clone(), scope.arrays.len());
        scope.arrays.push(ArrayInfo { name: decl.name.text.clone(), size });
    }

    fn statements(&mut self, scope: &mut Scope, stmts: &[ast::Stmt]) -> Vec<Stmt> {
        stmts.iter().filter_map(|s| self.statement(scope, s)).collect()
    }

    fn statement(&mut self, scope: &mut Scope, stmt: &ast::Stmt) -> Option<Stmt> {
        match stmt {
            ast::Stmt::Assign { target, value } => self.assign(scope, target, value),
            ast::Stmt::AssignItem { target, index, value } => {
                let array = self.writable_array(scope, target);
                let index = self.index(scope, index, array);
                let value = self.value(scope, value);
                Some(Stmt::AssignItem { array: array?, index, value })
            }
            ast::Stmt::AssignList { target, items, span } => {
                let array = self.writable_array(scope, target);
                let items: Vec<Expr> = items.iter().map(|e| self.value(scope, e)).collect();
                let array = array?;
                let size = scope.arrays[array].size;
                if items.len() != size {
                    self.error(
                        *span,
                        format!(
                            "array size mismatch: `{}` has {size} items but the list has {}",
                            target.text,
                            items.len()
                        ),
                    );
                    return None;
                }
                Some(Stmt::AssignList { array, items })
            }
            ast::Stmt::If { cond, then, otherwise } => {
                let cond = self.value(scope, cond);
                let then = self.statements(scope, then);
                let otherwise = self.statements(scope, otherwise);
                Some(Stmt::If { cond, then, otherwise })
            }
            ast::Stmt::While { cond, body, span } => {
                let cond = self.value(scope, cond);
                let body = self.statements(scope, body);
                Some(Stmt::While { cond, body, span: *span })
            }
        }
    }

    fn assign(&mut self, scope: &mut Scope, target: &ast::Ident, value: &ast::Expr) -> Option<Stmt> {
        if let Some(array) = scope.array(&target.name) {
            let writable = self.writable_array(scope, target)?;
            let from = value.as_name().and_then(|n| scope.array(&n.name).map(|i| (n, i)));
            let Some((from_name, from)) = from else {
                self.value(scope, value);
                self.error(
                    target.span,
                    format!(
                        "`{}` is an array: assign its items (`{0}[1] = ...;`), a list (`{0} = [1, 2, 3];`) or another array of its size",
                        target.text
                    ),
                );
                return None;
            };
            let (to_size, from_size) = (scope.arrays[array].size, scope.arrays[from].size);
            if to_size != from_size {
                self.error(
                    value.span,
                    format!(
                        "array size mismatch: `{}` has {to_size} items but `{}` has {from_size}",
                        target.text, from_name.text
                    ),
                );
                return None;
            }
            return Some(Stmt::CopyArray { array: writable, from, span: value.span });
        }
        if library::lookup(&target.name).is_some() {
            self.value(scope, value);
            self.error(target.span, format!("`{}` is a library function and cannot be a variable", target.text));
            return None;
        }
        let var = match scope.var_index.get(&target.name) {
            Some(&v) => v,
            None => {
                scope.var_index.insert(target.name.clone(), scope.vars.len());
                scope.vars.push(target.text.clone());
                scope.vars.len() - 1
            }
        };
        let value = self.value(scope, value);
        Some(Stmt::Assign { var, value })
    }

    /// An array a statement may write: `s` or a declared array, not `x` or `a`.
    fn writable_array(&mut self, scope: &Scope, target: &ast::Ident) -> Option<usize> {
        match scope.array(&target.name) {
            Some(X) | Some(A) => {
                self.error(
                    target.span,
                    format!(
                        "`{}` cannot be assigned: the coordinates `x` and parameters `a` are read-only (copy them into a declared array to change them)",
                        target.text
                    ),
                );
                None
            }
            Some(i) => Some(i),
            None if scope.var_index.contains_key(&target.name) => {
                self.error(target.span, format!("`{}` is a variable, not an array", target.text));
                None
            }
            None => {
                self.error(
                    target.span,
                    format!("unknown array `{}`; declare it at the top of the body with `array {0}[N];`", target.text),
                );
                None
            }
        }
    }

    fn index(&mut self, scope: &mut Scope, index: &ast::Expr, array: Option<usize>) -> Expr {
        let index = self.value(scope, index);
        if let (ExprKind::Const(v), Some(array)) = (&index.kind, array) {
            let info = &scope.arrays[array];
            let i = hf_round(*v);
            if !(1.0..=info.size as f64).contains(&i) {
                self.error(index.span, format!("index {v} is out of range for `{}[{}]`", info.name, info.size));
            }
        }
        index
    }

    /// Resolves an expression used as a number.
    fn value(&mut self, scope: &mut Scope, e: &ast::Expr) -> Expr {
        let kind = match &e.kind {
            ast::ExprKind::Number(v) => ExprKind::Const(*v),
            ast::ExprKind::Str(_) => {
                self.error(e.span, "a string is only allowed as an argument of a function that takes one");
                ExprKind::Const(f64::NAN)
            }
            ast::ExprKind::Name(id) => self.name(scope, id),
            ast::ExprKind::Index { array, index } => {
                let slot = self.readable_array(scope, array);
                let index = self.index(scope, index, slot);
                match slot {
                    Some(array) => ExprKind::Item { array, index: Box::new(index) },
                    None => ExprKind::Const(f64::NAN),
                }
            }
            ast::ExprKind::Call { callee, args } => self.call(scope, callee, args, e.span),
            ast::ExprKind::Unary { op, operand } => {
                ExprKind::Unary { op: *op, operand: Box::new(self.value(scope, operand)) }
            }
            ast::ExprKind::Binary { op, lhs, rhs } => ExprKind::Binary {
                op: *op,
                lhs: Box::new(self.value(scope, lhs)),
                rhs: Box::new(self.value(scope, rhs)),
            },
            ast::ExprKind::Compare { op, lhs, rhs } => ExprKind::Compare {
                op: *op,
                lhs: Box::new(self.value(scope, lhs)),
                rhs: Box::new(self.value(scope, rhs)),
            },
            ast::ExprKind::Logic { op, lhs, rhs } => ExprKind::Logic {
                op: *op,
                lhs: Box::new(self.value(scope, lhs)),
                rhs: Box::new(self.value(scope, rhs)),
            },
            ast::ExprKind::Not(operand) => ExprKind::Not(Box::new(self.value(scope, operand))),
        };
        Expr { kind, span: e.span }
    }

    fn name(&mut self, scope: &Scope, id: &ast::Ident) -> ExprKind {
        if let Some(&v) = scope.var_index.get(&id.name) {
            return ExprKind::Var(v);
        }
        let message = if scope.array(&id.name).is_some() {
            format!("`{}` is an array; read an item, as in `{0}[1]`", id.text)
        } else if id.name == scope.object.name.name {
            format!("`{}` is this object's name; it is set only by the final assignment", id.text)
        } else if library::lookup(&id.name).is_some() {
            format!("`{}` is a function; call it, as in `{0}(...)`", id.text)
        } else if self.object_index.contains_key(&id.name) {
            format!("`{}` is an object; call it with arrays, as in `{0}(x, a)`", id.text)
        } else if scope.assigned.contains(&id.name) {
            format!(
                "`{}` is used before it is assigned (a variable is declared by its first assignment in the text)",
                id.text
            )
        } else {
            let candidates = scope.vars.iter().map(|v| v.to_ascii_lowercase());
            format!("unknown name `{}`{}", id.text, suggestion(&id.name, candidates))
        };
        self.error(id.span, message);
        ExprKind::Const(f64::NAN)
    }

    fn readable_array(&mut self, scope: &Scope, id: &ast::Ident) -> Option<usize> {
        if let Some(i) = scope.array(&id.name) {
            return Some(i);
        }
        let message = if scope.var_index.contains_key(&id.name) {
            format!("`{}` is a variable, not an array", id.text)
        } else {
            format!("unknown array `{}`; declare it at the top of the body with `array {0}[N];`", id.text)
        };
        self.error(id.span, message);
        None
    }

    fn call(&mut self, scope: &mut Scope, callee: &ast::Ident, args: &[ast::Expr], span: Span) -> ExprKind {
        if let Some(function) = library::lookup(&callee.name) {
            return self.function_call(scope, function, args, span);
        }
        if let Some(&object) = self.object_index.get(&callee.name) {
            return self.object_call(scope, object, callee, args, span);
        }
        let message = if callee.name == scope.object.name.name {
            format!("an object cannot call itself (`{}`)", callee.text)
        } else if self.all_names.contains(callee.name.as_str()) {
            format!(
                "the object `{}` is defined later in the file; an object can only call objects defined before it",
                callee.text
            )
        } else {
            let candidates =
                library::functions().map(|f| f.name.to_ascii_lowercase()).chain(self.object_index.keys().cloned());
            format!("unknown function or object `{}`{}", callee.text, suggestion(&callee.name, candidates))
        };
        self.error(callee.span, message);
        for arg in args {
            if arg.as_name().is_none() {
                self.value(scope, arg);
            }
        }
        ExprKind::Const(f64::NAN)
    }

    fn function_call(
        &mut self,
        scope: &mut Scope,
        function: &'static Function,
        args: &[ast::Expr],
        span: Span,
    ) -> ExprKind {
        let mut ok = true;
        if args.len() != function.params.len() {
            let kinds: Vec<&str> = function
                .params
                .iter()
                .map(|p| {
                    if p.is_array() {
                        "array"
                    } else if *p == Param::Str {
                        "string"
                    } else {
                        "number"
                    }
                })
                .collect();
            self.error(
                span,
                format!(
                    "`{}` takes {} argument{} ({}), not {}",
                    function.name,
                    kinds.len(),
                    if kinds.len() == 1 { "" } else { "s" },
                    kinds.join(", "),
                    args.len()
                ),
            );
            ok = false;
        }
        let mut resolved = Vec::with_capacity(args.len());
        let mut sizes = Vec::with_capacity(args.len());
        for (i, (arg, param)) in args.iter().zip(function.params).enumerate() {
            let position = i + 1;
            match param {
                p if p.is_array() => match arg.as_name().and_then(|n| scope.array(&n.name)) {
                    Some(slot) => {
                        sizes.push(scope.arrays[slot].size);
                        resolved.push(Arg::Array(slot));
                    }
                    None => {
                        let what = match arg.as_name() {
                            Some(n) if scope.var_index.contains_key(&n.name) => format!("`{}` is a number", n.text),
                            Some(n) => format!("`{}` is not an array of this object", n.text),
                            None => "an expression was given".to_string(),
                        };
                        self.error(
                            arg.span,
                            format!(
                                "argument {position} of `{}` must be an array name (`x`, `a`, `s` or a declared array), but {what}",
                                function.name
                            ),
                        );
                        ok = false;
                    }
                },
                Param::Str => match &arg.kind {
                    ast::ExprKind::Str(s) => {
                        sizes.push(0);
                        resolved.push(Arg::Str(s.clone()));
                    }
                    _ => {
                        self.error(arg.span, format!("argument {position} of `{}` must be a string", function.name));
                        ok = false;
                    }
                },
                _ => {
                    if let Some(n) = arg.as_name().filter(|n| scope.array(&n.name).is_some()) {
                        self.error(
                            arg.span,
                            format!(
                                "argument {position} of `{}` must be a number, but `{}` is an array",
                                function.name, n.text
                            ),
                        );
                        ok = false;
                        continue;
                    }
                    sizes.push(0);
                    resolved.push(Arg::Real(self.value(scope, arg)));
                }
            }
        }
        if ok {
            if let Err(message) = (function.check_sizes)(&sizes) {
                self.error(span, format!("`{}`: {message}", function.name));
                ok = false;
            }
        }
        if ok {
            ExprKind::Call { function, args: resolved }
        } else {
            ExprKind::Const(f64::NAN)
        }
    }

    fn object_call(
        &mut self,
        scope: &mut Scope,
        object: usize,
        callee: &ast::Ident,
        args: &[ast::Expr],
        span: Span,
    ) -> ExprKind {
        if !(2..=3).contains(&args.len()) {
            self.error(
                span,
                format!(
                    "the object `{}` is called with two or three arrays, as in `{0}(x, a)` or `{0}(x, a, s)`",
                    callee.text
                ),
            );
            return ExprKind::Const(f64::NAN);
        }
        let target = &self.objects[object];
        let wanted = [("x", target.x_dim()), ("a", target.a_dim()), ("s", target.s_dim())];
        let mut slots = [X, A, S];
        let mut ok = true;
        for (i, arg) in args.iter().enumerate() {
            let Some((name, slot)) = arg.as_name().and_then(|n| scope.array(&n.name).map(|s| (n, s))) else {
                self.error(
                    arg.span,
                    format!("argument {} of the object `{}` must be an array name", i + 1, callee.text),
                );
                ok = false;
                continue;
            };
            let (param, size) = wanted[i];
            let have = scope.arrays[slot].size;
            if have != size {
                self.error(
                    arg.span,
                    format!(
                        "array size mismatch: `{}` has {have} items but `{}` takes {param}[{size}]",
                        name.text, callee.text
                    ),
                );
                ok = false;
            }
            slots[i] = slot;
        }
        if ok {
            ExprKind::ObjectCall { object, x: slots[0], a: slots[1], s: slots[2] }
        } else {
            ExprKind::Const(f64::NAN)
        }
    }
}

/// Every scalar name the statements assign, at any depth.
fn collect_assigned(stmts: &[ast::Stmt], out: &mut HashSet<String>) {
    for stmt in stmts {
        match stmt {
            ast::Stmt::Assign { target, .. } => {
                out.insert(target.name.clone());
            }
            ast::Stmt::If { then, otherwise, .. } => {
                collect_assigned(then, out);
                collect_assigned(otherwise, out);
            }
            ast::Stmt::While { body, .. } => collect_assigned(body, out),
            ast::Stmt::AssignItem { .. } | ast::Stmt::AssignList { .. } => {}
        }
    }
}

/// "; did you mean `hfsphere`?" for the nearest candidate within two edits (one per three
/// letters, so that short names do not suggest unrelated ones).
fn suggestion(name: &str, candidates: impl Iterator<Item = String>) -> String {
    candidates
        .map(|c| (edit_distance(name, &c), c))
        .filter(|(d, c)| *d <= (c.chars().count() / 3).min(2))
        .min()
        .map(|(_, c)| format!("; did you mean `{c}`?"))
        .unwrap_or_default()
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}
