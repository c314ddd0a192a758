//! Symbolic differentiation over the [`Graph`]: forward mode (one sweep per input) and
//! reverse mode (one sweep per output). A full Jacobian costs about min(inputs, outputs)
//! sweeps, so [`jacobian`] picks the cheaper mode. Derivative nodes are built in the same
//! graph, so they share subexpressions with the values and with each other (hash-consing),
//! and the simplifications apply to them (zeros vanish).

use crate::graph::{Binary, Graph, Node, NodeId, Sym, Unary};
use gendyn_core::Scalar;

fn sym_of(id: NodeId) -> Sym {
    Graph::current_handle(id)
}

/// `∂node/∂inputs · direction`, given the tangents of the operands (forward rule).
fn tangent(id: NodeId, dot: &[Option<Sym>]) -> Option<Sym> {
    let node = Graph::current_node(id);
    let d = |x: NodeId| dot[x as usize];
    let me = sym_of(id);
    match node {
        Node::Const(_) | Node::Input(_) => None,
        Node::Unary(op, a) => {
            let da = d(a)?;
            let x = sym_of(a);
            Some(match op {
                Unary::Neg => -da,
                Unary::Sin => x.apply(Unary::Cos) * da,
                Unary::Cos => -(x.apply(Unary::Sin) * da),
                Unary::Sqrt => da * Sym::from_f64(0.5) / me,
                Unary::Exp => me * da,
                Unary::Ln => da / x,
                // d|x| = (x/|x|) dx (undefined at 0, as the function's derivative is)
                Unary::Abs => x / me * da,
                Unary::Tan => (Sym::from_f64(1.0) + me * me) * da,
            })
        }
        Node::Binary(op, a, b) => {
            let (da, db) = (d(a), d(b));
            if da.is_none() && db.is_none() {
                return None;
            }
            let (x, y) = (sym_of(a), sym_of(b));
            let zero = || Sym::from_f64(0.0);
            let (da0, db0) = (da.unwrap_or_else(zero), db.unwrap_or_else(zero));
            Some(match op {
                Binary::Add => da0 + db0,
                Binary::Sub => da0 - db0,
                Binary::Mul => da0 * y + x * db0,
                // d(x/y) = (dx − (x/y) dy) / y
                Binary::Div => (da0 - me * db0) / y,
                Binary::Pow => {
                    let base = match y.constant_value() {
                        Some(c) => y * x.apply2(Binary::Pow, Sym::from_f64(c - 1.0)) * da0,
                        None => y * x.apply2(Binary::Pow, y - Sym::from_f64(1.0)) * da0,
                    };
                    if db.is_some() {
                        base + x.apply(Unary::Ln) * me * db0
                    } else {
                        base
                    }
                }
                // atan2(x, y): (y dx − x dy) / (x² + y²)
                Binary::Atan2 => (y * da0 - x * db0) / (x * x + y * y),
            })
        }
    }
}

/// Forward mode: the directional derivative of `outputs` along `seed` (input node → its
/// tangent). Must be called inside the graph's scope.
pub fn forward(outputs: &[Sym], seed: &[(Sym, Sym)]) -> Vec<Sym> {
    let n = Graph::current_len();
    let mut dot: Vec<Option<Sym>> = vec![None; n];
    for (x, t) in seed {
        dot[x.node() as usize] = Some(*t);
    }
    let live = Graph::current_live(outputs);
    for id in 0..n {
        if live[id] && dot[id].is_none() {
            dot[id] = tangent(id as NodeId, &dot);
        }
    }
    outputs
        .iter()
        .map(|o| dot[o.node() as usize].unwrap_or_else(|| Sym::from_f64(0.0)))
        .collect()
}

/// Reverse mode: the gradient of `Σ weightᵢ · outputᵢ` with respect to `inputs`.
pub fn reverse(outputs: &[(Sym, Sym)], inputs: &[Sym]) -> Vec<Sym> {
    {
        let n = Graph::current_len();
        let roots: Vec<Sym> = outputs.iter().map(|(o, _)| *o).collect();
        let live = Graph::current_live(&roots);
        let mut adj: Vec<Option<Sym>> = vec![None; n];
        let add = |adj: &mut Vec<Option<Sym>>, id: NodeId, v: Sym| {
            let slot = &mut adj[id as usize];
            *slot = Some(match *slot {
                Some(s) => s + v,
                None => v,
            });
        };
        for (o, w) in outputs {
            add(&mut adj, o.node(), *w);
        }
        for id in (0..n).rev() {
            if !live[id] {
                continue;
            }
            let Some(bar) = adj[id] else { continue };
            let me = sym_of(id as NodeId);
            match Graph::current_node(id as NodeId) {
                Node::Const(_) | Node::Input(_) => {}
                Node::Unary(op, a) => {
                    let x = sym_of(a);
                    let v = match op {
                        Unary::Neg => -bar,
                        Unary::Sin => bar * x.apply(Unary::Cos),
                        Unary::Cos => -(bar * x.apply(Unary::Sin)),
                        Unary::Sqrt => bar * Sym::from_f64(0.5) / me,
                        Unary::Exp => bar * me,
                        Unary::Ln => bar / x,
                        Unary::Abs => bar * x / me,
                        Unary::Tan => bar * (Sym::from_f64(1.0) + me * me),
                    };
                    add(&mut adj, a, v);
                }
                Node::Binary(op, a, b) => {
                    let (x, y) = (sym_of(a), sym_of(b));
                    let (va, vb) = match op {
                        Binary::Add => (bar, bar),
                        Binary::Sub => (bar, -bar),
                        Binary::Mul => (bar * y, bar * x),
                        Binary::Div => (bar / y, -(bar * me / y)),
                        Binary::Pow => (
                            bar * y * x.apply2(Binary::Pow, y - Sym::from_f64(1.0)),
                            bar * x.apply(Unary::Ln) * me,
                        ),
                        Binary::Atan2 => {
                            let r2 = x * x + y * y;
                            (bar * y / r2, -(bar * x / r2))
                        }
                    };
                    // Constants need no adjoint; skipping them keeps the graph small.
                    if !matches!(Graph::current_node(a), Node::Const(_)) {
                        add(&mut adj, a, va);
                    }
                    if !matches!(Graph::current_node(b), Node::Const(_)) {
                        add(&mut adj, b, vb);
                    }
                }
            }
        }
        inputs
            .iter()
            .map(|x| adj[x.node() as usize].unwrap_or_else(|| Sym::from_f64(0.0)))
            .collect()
    }
}

/// The Jacobian `∂outputs/∂inputs`, column-major (`jac[i + m·j] = ∂outᵢ/∂inⱼ`), by forward
/// mode when there are no more inputs than outputs, else by reverse mode.
pub fn jacobian(outputs: &[Sym], inputs: &[Sym]) -> Vec<Sym> {
    let (m, n) = (outputs.len(), inputs.len());
    let one = Sym::from_f64(1.0);
    let mut jac = vec![Sym::from_f64(0.0); m * n];
    if n <= m {
        for (j, x) in inputs.iter().enumerate() {
            let col = forward(outputs, &[(*x, one)]);
            jac[m * j..m * (j + 1)].copy_from_slice(&col);
        }
    } else {
        for (i, o) in outputs.iter().enumerate() {
            let row = reverse(&[(*o, one)], inputs);
            for (j, v) in row.into_iter().enumerate() {
                jac[i + m * j] = v;
            }
        }
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_and_reverse_agree_with_closed_forms() {
        let (g, (fwd, rev)) = Graph::scope(|| {
            let x = Graph::input("x");
            let y = Graph::input("y");
            let (s, c) = x.sin_cos();
            let f = s * y + c / (y + Sym::from_f64(2.0)) - x.sqrt().apply2(Binary::Atan2, y)
                + (x * y).apply(Unary::Exp)
                + y.apply2(Binary::Pow, Sym::from_f64(3.0))
                + (x + Sym::from_f64(1.0)).apply(Unary::Ln);
            let fwd = jacobian(&[f], &[x, y]);
            let rev = reverse(&[(f, Sym::from_f64(1.0))], &[x, y]);
            (fwd, rev)
        });
        let (x, y) = (0.7f64, -0.3f64);
        let r = x.sqrt();
        let dfdx = x.cos() * y - x.sin() / (y + 2.0) - (y / (r * r + y * y)) * (0.5 / r)
            + y * (x * y).exp()
            + 1.0 / (x + 1.0);
        let dfdy = x.sin() - x.cos() / (y + 2.0).powi(2)
            + r / (r * r + y * y)
            + x * (x * y).exp()
            + 3.0 * y * y;
        // Forward (2 inputs > 1 output chooses reverse inside jacobian) and explicit reverse.
        for v in [g.evaluate(&[x, y], &fwd), g.evaluate(&[x, y], &rev)] {
            assert!((v[0] - dfdx).abs() < 1e-13, "{} vs {dfdx}", v[0]);
            assert!((v[1] - dfdy).abs() < 1e-13, "{} vs {dfdy}", v[1]);
        }
        // Forward mode explicitly.
        let (g, d) = Graph::scope(|| {
            let x = Graph::input("x");
            let y = Graph::input("y");
            let f = (x * y).apply(Unary::Sin) / (Sym::from_f64(1.0) + x * x);
            forward(&[f], &[(x, Sym::from_f64(1.0))])
        });
        let expect =
            (y * (x * y).cos() * (1.0 + x * x) - (x * y).sin() * 2.0 * x) / (1.0 + x * x).powi(2);
        assert!((g.evaluate(&[x, y], &d)[0] - expect).abs() < 1e-14);
    }
}

#[cfg(test)]
mod jacobian_tests {
    use super::*;

    #[test]
    fn square_jacobian_by_forward_sweeps() {
        let (g, jac) = Graph::scope(|| {
            let x = Graph::input("x");
            let y = Graph::input("y");
            let (s, c) = x.sin_cos();
            let (s2, c2) = (x + y).sin_cos();
            let f1 = s * y + c2;
            let f2 = c * s2 - x * y;
            jacobian(&[f1, f2], &[x, y])
        });
        let (x, y) = (0.4f64, 1.3f64);
        let expect = [
            x.cos() * y - (x + y).sin(),
            -x.sin() * (x + y).sin() + x.cos() * (x + y).cos() - y,
            x.sin() - (x + y).sin(),
            x.cos() * (x + y).cos() - x,
        ];
        let got = g.evaluate(&[x, y], &jac);
        for (a, b) in got.iter().zip(expect) {
            assert!((a - b).abs() < 1e-14, "{got:?} vs {expect:?}");
        }
    }
}
