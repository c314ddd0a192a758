//! The expression graph and the symbolic scalar [`Sym`].
//!
//! Nodes live in an insertion-ordered arena (so output is deterministic) and are
//! hash-consed: building an expression that already exists returns the existing node, which
//! gives common-subexpression elimination for free. Construction simplifies as it goes:
//! constant folding (with the pure-Rust `libm`, so generated files are identical on every
//! host), snapping of constants within [`SNAP`] of 0 and ±1, neutral and absorbing elements,
//! sign normalisation, and a canonical operand order for commutative operations.
//!
//! A [`Sym`] is a `Copy` handle carrying its graph's id. Arithmetic on handles goes to the
//! graph that is current on this thread: [`Graph::scope`] makes a graph current for the
//! duration of a closure. Using a handle from another graph panics with a clear message
//! (a programming error inside the generator, never a user-input path).

use gendyn_core::Scalar;
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU32, Ordering};

/// Constants within this distance of 0, 1 or −1 are snapped to them exactly
/// (`cos(π/2)` = 6.1e-17 becomes 0 and its products vanish).
pub const SNAP: f64 = 1e-15;

/// Index of a node in its graph.
pub type NodeId = u32;

/// Unary operations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Unary {
    /// `−x`
    Neg,
    /// `sin x`
    Sin,
    /// `cos x`
    Cos,
    /// `√x`
    Sqrt,
    /// `eˣ`
    Exp,
    /// `ln x`
    Ln,
    /// `|x|`
    Abs,
    /// `tan x`
    Tan,
}

/// Binary operations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Binary {
    /// `a + b`
    Add,
    /// `a − b`
    Sub,
    /// `a · b`
    Mul,
    /// `a / b`
    Div,
    /// `aᵇ`
    Pow,
    /// `atan2(a, b)`
    Atan2,
}

/// A node of the graph. Constants are stored by bit pattern (with −0 normalised to 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A numeric constant (`f64::to_bits`).
    Const(u64),
    /// Input number `k` (the graph's inputs are numbered in creation order).
    Input(u32),
    /// A unary operation.
    Unary(Unary, NodeId),
    /// A binary operation.
    Binary(Binary, NodeId, NodeId),
}

impl Node {
    /// The constant value, if this is a constant.
    pub fn constant(&self) -> Option<f64> {
        match *self {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }
}

/// An expression graph: an insertion-ordered, hash-consed arena of [`Node`]s.
#[derive(Debug)]
pub struct Graph {
    id: u32,
    nodes: Vec<Node>,
    index: HashMap<Node, NodeId>,
    inputs: Vec<(String, NodeId)>,
}

/// A symbolic scalar: a handle into a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sym {
    graph: u32,
    node: NodeId,
}

impl Sym {
    /// The node this handle refers to.
    pub fn node(self) -> NodeId {
        self.node
    }
    /// The id of the graph it belongs to.
    pub fn graph_id(self) -> u32 {
        self.graph
    }
}

static NEXT_GRAPH: AtomicU32 = AtomicU32::new(1);

thread_local! {
    static CURRENT: RefCell<Vec<Graph>> = const { RefCell::new(Vec::new()) };
}

fn with_current<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
    CURRENT.with(|c| {
        let mut stack = c.borrow_mut();
        let g = stack
            .last_mut()
            .expect("symbolic arithmetic outside Graph::scope: make a graph current first");
        f(g)
    })
}

fn snap(x: f64) -> f64 {
    if x.abs() <= SNAP {
        0.0
    } else if (x - 1.0).abs() <= SNAP {
        1.0
    } else if (x + 1.0).abs() <= SNAP {
        -1.0
    } else {
        x
    }
}

impl Default for Graph {
    fn default() -> Self {
        Self::new()
    }
}

impl Graph {
    /// An empty graph with a fresh id.
    pub fn new() -> Self {
        Graph {
            id: NEXT_GRAPH.fetch_add(1, Ordering::Relaxed),
            nodes: Vec::new(),
            index: HashMap::new(),
            inputs: Vec::new(),
        }
    }

    /// Run `f` with a new graph current on this thread; returns the graph and `f`'s result.
    /// Scopes nest; handles from an outer graph cannot be used in an inner one.
    pub fn scope<R>(f: impl FnOnce() -> R) -> (Graph, R) {
        CURRENT.with(|c| c.borrow_mut().push(Graph::new()));
        // Pop the graph even if `f` panics, so a caught panic leaves the thread clean.
        struct Pop;
        impl Drop for Pop {
            fn drop(&mut self) {
                CURRENT.with(|c| {
                    c.borrow_mut().pop();
                });
            }
        }
        let guard = Pop;
        let r = f();
        let g = CURRENT.with(|c| c.borrow_mut().pop()).expect("graph scope");
        std::mem::forget(guard);
        (g, r)
    }

    /// A new named input of the current graph.
    pub fn input(name: impl Into<String>) -> Sym {
        with_current(|g| {
            let k = g.inputs.len() as u32;
            let s = g.intern(Node::Input(k));
            g.inputs.push((name.into(), s.node));
            s
        })
    }

    /// A constant in the current graph.
    pub fn constant(x: f64) -> Sym {
        with_current(|g| g.constant_node(x))
    }

    /// Node `id` of the current graph.
    pub fn current_node(id: NodeId) -> Node {
        with_current(|g| g.nodes[id as usize])
    }

    /// Number of nodes in the current graph.
    pub fn current_len() -> usize {
        with_current(|g| g.nodes.len())
    }

    /// A handle to node `id` of the current graph.
    pub fn current_handle(id: NodeId) -> Sym {
        with_current(|g| g.sym(id))
    }

    /// The live mask of `outputs` in the current graph.
    pub fn current_live(outputs: &[Sym]) -> Vec<bool> {
        with_current(|g| g.live(outputs))
    }

    /// This graph's id.
    pub fn id(&self) -> u32 {
        self.id
    }
    /// All nodes, in insertion (= topological) order.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    /// The inputs: name and node.
    pub fn inputs(&self) -> &[(String, NodeId)] {
        &self.inputs
    }
    /// A node by id.
    pub fn node(&self, id: NodeId) -> Node {
        self.nodes[id as usize]
    }

    fn intern(&mut self, n: Node) -> Sym {
        let id = match self.index.get(&n) {
            Some(&id) => id,
            None => {
                let id = self.nodes.len() as NodeId;
                self.nodes.push(n);
                self.index.insert(n, id);
                id
            }
        };
        Sym {
            graph: self.id,
            node: id,
        }
    }

    fn constant_node(&mut self, x: f64) -> Sym {
        let x = snap(x);
        let x = if x == 0.0 { 0.0 } else { x }; // −0 → 0
        self.intern(Node::Const(x.to_bits()))
    }

    fn check(&self, s: Sym) -> NodeId {
        assert_eq!(
            s.graph, self.id,
            "symbol from graph {} used in graph {}: handles cannot cross graphs",
            s.graph, self.id
        );
        s.node
    }

    fn value(&self, s: NodeId) -> Option<f64> {
        self.nodes[s as usize].constant()
    }

    fn as_neg(&self, s: NodeId) -> Option<NodeId> {
        match self.nodes[s as usize] {
            Node::Unary(Unary::Neg, x) => Some(x),
            _ => None,
        }
    }

    fn sym(&self, id: NodeId) -> Sym {
        Sym {
            graph: self.id,
            node: id,
        }
    }

    /// Apply a unary operation with simplification.
    pub fn unary(&mut self, op: Unary, a: Sym) -> Sym {
        let a = self.check(a);
        if let Some(x) = self.value(a) {
            let v = match op {
                Unary::Neg => -x,
                Unary::Sin => libm::sin(x),
                Unary::Cos => libm::cos(x),
                Unary::Sqrt => libm::sqrt(x),
                Unary::Exp => libm::exp(x),
                Unary::Ln => libm::log(x),
                Unary::Abs => x.abs(),
                Unary::Tan => libm::tan(x),
            };
            return self.constant_node(v);
        }
        match op {
            Unary::Neg => {
                if let Some(x) = self.as_neg(a) {
                    return self.sym(x);
                }
                if let Node::Binary(Binary::Sub, x, y) = self.nodes[a as usize] {
                    return self.binary_ids(Binary::Sub, y, x);
                }
            }
            Unary::Cos | Unary::Abs => {
                // cos(−x) = cos x, |−x| = |x|
                if let Some(x) = self.as_neg(a) {
                    return self.intern(Node::Unary(op, x));
                }
            }
            Unary::Sin | Unary::Tan => {
                if let Some(x) = self.as_neg(a) {
                    let inner = self.intern(Node::Unary(op, x));
                    return self.intern(Node::Unary(Unary::Neg, inner.node));
                }
            }
            _ => {}
        }
        self.intern(Node::Unary(op, a))
    }

    /// Apply a binary operation with simplification.
    pub fn binary(&mut self, op: Binary, a: Sym, b: Sym) -> Sym {
        let (a, b) = (self.check(a), self.check(b));
        self.binary_ids(op, a, b)
    }

    fn neg_id(&mut self, a: NodeId) -> Sym {
        let s = self.sym(a);
        self.unary(Unary::Neg, s)
    }

    fn binary_ids(&mut self, op: Binary, a: NodeId, b: NodeId) -> Sym {
        let (va, vb) = (self.value(a), self.value(b));
        if let (Some(x), Some(y)) = (va, vb) {
            let v = match op {
                Binary::Add => x + y,
                Binary::Sub => x - y,
                Binary::Mul => x * y,
                Binary::Div => x / y,
                Binary::Pow => libm::pow(x, y),
                Binary::Atan2 => libm::atan2(x, y),
            };
            return self.constant_node(v);
        }
        match op {
            Binary::Add => {
                if va == Some(0.0) {
                    return self.sym(b);
                }
                if vb == Some(0.0) {
                    return self.sym(a);
                }
                if let Some(y) = self.as_neg(b) {
                    return self.binary_ids(Binary::Sub, a, y);
                }
                if let Some(x) = self.as_neg(a) {
                    return self.binary_ids(Binary::Sub, b, x);
                }
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.intern(Node::Binary(op, a, b))
            }
            Binary::Sub => {
                if vb == Some(0.0) {
                    return self.sym(a);
                }
                if va == Some(0.0) {
                    return self.neg_id(b);
                }
                if a == b {
                    return self.constant_node(0.0);
                }
                if let Some(y) = self.as_neg(b) {
                    return self.binary_ids(Binary::Add, a, y);
                }
                if let Some(x) = self.as_neg(a) {
                    // −x − b = −(x + b)
                    let s = self.binary_ids(Binary::Add, x, b);
                    return self.neg_id(s.node);
                }
                self.intern(Node::Binary(op, a, b))
            }
            Binary::Mul => {
                if va == Some(0.0) || vb == Some(0.0) {
                    return self.constant_node(0.0);
                }
                if va == Some(1.0) {
                    return self.sym(b);
                }
                if vb == Some(1.0) {
                    return self.sym(a);
                }
                if va == Some(-1.0) {
                    return self.neg_id(b);
                }
                if vb == Some(-1.0) {
                    return self.neg_id(a);
                }
                // Pull signs out so that x·y and (−x)·y share a node.
                match (self.as_neg(a), self.as_neg(b)) {
                    (Some(x), Some(y)) => return self.binary_ids(Binary::Mul, x, y),
                    (Some(x), None) => {
                        let p = self.binary_ids(Binary::Mul, x, b);
                        return self.neg_id(p.node);
                    }
                    (None, Some(y)) => {
                        let p = self.binary_ids(Binary::Mul, a, y);
                        return self.neg_id(p.node);
                    }
                    (None, None) => {}
                }
                // Negative constants: c·x with c < 0 becomes −(|c|·x).
                for (c, x) in [(va, b), (vb, a)] {
                    if let Some(c) = c {
                        if c < 0.0 {
                            let k = self.constant_node(-c);
                            let p = self.binary_ids(Binary::Mul, k.node, x);
                            return self.neg_id(p.node);
                        }
                    }
                }
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.intern(Node::Binary(op, a, b))
            }
            Binary::Div => {
                if vb == Some(1.0) {
                    return self.sym(a);
                }
                if vb == Some(-1.0) {
                    return self.neg_id(a);
                }
                if va == Some(0.0) {
                    return self.constant_node(0.0);
                }
                if let Some(c) = vb {
                    // x / c = (1/c)·x
                    let k = self.constant_node(1.0 / c);
                    return self.binary_ids(Binary::Mul, k.node, a);
                }
                self.intern(Node::Binary(op, a, b))
            }
            Binary::Pow => {
                if vb == Some(1.0) {
                    return self.sym(a);
                }
                if vb == Some(0.0) {
                    return self.constant_node(1.0);
                }
                if vb == Some(2.0) {
                    return self.binary_ids(Binary::Mul, a, a);
                }
                self.intern(Node::Binary(op, a, b))
            }
            Binary::Atan2 => self.intern(Node::Binary(op, a, b)),
        }
    }

    /// The nodes reachable from `outputs` (dead-node elimination), as a mask.
    pub fn live(&self, outputs: &[Sym]) -> Vec<bool> {
        let mut live = vec![false; self.nodes.len()];
        for o in outputs {
            live[self.check(*o) as usize] = true;
        }
        for id in (0..self.nodes.len()).rev() {
            if !live[id] {
                continue;
            }
            match self.nodes[id] {
                Node::Unary(_, a) => live[a as usize] = true,
                Node::Binary(_, a, b) => {
                    live[a as usize] = true;
                    live[b as usize] = true;
                }
                _ => {}
            }
        }
        live
    }

    /// Arithmetic operations needed to compute `outputs`: live nodes minus constants and
    /// inputs (CasADi's count: instructions minus constants, inputs and outputs; a
    /// `sin`/`cos` pair counts two, as CasADi's separate `sin` and `cos` do).
    pub fn operation_count(&self, outputs: &[Sym]) -> usize {
        let live = self.live(outputs);
        self.nodes
            .iter()
            .zip(&live)
            .filter(|(n, &l)| l && matches!(n, Node::Unary(..) | Node::Binary(..)))
            .count()
    }

    /// Evaluate `outputs` numerically for the given input values (through a [`Tape`]).
    pub fn evaluate(&self, inputs: &[f64], outputs: &[Sym]) -> Vec<f64> {
        let tape = Tape::new(self, outputs);
        let mut slots = vec![0.0; tape.slots()];
        let mut out = vec![0.0; outputs.len()];
        tape.evaluate(inputs, &mut slots, &mut out);
        out
    }
}

/// The interpreter: the live part of a graph flattened into a list of instructions over
/// numbered slots (as CasADi's SX virtual machine), evaluated without allocation into
/// caller-owned buffers. The same graph the emitter turns into Rust.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    outputs: Vec<u32>,
    inputs: usize,
}

#[derive(Clone, Copy, Debug)]
enum Op {
    Const(f64),
    Input(u32),
    Unary(Unary, u32),
    Binary(Binary, u32, u32),
}

/// `op(x)` on `f64`, as emitted code computes it.
pub fn apply_unary(op: Unary, x: f64) -> f64 {
    match op {
        Unary::Neg => -x,
        Unary::Sin => x.sin(),
        Unary::Cos => x.cos(),
        Unary::Sqrt => x.sqrt(),
        Unary::Exp => x.exp(),
        Unary::Ln => x.ln(),
        Unary::Abs => x.abs(),
        Unary::Tan => x.tan(),
    }
}

/// `op(x, y)` on `f64`, as emitted code computes it.
pub fn apply_binary(op: Binary, x: f64, y: f64) -> f64 {
    match op {
        Binary::Add => x + y,
        Binary::Sub => x - y,
        Binary::Mul => x * y,
        Binary::Div => x / y,
        Binary::Pow => x.powf(y),
        Binary::Atan2 => x.atan2(y),
    }
}

impl Tape {
    /// Flatten the nodes `outputs` depend on.
    pub fn new(graph: &Graph, outputs: &[Sym]) -> Tape {
        let live = graph.live(outputs);
        let mut slot = vec![u32::MAX; graph.nodes.len()];
        let mut ops = Vec::new();
        for (id, n) in graph.nodes.iter().enumerate() {
            if !live[id] {
                continue;
            }
            slot[id] = ops.len() as u32;
            ops.push(match *n {
                Node::Const(b) => Op::Const(f64::from_bits(b)),
                Node::Input(k) => Op::Input(k),
                Node::Unary(op, a) => Op::Unary(op, slot[a as usize]),
                Node::Binary(op, a, b) => Op::Binary(op, slot[a as usize], slot[b as usize]),
            });
        }
        Tape {
            ops,
            outputs: outputs
                .iter()
                .map(|o| slot[graph.check(*o) as usize])
                .collect(),
            inputs: graph.inputs.len(),
        }
    }
    /// Scratch slots [`Tape::evaluate`] needs.
    pub fn slots(&self) -> usize {
        self.ops.len()
    }
    /// Number of graph inputs expected.
    pub fn inputs(&self) -> usize {
        self.inputs
    }
    /// Number of outputs produced.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }
    /// Evaluate: `inputs` in graph-input order, `slots` of length [`Tape::slots`], `out`
    /// of length [`Tape::outputs`]. Panics on wrong lengths (callers size them once).
    pub fn evaluate(&self, inputs: &[f64], slots: &mut [f64], out: &mut [f64]) {
        assert!(inputs.len() >= self.inputs && slots.len() >= self.ops.len());
        for (i, op) in self.ops.iter().enumerate() {
            slots[i] = match *op {
                Op::Const(c) => c,
                Op::Input(k) => inputs[k as usize],
                Op::Unary(op, a) => apply_unary(op, slots[a as usize]),
                Op::Binary(op, a, b) => apply_binary(op, slots[a as usize], slots[b as usize]),
            };
        }
        for (o, &s) in out.iter_mut().zip(&self.outputs) {
            *o = slots[s as usize];
        }
    }
}

macro_rules! binary_op {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:expr) => {
        impl std::ops::$trait for Sym {
            type Output = Sym;
            #[inline]
            fn $method(self, o: Sym) -> Sym {
                with_current(|g| g.binary($op, self, o))
            }
        }
        impl std::ops::$assign for Sym {
            #[inline]
            fn $assign_method(&mut self, o: Sym) {
                *self = with_current(|g| g.binary($op, *self, o));
            }
        }
    };
}

binary_op!(Add, add, AddAssign, add_assign, Binary::Add);
binary_op!(Sub, sub, SubAssign, sub_assign, Binary::Sub);
binary_op!(Mul, mul, MulAssign, mul_assign, Binary::Mul);
binary_op!(Div, div, DivAssign, div_assign, Binary::Div);

impl std::ops::Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        with_current(|g| g.unary(Unary::Neg, self))
    }
}

impl Sym {
    /// Apply a unary function.
    pub fn apply(self, op: Unary) -> Sym {
        with_current(|g| g.unary(op, self))
    }
    /// Apply a binary function.
    pub fn apply2(self, op: Binary, o: Sym) -> Sym {
        with_current(|g| g.binary(op, self, o))
    }
    /// The constant value, if the node is a constant.
    pub fn constant_value(self) -> Option<f64> {
        with_current(|g| g.value(g.check(self)))
    }
}

impl Scalar for Sym {
    fn from_f64(x: f64) -> Self {
        Graph::constant(x)
    }
    fn sin_cos(self) -> (Self, Self) {
        (self.apply(Unary::Sin), self.apply(Unary::Cos))
    }
    fn sqrt(self) -> Self {
        self.apply(Unary::Sqrt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_and_commutative_order() {
        let (g, (ab, ba, a2)) = Graph::scope(|| {
            let a = Graph::input("a");
            let b = Graph::input("b");
            (a * b, b * a, a + b)
        });
        assert_eq!(ab, ba);
        assert_eq!(g.operation_count(&[ab, a2]), 2);
    }

    #[test]
    fn identities_and_folding() {
        let (g, outs) = Graph::scope(|| {
            let x = Graph::input("x");
            let zero = Sym::from_f64(0.0);
            let one = Sym::from_f64(1.0);
            let tiny = Sym::from_f64(std::f64::consts::FRAC_PI_2).sin_cos().1; // cos(π/2) snaps to 0
            vec![
                x * zero,
                x * one,
                x + zero,
                x - x,
                x * tiny,
                -(-x),
                Sym::from_f64(2.0) * Sym::from_f64(3.0),
            ]
        });
        let v = g.evaluate(&[7.0], &outs);
        assert_eq!(v, vec![0.0, 7.0, 7.0, 0.0, 0.0, 7.0, 6.0]);
        assert_eq!(g.operation_count(&outs), 0);
    }

    #[test]
    fn sign_normalisation_shares_nodes() {
        let (g, (p, q)) = Graph::scope(|| {
            let x = Graph::input("x");
            let y = Graph::input("y");
            (x * y, -((-x) * y))
        });
        assert_eq!(p, q);
        assert_eq!(g.operation_count(&[p]), 1);
    }

    #[test]
    #[should_panic(expected = "handles cannot cross graphs")]
    fn mixing_graphs_is_an_error() {
        let (_, a) = Graph::scope(|| Graph::input("a"));
        let _ = Graph::scope(|| {
            let b = Graph::input("b");
            a + b
        });
    }

    #[test]
    fn evaluation_matches_f64() {
        let (g, out) = Graph::scope(|| {
            let x = Graph::input("x");
            let y = Graph::input("y");
            let (s, c) = x.sin_cos();
            s * y + c / (y + Sym::from_f64(2.0)) - x.sqrt().apply2(Binary::Atan2, y)
        });
        let (x, y) = (0.7f64, -0.3f64);
        let expect = x.sin() * y + x.cos() / (y + 2.0) - x.sqrt().atan2(y);
        assert!((g.evaluate(&[x, y], &[out])[0] - expect).abs() < 1e-15);
    }
}
