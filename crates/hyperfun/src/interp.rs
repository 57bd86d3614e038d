//! The reference interpreter: a deliberately simple tree walk over the checked program in f64,
//! statement by statement as the original evaluates it (right operands and last arguments
//! first, transformations in place, object calls by value with `s` copied back, EPS truth).
//! It is the oracle for every faster evaluator, so it stays obvious rather than fast.

use crate::ast::{BinaryOp, CompareOp, LogicOp, UnaryOp};
use crate::checked::{Arg, Expr, ExprKind, Object, Program, Stmt, S};
use crate::diag::Span;
use crate::library::{self, bool_value, truth, Args, Fault, FaultKind, Param, EPS};

/// Bounds on one evaluation, so that no model can run forever or overflow the stack.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Statements, loop tests and calls executed for one point.
    pub max_steps: u64,
    /// Expression and object-call nesting.
    pub max_nesting: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits { max_steps: 10_000_000, max_nesting: 1500 }
    }
}

/// A fault and where in the source it happened.
#[derive(Clone, Debug, PartialEq)]
pub struct RuntimeFault {
    pub fault: Fault,
    pub span: Span,
}

/// The value of the model at one point. At a faulted point `f` and every `s` are NaN.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    pub f: f64,
    pub s: Vec<f64>,
    pub fault: Option<RuntimeFault>,
}

/// A value or the fault that stops the point (boxed to keep the happy path small).
type Run<T> = Result<T, Box<RuntimeFault>>;

/// An array's items; `None` is an item not yet written.
type Items = Vec<Option<f64>>;

/// Evaluates object `object` of `program` at the point `x` with parameters `a`. Missing
/// coordinates and parameters are 0 (the original's default `a` is `[0]`), extra ones ignored.
pub fn evaluate(program: &Program, object: usize, x: &[f64], a: &[f64], limits: Limits) -> Evaluation {
    let target = &program.objects[object];
    let fill = |values: &[f64], size: usize| -> Items {
        (0..size).map(|i| Some(values.get(i).copied().unwrap_or(0.0))).collect()
    };
    let mut machine = Machine { program, limits, steps: 0, nesting: 0 };
    // `s` starts at 0 at every point: the original leaves the previous point's values there.
    let s = vec![Some(0.0); target.s_dim()];
    let run = machine.object(object, fill(x, target.x_dim()), fill(a, target.a_dim()), s, target.span);
    // IEEE arithmetic on infinities can still give NaN; report it rather than pass it on.
    let run = run.and_then(|(f, s)| {
        if f.is_nan() {
            let detail = "the model's value is not a number (an operation on infinite values, such as inf - inf)";
            fault_at(Fault::new(FaultKind::Domain, detail), target.result.span)
        } else {
            Ok((f, s))
        }
    });
    match run {
        Ok((f, s)) => Evaluation { f, s: s.into_iter().map(|v| v.unwrap_or(0.0)).collect(), fault: None },
        Err(fault) => Evaluation { f: f64::NAN, s: vec![f64::NAN; target.s_dim()], fault: Some(*fault) },
    }
}

fn fault_at<T>(fault: Fault, span: Span) -> Run<T> {
    Err(Box::new(RuntimeFault { fault, span }))
}

struct Machine<'p> {
    program: &'p Program,
    limits: Limits,
    steps: u64,
    nesting: usize,
}

/// The variables and arrays of one running object.
struct Frame<'p> {
    object: &'p Object,
    vars: Vec<Option<f64>>,
    arrays: Vec<Items>,
}

impl<'p> Machine<'p> {
    fn step(&mut self, span: Span) -> Run<()> {
        self.charge(1, span)
    }

    /// Counts `work` steps: a statement or call is one, copying or allocating an array one per
    /// item, so that big arrays in loops cannot stall a point either.
    fn charge(&mut self, work: usize, span: Span) -> Run<()> {
        self.steps += work as u64;
        if self.steps > self.limits.max_steps {
            return fault_at(
                Fault::new(
                    FaultKind::StepLimit,
                    format!(
                        "the evaluation of one point took more than {} steps (does a loop never end?)",
                        self.limits.max_steps
                    ),
                ),
                span,
            );
        }
        Ok(())
    }

    /// Runs an object on copies of its argument arrays; returns its value and its `s`.
    fn object(&mut self, index: usize, x: Items, a: Items, s: Items, span: Span) -> Run<(f64, Items)> {
        let object = &self.program.objects[index];
        self.charge(object.arrays.iter().map(|a| a.size).sum(), span)?;
        let mut arrays = vec![x, a, s];
        arrays.extend(object.arrays[3..].iter().map(|info| vec![None; info.size]));
        let mut frame = Frame { object, vars: vec![None; object.vars.len()], arrays };
        self.step(span)?;
        self.statements(&mut frame, &object.body)?;
        let f = self.expr(&mut frame, &object.result)?;
        let s = std::mem::take(&mut frame.arrays[S]);
        Ok((f, s))
    }

    fn statements(&mut self, frame: &mut Frame<'p>, stmts: &[Stmt]) -> Run<()> {
        stmts.iter().try_for_each(|s| self.statement(frame, s))
    }

    fn statement(&mut self, frame: &mut Frame<'p>, stmt: &Stmt) -> Run<()> {
        match stmt {
            Stmt::Assign { var, value } => {
                self.step(value.span)?;
                let v = self.expr(frame, value)?;
                frame.vars[*var] = Some(v);
            }
            Stmt::AssignItem { array, index, value } => {
                self.step(value.span)?;
                let v = self.expr(frame, value)?;
                let i = self.index(frame, *array, index)?;
                frame.arrays[*array][i] = Some(v);
            }
            Stmt::AssignList { array, items } => {
                for (i, item) in items.iter().enumerate() {
                    self.step(item.span)?;
                    let v = self.expr(frame, item)?;
                    frame.arrays[*array][i] = Some(v);
                }
            }
            Stmt::CopyArray { array, from, span } => {
                self.charge(frame.arrays[*from].len(), *span)?;
                frame.arrays[*array] = frame.arrays[*from].clone();
            }
            Stmt::If { cond, then, otherwise } => {
                self.step(cond.span)?;
                if truth(self.expr(frame, cond)?) {
                    self.statements(frame, then)?;
                } else {
                    self.statements(frame, otherwise)?;
                }
            }
            Stmt::While { cond, body, span } => loop {
                self.step(*span)?;
                if !truth(self.expr(frame, cond)?) {
                    break;
                }
                self.statements(frame, body)?;
            },
        }
        Ok(())
    }

    /// The 0-based position of `array[index]`, rounding the index half up.
    fn index(&mut self, frame: &mut Frame<'p>, array: usize, index: &Expr) -> Run<usize> {
        let v = self.expr(frame, index)?;
        let i = library::hf_round(v);
        let size = frame.arrays[array].len();
        if !(1.0..=size as f64).contains(&i) {
            let name = &frame.object.arrays[array].name;
            return fault_at(
                Fault::new(FaultKind::IndexOutOfRange, format!("index {v} is out of range for `{name}[{size}]`")),
                index.span,
            );
        }
        Ok(i as usize - 1)
    }

    fn expr(&mut self, frame: &mut Frame<'p>, e: &Expr) -> Run<f64> {
        self.nesting += 1;
        let result = if self.nesting > self.limits.max_nesting {
            fault_at(Fault::new(FaultKind::StepLimit, "the evaluation is nested too deeply"), e.span)
        } else {
            self.expr_inner(frame, e)
        };
        self.nesting -= 1;
        result
    }

    fn expr_inner(&mut self, frame: &mut Frame<'p>, e: &Expr) -> Run<f64> {
        let located = |r: Result<f64, Fault>| r.or_else(|fault| fault_at(fault, e.span));
        match &e.kind {
            ExprKind::Const(v) => Ok(*v),
            ExprKind::Var(var) => match frame.vars[*var] {
                Some(v) => Ok(v),
                None => {
                    let name = &frame.object.vars[*var];
                    fault_at(
                        Fault::new(
                            FaultKind::Uninitialised,
                            format!("the variable `{name}` is read before it is assigned"),
                        ),
                        e.span,
                    )
                }
            },
            ExprKind::Item { array, index } => {
                let i = self.index(frame, *array, index)?;
                match frame.arrays[*array][i] {
                    Some(v) => Ok(v),
                    None => {
                        let name = &frame.object.arrays[*array].name;
                        fault_at(
                            Fault::new(
                                FaultKind::Uninitialised,
                                format!("`{name}[{}]` is read before it is assigned", i + 1),
                            ),
                            e.span,
                        )
                    }
                }
            }
            ExprKind::Call { function, args } => {
                self.step(e.span)?;
                let mut values = vec![library::Arg::Real(0.0); args.len()];
                for (i, arg) in args.iter().enumerate().rev() {
                    values[i] = match arg {
                        Arg::Real(expr) => library::Arg::Real(self.expr(frame, expr)?),
                        Arg::Str(s) => library::Arg::Str(s.clone()),
                        Arg::Array(slot) => {
                            self.charge(frame.arrays[*slot].len(), e.span)?;
                            let read = function.params[i] != Param::ArrayOut;
                            library::Arg::Array(array_argument(frame, *slot, read, e.span)?)
                        }
                    };
                }
                let v = located((function.eval)(&mut Args(&mut values)))?;
                for (i, (arg, param)) in args.iter().zip(function.params).enumerate() {
                    if let (Arg::Array(slot), true, library::Arg::Array(items)) = (arg, param.writes(), &values[i]) {
                        frame.arrays[*slot] = items.iter().map(|v| Some(*v)).collect();
                    }
                }
                Ok(v)
            }
            ExprKind::ObjectCall { object, x, a, s } => {
                let callee = &self.program.objects[*object];
                let mut callee_s = vec![Some(0.0); callee.s_dim()];
                let common = callee_s.len().min(frame.arrays[*s].len());
                callee_s[..common].copy_from_slice(&frame.arrays[*s][..common]);
                let (xs, as_) = (frame.arrays[*x].clone(), frame.arrays[*a].clone());
                let (v, s_out) = self.object(*object, xs, as_, callee_s, e.span)?;
                frame.arrays[*s][..common].copy_from_slice(&s_out[..common]);
                Ok(v)
            }
            ExprKind::Unary { op, operand } => {
                let v = self.expr(frame, operand)?;
                Ok(match op {
                    UnaryOp::Neg | UnaryOp::Complement => -v,
                    UnaryOp::Plus => v,
                })
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let r = self.expr(frame, rhs)?;
                let l = self.expr(frame, lhs)?;
                located(binary(*op, l, r))
            }
            ExprKind::Compare { op, lhs, rhs } => {
                let r = self.expr(frame, rhs)?;
                let l = self.expr(frame, lhs)?;
                Ok(bool_value(match op {
                    CompareOp::Eq => (l - r).abs() < EPS,
                    CompareOp::Ne => (l - r).abs() >= EPS,
                    CompareOp::Lt => l < r,
                    CompareOp::Gt => l > r,
                    CompareOp::Le => l <= r,
                    CompareOp::Ge => l >= r,
                }))
            }
            ExprKind::Logic { op, lhs, rhs } => {
                // Both sides are evaluated: the original does not short-circuit.
                let r = truth(self.expr(frame, rhs)?);
                let l = truth(self.expr(frame, lhs)?);
                Ok(bool_value(match op {
                    LogicOp::And => l && r,
                    LogicOp::Or => l || r,
                }))
            }
            ExprKind::Not(operand) => Ok(bool_value(!truth(self.expr(frame, operand)?))),
        }
    }
}

/// The operators of §5 on two values (`l` is the left operand).
pub fn binary(op: BinaryOp, l: f64, r: f64) -> Result<f64, Fault> {
    Ok(match op {
        BinaryOp::Add => l + r,
        BinaryOp::Sub => l - r,
        BinaryOp::Mul => l * r,
        BinaryOp::Div => return library::divide(l, r),
        BinaryOp::Pow => return library::power(l, r),
        BinaryOp::Union => library::r_union(l, r),
        BinaryOp::Intersection | BinaryOp::Product => library::r_intersection(l, r),
        BinaryOp::Difference => library::r_difference(l, r),
    })
}

/// Copies an array argument; every item must be set unless the function only writes it.
fn array_argument(frame: &Frame, slot: usize, read: bool, span: Span) -> Run<Vec<f64>> {
    let items = &frame.arrays[slot];
    if read {
        if let Some(i) = items.iter().position(Option::is_none) {
            let name = &frame.object.arrays[slot].name;
            return fault_at(
                Fault::new(
                    FaultKind::Uninitialised,
                    format!("`{name}` is passed to a function while its item {} is not yet assigned", i + 1),
                ),
                span,
            );
        }
    }
    Ok(items.iter().map(|v| v.unwrap_or(0.0)).collect())
}

#[cfg(test)]
mod tests;
