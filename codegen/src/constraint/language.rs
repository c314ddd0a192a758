//! The constraint expression language: Rust syntax (parsed by `syn`) evaluated on the
//! symbolic scalar.
//!
//! A constraint is a block's statements: `let` bindings, then one expression whose value
//! gives the rows (a scalar is one row, a vector or an array several; arrays flatten).
//!
//! | form | value |
//! |---|---|
//! | `1`, `2.5`, `PI`, `t` | scalar constants; time |
//! | `+ - * /`, unary `-` | scalars, vectors (elementwise `±`, scaling), `rotation * v`, `R * R` |
//! | `sin cos tan exp ln sqrt abs`, `pow(a, b)`, `atan2(y, x)` | functions (also as methods: `x.sin()`) |
//! | `q("joint")`, `q(0)`, `qd("joint")`, `qd(0)` | joint coordinate / velocity, by name or index |
//! | `position("link")`, `position("link", [x, y, z])` | origin of a link (or a point on it, link coordinates) in the root frame |
//! | `velocity("link")`, `velocity("link", [x, y, z])` | linear velocity of that point, root frame |
//! | `angular_velocity("link")` | angular velocity of the link, root frame |
//! | `rotation("link")`, `axis("link", k)` | its rotation matrix (entries `r[i][j]`), its axis `k` (column `k`) |
//! | `v.x`, `v.y`, `v.z`, `v[i]`, `dot(a, b)`, `norm(a)`, `cross(a, b)`, `transpose(r)` | vector helpers |
//! | `param("radius")` | a named parameter: an argument of the generated function |
//! | `reference("qd", i)` | component `i` of a reference signal; its value and first two time derivatives are arguments |
//!
//! Errors carry the span of the offending tokens (the macro turns them into
//! `compile_error!` there; the Builder reports line and column).

use crate::diff;
use crate::graph::{Binary, Sym, Unary};
use crate::suggest::suggestion_among;
use gendyn_core::algo::{self, JacobianFrame, Work};
use gendyn_core::spatial::{Mat3, Transform, Vec3};
use gendyn_core::{Model, Scalar};
use proc_macro2::{Span, TokenStream};
use quote::ToTokens;
use syn::{BinOp, Expr, Lit, Stmt, UnOp};

/// Most levels of brackets (`(`, `[`, `{`) and prefix operators (`-`, `!`, `*`, `&`) one
/// constraint may nest. Parsing and evaluation recurse once per level, so the bound keeps a
/// malicious or generated text from overflowing the stack (128 levels parse and evaluate
/// on a 2 MiB thread); real constraints nest a handful of levels.
pub const MAX_NESTING: usize = 128;

/// Most tokens one constraint may have. A chain of binary operators nests one level per
/// operator in the parsed tree, so this bounds that depth too (and the work of the passes).
pub const MAX_TOKENS: usize = 4096;

/// Most components one reference signal may have (`reference("s", i)` needs
/// `i < MAX_REFERENCE_COMPONENTS`): the signal's width sizes the generated arguments and
/// the buffers of every caller.
pub const MAX_REFERENCE_COMPONENTS: usize = 1024;

/// Parse constraint text (a block's statements without the braces). Text nesting deeper
/// than [`MAX_NESTING`] or longer than [`MAX_TOKENS`] tokens is refused at the offending
/// token before the parser sees it.
pub fn parse(tokens: TokenStream) -> syn::Result<Vec<Stmt>> {
    check_size(&tokens)?;
    syn::parse::Parser::parse2(syn::Block::parse_within, tokens)
}

/// Walk the tokens without recursion: count them, and track the nesting of brackets and of
/// runs of prefix operators (an operator is a prefix one where no operand precedes it: at the
/// start of a group or after another operator), the two things the parser recurses on.
fn check_size(tokens: &TokenStream) -> syn::Result<()> {
    use proc_macro2::TokenTree;
    // Each open group: its remaining tokens, its depth, and whether an operand was the last
    // token seen in it (then `-` is binary) with the length of the current prefix run.
    struct Level {
        tokens: proc_macro2::token_stream::IntoIter,
        depth: usize,
        after_operand: bool,
        prefix_run: usize,
    }
    let mut stack = vec![Level {
        tokens: tokens.clone().into_iter(),
        depth: 0,
        after_operand: false,
        prefix_run: 0,
    }];
    let mut count = 0usize;
    while let Some(level) = stack.last_mut() {
        let Some(token) = level.tokens.next() else {
            stack.pop();
            if let Some(parent) = stack.last_mut() {
                parent.after_operand = true;
                parent.prefix_run = 0;
            }
            continue;
        };
        count += 1;
        if count > MAX_TOKENS {
            return Err(syn::Error::new(
                token.span(),
                format!("constraint too long: more than {MAX_TOKENS} tokens"),
            ));
        }
        let too_deep = |span: Span| {
            syn::Error::new(
                span,
                format!(
                    "constraint nested too deeply: more than {MAX_NESTING} levels of brackets and prefix operators"
                ),
            )
        };
        match token {
            TokenTree::Group(g) => {
                let depth = level.depth + level.prefix_run + 1;
                if depth > MAX_NESTING {
                    return Err(too_deep(g.span_open()));
                }
                stack.push(Level {
                    tokens: g.stream().into_iter(),
                    depth,
                    after_operand: false,
                    prefix_run: 0,
                });
            }
            TokenTree::Punct(p) => {
                let prefix = matches!(p.as_char(), '-' | '!' | '*' | '&') && !level.after_operand;
                if prefix {
                    level.prefix_run += 1;
                    if level.depth + level.prefix_run > MAX_NESTING {
                        return Err(too_deep(p.span()));
                    }
                } else {
                    level.prefix_run = 0;
                }
                level.after_operand = false;
            }
            TokenTree::Ident(_) | TokenTree::Literal(_) => {
                level.after_operand = true;
                level.prefix_run = 0;
            }
        }
    }
    Ok(())
}

/// A value of the language.
#[derive(Clone, Debug)]
enum Value {
    Scalar(Sym),
    Vector(Vec<Sym>),
    Matrix(Mat3<Sym>),
}

impl Value {
    fn kind(&self) -> String {
        match self {
            Value::Scalar(_) => "a scalar".into(),
            Value::Vector(v) => format!("a {}-vector", v.len()),
            Value::Matrix(_) => "a 3×3 matrix".into(),
        }
    }
}

/// One row of a constraint, before classification.
#[derive(Clone, Debug)]
pub struct RawRow {
    /// Its value.
    pub value: Sym,
    /// The tokens of the expression it came from (errors about the row span them all).
    pub tokens: TokenStream,
    /// That expression's text.
    pub source: String,
}

/// The symbolic inputs a constraint is evaluated on.
pub struct Inputs {
    /// Joint coordinates.
    pub q: Vec<Sym>,
    /// Joint velocities.
    pub qd: Vec<Sym>,
    /// Time.
    pub t: Sym,
    /// Parameters by name. While discovering (`grow`), unknown names are appended.
    pub params: Vec<(String, Sym)>,
    /// Reference components by (signal, index).
    pub references: Vec<((String, usize), Sym)>,
    /// Whether unknown parameters and references are created (the discovery pass).
    pub grow: bool,
}

const FUNCTIONS: [&str; 24] = [
    "sin",
    "cos",
    "tan",
    "exp",
    "ln",
    "sqrt",
    "abs",
    "pow",
    "atan2",
    "dot",
    "norm",
    "cross",
    "transpose",
    "q",
    "qd",
    "position",
    "velocity",
    "angular_velocity",
    "rotation",
    "axis",
    "param",
    "reference",
    "t",
    "PI",
];

struct Evaluator<'a> {
    model: &'a Model,
    work: Work<Sym>,
    inputs: &'a mut Inputs,
    env: Vec<(String, Value)>,
}

fn err(tokens: impl ToTokens, msg: impl std::fmt::Display) -> syn::Error {
    syn::Error::new_spanned(tokens, msg)
}

/// Readable text of an expression (token spacing tidied).
pub fn source_text(e: &impl ToTokens) -> String {
    let mut s = e.to_token_stream().to_string();
    for (from, to) in [
        (" . ", "."),
        (" (", "("),
        ("( ", "("),
        (" )", ")"),
        (" ,", ","),
        ("[ ", "["),
        (" ]", "]"),
        (" [", "["),
        ("- (", "-("),
    ] {
        s = s.replace(from, to);
    }
    for op in ["+(", "-(", "*(", "/(", "=(", ",("] {
        s = s.replace(op, &format!("{} (", &op[..1]));
    }
    s
}

/// Evaluate the statements into rows. Must be called inside the graph scope the inputs
/// belong to.
pub fn evaluate(model: &Model, stmts: &[Stmt], inputs: &mut Inputs) -> syn::Result<Vec<RawRow>> {
    let mut work = Work::new(model);
    algo::forward_kinematics(model, &mut work, &inputs.q)
        .expect("symbolic forward kinematics on a checked model");
    let mut ev = Evaluator {
        model,
        work,
        inputs,
        env: Vec::new(),
    };
    let Some((last, lets)) = stmts.split_last() else {
        return Err(syn::Error::new(
            Span::call_site(),
            "empty constraint: write the rows as an expression (an array for several rows)",
        ));
    };
    for s in lets {
        ev.statement(s)?;
    }
    let expr = match last {
        Stmt::Expr(e, None) => e,
        Stmt::Expr(e, Some(_)) => {
            return Err(err(
                e,
                "the rows are the last expression: remove the trailing `;`",
            ))
        }
        other => return Err(err(other, "the last statement must be the rows expression")),
    };
    let mut rows = Vec::new();
    let elems: Vec<&Expr> = match expr {
        Expr::Array(a) => a.elems.iter().collect(),
        e => vec![e],
    };
    for e in elems {
        let v = ev.expr(e)?;
        let (tokens, source) = (e.to_token_stream(), source_text(e));
        let push = |rows: &mut Vec<RawRow>, value| {
            rows.push(RawRow {
                value,
                tokens: tokens.clone(),
                source: source.clone(),
            })
        };
        match v {
            Value::Scalar(s) => push(&mut rows, s),
            Value::Vector(v) => v.into_iter().for_each(|s| push(&mut rows, s)),
            Value::Matrix(m) => m.0.iter().flatten().for_each(|&s| push(&mut rows, s)),
        }
    }
    if rows.is_empty() {
        return Err(err(
            expr,
            "the rows expression gives no rows: write at least one row",
        ));
    }
    Ok(rows)
}

impl Evaluator<'_> {
    fn statement(&mut self, s: &Stmt) -> syn::Result<()> {
        match s {
            Stmt::Local(l) => {
                let name = match &l.pat {
                    syn::Pat::Ident(p) if p.by_ref.is_none() && p.subpat.is_none() => {
                        p.ident.to_string()
                    }
                    other => return Err(err(other, "`let` binds one plain name, e.g. `let r = param(\"radius\");`")),
                };
                let Some(init) = &l.init else {
                    return Err(err(l, "`let` needs a value: `let name = expression;`"));
                };
                if init.diverge.is_some() {
                    return Err(err(l, "`let … else` is not supported"));
                }
                if FUNCTIONS.contains(&name.as_str()) {
                    return Err(err(&l.pat, format!("`{name}` is a built-in name; choose another")));
                }
                let v = self.expr(&init.expr)?;
                self.env.push((name, v));
                Ok(())
            }
            Stmt::Expr(e, Some(_)) => Err(err(
                e,
                "an expression statement has no effect: bind it with `let`, or make it the final rows expression",
            )),
            Stmt::Expr(e, None) => Err(err(e, "only the last expression gives the rows; separate rows with `,` inside `[…]`")),
            other => Err(err(other, "only `let` bindings and the rows expression are allowed")),
        }
    }

    /// The value of `e`. A constant that is not finite (`1e400`, `ln(0.0)`, `pow(q(0), 0 / 0)`)
    /// is an error at the smallest expression that gives it, as the evaluator would reject
    /// it at run time and the emitter would write `f64::NAN` into generated code.
    fn expr(&mut self, e: &Expr) -> syn::Result<Value> {
        let v = self.expr_unchecked(e)?;
        let constants_finite = match &v {
            Value::Scalar(s) => finite_or_symbolic(s),
            Value::Vector(v) => v.iter().all(finite_or_symbolic),
            Value::Matrix(m) => m.0.iter().flatten().all(finite_or_symbolic),
        };
        if constants_finite {
            Ok(v)
        } else {
            Err(err(
                e,
                "this expression is a constant that is not finite (NaN or infinite)",
            ))
        }
    }

    fn expr_unchecked(&mut self, e: &Expr) -> syn::Result<Value> {
        match e {
            Expr::Lit(l) => match &l.lit {
                Lit::Int(i) => Ok(Value::Scalar(Sym::from_f64(i.base10_parse::<f64>()?))),
                Lit::Float(f) => Ok(Value::Scalar(Sym::from_f64(f.base10_parse::<f64>()?))),
                Lit::Str(_) => Err(err(
                    e,
                    "a string is only allowed as a joint, link, parameter or signal name",
                )),
                _ => Err(err(e, "unsupported literal: use numbers")),
            },
            Expr::Paren(p) => self.expr(&p.expr),
            Expr::Group(g) => self.expr(&g.expr),
            Expr::Path(p) => {
                let Some(id) = p.path.get_ident() else {
                    return Err(err(e, "unknown name: paths are not supported"));
                };
                let name = id.to_string();
                if let Some((_, v)) = self.env.iter().rev().find(|(n, _)| *n == name) {
                    return Ok(v.clone());
                }
                match name.as_str() {
                    "t" => Ok(Value::Scalar(self.inputs.t)),
                    "PI" | "pi" => Ok(Value::Scalar(Sym::from_f64(std::f64::consts::PI))),
                    _ => {
                        let mut known: Vec<&str> = vec!["t", "PI"];
                        known.extend(self.env.iter().map(|(n, _)| n.as_str()));
                        Err(err(
                            e,
                            format!(
                                "unknown name `{name}`{}",
                                suggestion_among(&name, known, "names in scope")
                            ),
                        ))
                    }
                }
            }
            Expr::Unary(u) => match u.op {
                UnOp::Neg(_) => {
                    let v = self.expr(&u.expr)?;
                    Ok(scale(v, Sym::from_f64(-1.0)))
                }
                _ => Err(err(e, "only unary `-` is supported")),
            },
            Expr::Binary(b) => {
                let (x, y) = (self.expr(&b.left)?, self.expr(&b.right)?);
                arithmetic(&b.op, x, y).map_err(|m| err(e, m))
            }
            Expr::Array(a) => {
                let mut out = Vec::new();
                for el in &a.elems {
                    match self.expr(el)? {
                        Value::Scalar(s) => out.push(s),
                        Value::Vector(v) => out.extend(v),
                        Value::Matrix(_) => {
                            return Err(err(el, "a matrix cannot be an array element"))
                        }
                    }
                }
                Ok(Value::Vector(out))
            }
            Expr::Block(b) => {
                let saved = self.env.len();
                let r = match b.block.stmts.split_last() {
                    Some((Stmt::Expr(last, None), lets)) => {
                        for s in lets {
                            self.statement(s)?;
                        }
                        self.expr(last)
                    }
                    _ => Err(err(e, "a block must end with an expression")),
                };
                self.env.truncate(saved);
                r
            }
            Expr::Field(f) => {
                let v = self.expr(&f.base)?;
                let k = match &f.member {
                    syn::Member::Named(n) if n == "x" => 0,
                    syn::Member::Named(n) if n == "y" => 1,
                    syn::Member::Named(n) if n == "z" => 2,
                    _ => return Err(err(&f.member, "fields are `.x`, `.y`, `.z`")),
                };
                match v {
                    Value::Vector(v) if k < v.len() => Ok(Value::Scalar(v[k])),
                    other => Err(err(
                        e,
                        format!(
                            "`.{}` needs a vector with at least {} entries, not {}",
                            ["x", "y", "z"][k],
                            k + 1,
                            other.kind()
                        ),
                    )),
                }
            }
            Expr::Index(ix) => {
                let v = self.expr(&ix.expr)?;
                let i = index_literal(&ix.index)?;
                match v {
                    Value::Vector(v) if i < v.len() => Ok(Value::Scalar(v[i])),
                    Value::Matrix(m) if i < 3 => Ok(Value::Vector(m.row(i).0.to_vec())),
                    other => Err(err(
                        &ix.index,
                        format!("index {i} out of range for {}", other.kind()),
                    )),
                }
            }
            Expr::Call(c) => {
                let Expr::Path(p) = &*c.func else {
                    return Err(err(&c.func, "call a built-in function by name"));
                };
                let Some(id) = p.path.get_ident() else {
                    return Err(err(&c.func, "call a built-in function by name"));
                };
                let args: Vec<&Expr> = c.args.iter().collect();
                self.call(&id.to_string(), id, &args, e)
            }
            Expr::MethodCall(m) => {
                let mut args: Vec<&Expr> = vec![&m.receiver];
                args.extend(m.args.iter());
                self.call(&m.method.to_string(), &m.method, &args, e)
            }
            _ => Err(err(e, "unsupported expression in a constraint")),
        }
    }

    fn scalar(&mut self, e: &Expr) -> syn::Result<Sym> {
        match self.expr(e)? {
            Value::Scalar(s) => Ok(s),
            other => Err(err(e, format!("expected a scalar, found {}", other.kind()))),
        }
    }

    fn vector(&mut self, e: &Expr, len: Option<usize>) -> syn::Result<Vec<Sym>> {
        match self.expr(e)? {
            Value::Vector(v) if len.is_none_or(|n| v.len() == n) => Ok(v),
            other => Err(err(
                e,
                match len {
                    Some(n) => format!("expected a {n}-vector, found {}", other.kind()),
                    None => format!("expected a vector, found {}", other.kind()),
                },
            )),
        }
    }

    fn joint(&self, e: &Expr) -> syn::Result<usize> {
        let n = self.model.nv();
        match e {
            Expr::Lit(l) => match &l.lit {
                Lit::Str(s) => {
                    let name = s.value();
                    self.model.joint_index(&name).ok_or_else(|| {
                        err(
                            e,
                            format!(
                                "unknown joint `{name}`{}",
                                suggestion_among(
                                    &name,
                                    self.model.joint_names(),
                                    "joints with a coordinate"
                                )
                            ),
                        )
                    })
                }
                Lit::Int(_) => {
                    let i = index_literal(e)?;
                    if i < n {
                        Ok(i)
                    } else {
                        Err(err(
                            e,
                            format!("joint index {i} out of range: the robot has {n} coordinates"),
                        ))
                    }
                }
                _ => Err(err(e, "a joint is named by a string or a coordinate index")),
            },
            _ => Err(err(
                e,
                "a joint is named by a string literal or an integer literal",
            )),
        }
    }

    fn link(&self, e: &Expr) -> syn::Result<usize> {
        let name = string_literal(e, "a link")?;
        self.model.frame_index(&name).ok_or_else(|| {
            err(
                e,
                format!(
                    "unknown link `{name}`{}",
                    suggestion_among(&name, self.model.frame_names(), "links")
                ),
            )
        })
    }

    fn placement(&self, frame: usize) -> Transform<Sym> {
        algo::frame_placement(self.model, &self.work, frame).expect("frame index checked")
    }

    fn point(&mut self, args: &[&Expr]) -> syn::Result<Vec<Sym>> {
        let frame = self.link(args[0])?;
        let p = self.placement(frame);
        let offset = match args.get(1) {
            Some(a) => {
                let v = self.vector(a, Some(3))?;
                Vec3([v[0], v[1], v[2]])
            }
            None => Vec3::zero(),
        };
        Ok(p.act_point(offset).0.to_vec())
    }

    /// `ω` of a link in `WORLD`: the angular rows of its Jacobian times `q̇`.
    fn angular_velocity(&self, frame: usize) -> Vec<Sym> {
        let n = self.model.nv();
        let mut j = vec![Sym::zero(); 6 * n];
        algo::frame_jacobian(
            self.model,
            &self.work,
            frame,
            [0.0; 3],
            JacobianFrame::World,
            &mut j,
        )
        .expect("frame index checked");
        (3..6)
            .map(|r| (0..n).fold(Sym::zero(), |acc, c| acc + j[r + 6 * c] * self.inputs.qd[c]))
            .collect()
    }

    /// `param("name")`: the named parameter's input (created on first use in the first pass).
    fn parameter(&mut self, arg: &Expr) -> syn::Result<Sym> {
        let p = string_literal(arg, "a parameter")?;
        if syn::parse_str::<syn::Ident>(&p).is_err() {
            return Err(err(
                arg,
                format!("parameter name `{p}` must be a Rust identifier"),
            ));
        }
        if let Some((_, v)) = self.inputs.params.iter().find(|(n, _)| *n == p) {
            return Ok(*v);
        }
        assert!(
            self.inputs.grow,
            "parameter `{p}` not found in the second pass"
        );
        let v = crate::graph::Graph::input(format!("params.{p}"));
        self.inputs.params.push((p, v));
        Ok(v)
    }

    /// `reference("signal", i)`: that component's input (created on first use in the first
    /// pass).
    fn reference_component(&mut self, signal: &Expr, index: &Expr) -> syn::Result<Sym> {
        let key = (
            string_literal(signal, "a reference signal")?,
            index_literal(index)?,
        );
        if key.1 >= MAX_REFERENCE_COMPONENTS {
            return Err(err(
                index,
                format!(
                    "reference component {} out of range: a signal has at most {MAX_REFERENCE_COMPONENTS} components",
                    key.1
                ),
            ));
        }
        if let Some((_, v)) = self.inputs.references.iter().find(|(k, _)| *k == key) {
            return Ok(*v);
        }
        assert!(self.inputs.grow, "reference not found in the second pass");
        let v = crate::graph::Graph::input(format!("reference.{}[{}]", key.0, key.1));
        self.inputs.references.push((key, v));
        Ok(v)
    }

    fn call(
        &mut self,
        name: &str,
        at: &impl ToTokens,
        args: &[&Expr],
        whole: &Expr,
    ) -> syn::Result<Value> {
        let arity = |range: std::ops::RangeInclusive<usize>, what: &str| -> syn::Result<()> {
            if range.contains(&args.len()) {
                Ok(())
            } else {
                Err(err(
                    whole,
                    format!(
                        "`{name}` takes {what}, got {} argument{}",
                        args.len(),
                        if args.len() == 1 { "" } else { "s" }
                    ),
                ))
            }
        };
        let unary = |op: Unary| -> Option<Unary> { Some(op) };
        let elementary = match name {
            "sin" => unary(Unary::Sin),
            "cos" => unary(Unary::Cos),
            "tan" => unary(Unary::Tan),
            "exp" => unary(Unary::Exp),
            "ln" => unary(Unary::Ln),
            "sqrt" => unary(Unary::Sqrt),
            "abs" => unary(Unary::Abs),
            _ => None,
        };
        if let Some(op) = elementary {
            arity(1..=1, "1 argument")?;
            return Ok(Value::Scalar(self.scalar(args[0])?.apply(op)));
        }
        let s = Value::Scalar;
        match name {
            "pow" | "atan2" => {
                arity(2..=2, "2 arguments")?;
                let (a, b) = (self.scalar(args[0])?, self.scalar(args[1])?);
                let op = if name == "pow" {
                    Binary::Pow
                } else {
                    Binary::Atan2
                };
                Ok(s(a.apply2(op, b)))
            }
            "dot" => {
                arity(2..=2, "2 vectors")?;
                let a = self.vector(args[0], None)?;
                let b = self.vector(args[1], Some(a.len()))?;
                Ok(s(a
                    .iter()
                    .zip(&b)
                    .fold(Sym::zero(), |acc, (x, y)| acc + *x * *y)))
            }
            "norm" => {
                arity(1..=1, "1 vector")?;
                let a = self.vector(args[0], None)?;
                Ok(s(a.iter().fold(Sym::zero(), |acc, x| acc + *x * *x).sqrt()))
            }
            "cross" => {
                arity(2..=2, "2 3-vectors")?;
                let a = self.vector(args[0], Some(3))?;
                let b = self.vector(args[1], Some(3))?;
                Ok(Value::Vector(
                    Vec3([a[0], a[1], a[2]])
                        .cross(Vec3([b[0], b[1], b[2]]))
                        .0
                        .to_vec(),
                ))
            }
            "transpose" => {
                arity(1..=1, "1 matrix")?;
                match self.expr(args[0])? {
                    Value::Matrix(m) => Ok(Value::Matrix(m.transpose())),
                    other => Err(err(
                        args[0],
                        format!("expected a 3×3 matrix, found {}", other.kind()),
                    )),
                }
            }
            "q" | "qd" => {
                arity(1..=1, "1 argument (a joint name or coordinate index)")?;
                let j = self.joint(args[0])?;
                Ok(s(if name == "q" {
                    self.inputs.q[j]
                } else {
                    self.inputs.qd[j]
                }))
            }
            "position" => {
                arity(
                    1..=2,
                    "1 or 2 arguments (a link, optionally a point on it in link coordinates)",
                )?;
                Ok(Value::Vector(self.point(args)?))
            }
            "velocity" => {
                arity(
                    1..=2,
                    "1 or 2 arguments (a link, optionally a point on it in link coordinates)",
                )?;
                let p = self.point(args)?;
                let seed: Vec<(Sym, Sym)> = self
                    .inputs
                    .q
                    .iter()
                    .copied()
                    .zip(self.inputs.qd.iter().copied())
                    .collect();
                Ok(Value::Vector(diff::forward(&p, &seed)))
            }
            "angular_velocity" => {
                arity(1..=1, "1 argument (a link)")?;
                let frame = self.link(args[0])?;
                Ok(Value::Vector(self.angular_velocity(frame)))
            }
            "rotation" => {
                arity(1..=1, "1 argument (a link)")?;
                let frame = self.link(args[0])?;
                Ok(Value::Matrix(self.placement(frame).rot))
            }
            "axis" => {
                arity(2..=2, "2 arguments (a link and an axis index 0, 1 or 2)")?;
                let frame = self.link(args[0])?;
                let k = index_literal(args[1])?;
                if k > 2 {
                    return Err(err(args[1], "the axis index is 0 (x), 1 (y) or 2 (z)"));
                }
                Ok(Value::Vector(self.placement(frame).rot.col(k).0.to_vec()))
            }
            "param" => {
                arity(1..=1, "1 argument (the parameter's name)")?;
                Ok(s(self.parameter(args[0])?))
            }
            "reference" => {
                arity(2..=2, "2 arguments (a signal name and a component index)")?;
                Ok(s(self.reference_component(args[0], args[1])?))
            }
            _ => Err(err(
                at,
                format!(
                    "unknown function `{name}`{}",
                    suggestion_among(name, FUNCTIONS, "functions")
                ),
            )),
        }
    }
}

fn finite_or_symbolic(s: &Sym) -> bool {
    s.constant_value().is_none_or(f64::is_finite)
}

fn string_literal(e: &Expr, what: &str) -> syn::Result<String> {
    match e {
        Expr::Lit(syn::ExprLit {
            lit: Lit::Str(s), ..
        }) => Ok(s.value()),
        _ => Err(err(e, format!("expected {what} name as a string literal"))),
    }
}

fn index_literal(e: &Expr) -> syn::Result<usize> {
    match e {
        Expr::Lit(syn::ExprLit {
            lit: Lit::Int(i), ..
        }) => i.base10_parse::<usize>(),
        _ => Err(err(e, "expected a non-negative integer literal")),
    }
}

fn scale(v: Value, k: Sym) -> Value {
    match v {
        Value::Scalar(s) => Value::Scalar(s * k),
        Value::Vector(v) => Value::Vector(v.into_iter().map(|x| x * k).collect()),
        Value::Matrix(m) => Value::Matrix(m.scale(k)),
    }
}

fn arithmetic(op: &BinOp, x: Value, y: Value) -> Result<Value, String> {
    use Value::{Matrix as M, Scalar as S, Vector as V};
    let zip = |a: &[Sym], b: &[Sym], f: fn(Sym, Sym) -> Sym| {
        a.iter().zip(b).map(|(p, q)| f(*p, *q)).collect()
    };
    let mismatch =
        |verb: &str, x: &Value, y: &Value| format!("cannot {verb} {} and {}", x.kind(), y.kind());
    match op {
        BinOp::Add(_) | BinOp::Sub(_) => {
            let add = matches!(op, BinOp::Add(_));
            let f: fn(Sym, Sym) -> Sym = if add { |a, b| a + b } else { |a, b| a - b };
            match (&x, &y) {
                (S(a), S(b)) => Ok(S(f(*a, *b))),
                (V(a), V(b)) if a.len() == b.len() => Ok(V(zip(a, b, f))),
                (M(a), M(b)) => Ok(M(if add { a.add(b) } else { a.sub(b) })),
                _ => Err(mismatch(if add { "add" } else { "subtract" }, &x, &y)),
            }
        }
        BinOp::Mul(_) => match (x, y) {
            (S(a), v) | (v, S(a)) => Ok(scale(v, a)),
            (M(m), V(v)) if v.len() == 3 => Ok(V(m.mul_vec(Vec3([v[0], v[1], v[2]])).0.to_vec())),
            (M(a), M(b)) => Ok(M(a.mul_mat(&b))),
            (x, y) => Err(format!(
                "cannot multiply {} by {} (use `dot` or `cross` for vectors)",
                x.kind(),
                y.kind()
            )),
        },
        BinOp::Div(_) => match (x, y) {
            (S(s), S(a)) => Ok(S(s / a)),
            (V(v), S(a)) => Ok(V(v.into_iter().map(|x| x / a).collect())),
            (M(m), S(a)) => Ok(M(Mat3(m.0.map(|r| r.map(|x| x / a))))),
            (x, y) => Err(mismatch("divide", &x, &y).replace(" and ", " by ")),
        },
        _ => Err("unsupported operator: use + - * /, and functions such as `pow`".into()),
    }
}
