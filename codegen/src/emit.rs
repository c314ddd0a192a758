//! Emission: kernels → straight-line Rust (`quote` tokens, formatted by `prettyplease`).
//!
//! Each live node becomes one single-assignment `let` (rustc compiles these fast and keeps
//! values in registers); constants are inlined as literals; a `sin`/`cos` pair of the same
//! argument becomes one `sin_cos()` call; outputs fill fixed-size nalgebra types. The
//! emitted code depends only on the runtime crate (and nalgebra through it).

use crate::graph::{Binary, Graph, Node, NodeId, Unary};
use crate::kernels::{Kernel, PartShape};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

/// Kernels with at most this many operations get `#[inline]`.
const INLINE_LIMIT: usize = 64;

/// An unsuffixed integer literal (`7`, not `7usize`).
pub fn lit_usize(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

fn ident(id: NodeId) -> proc_macro2::Ident {
    format_ident!("x{}", id)
}

/// A float literal: suffixed (`0.5f64`) or not (`0.5`, typed by its context).
fn literal(x: f64, suffixed: bool) -> TokenStream {
    if x.is_nan() {
        quote!(f64::NAN)
    } else if x.is_infinite() {
        if x > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        }
    } else {
        let l = if suffixed {
            Literal::f64_suffixed(x.abs())
        } else {
            Literal::f64_unsuffixed(x.abs())
        };
        if x < 0.0 {
            quote!(-#l)
        } else {
            quote!(#l)
        }
    }
}

/// `let x = arg[i];` (or `let x = arg;` for a scalar argument).
fn read_input(k: &Kernel, x: proc_macro2::Ident, a: usize, i: usize) -> TokenStream {
    let arg = format_ident!("{}", k.args[a].name);
    if k.args[a].scalar {
        quote!(let #x = #arg;)
    } else {
        let i = lit_usize(i);
        quote!(let #x = #arg[#i];)
    }
}

/// One emitted statement: its tokens, the nodes it defines and the non-constant nodes and
/// arguments it reads (what chunking needs to know).
struct Statement {
    tokens: TokenStream,
    defines: Vec<NodeId>,
    uses: Vec<NodeId>,
    argument: Option<usize>,
}

/// A node as an operand: an unsuffixed literal for a constant (its type is inferred from
/// the other operand, always `f64`), else its variable.
fn operand(g: &crate::graph::Graph, id: NodeId) -> TokenStream {
    match g.node(id) {
        Node::Const(b) => literal(f64::from_bits(b), false),
        _ => {
            let i = ident(id);
            quote!(#i)
        }
    }
}

/// A node as a method receiver: a suffixed, parenthesised literal for a constant (a bare
/// float literal has no type to call a method on).
fn receiver(g: &crate::graph::Graph, id: NodeId) -> TokenStream {
    match g.node(id) {
        Node::Const(b) => {
            let l = literal(f64::from_bits(b), true);
            quote!((#l))
        }
        _ => operand(g, id),
    }
}

/// `−x` as an operand: a constant's literal negated, so no `-(-0.5)` is emitted.
fn negated(g: &crate::graph::Graph, id: NodeId) -> TokenStream {
    match g.node(id) {
        Node::Const(b) => literal(-f64::from_bits(b), false),
        _ => {
            let i = ident(id);
            quote!(-#i)
        }
    }
}

/// `a ± b` with a negative constant `b` turned into `a ∓ |b|` (exact in IEEE arithmetic:
/// `a − (−c)` is `a + c`).
fn add_or_sub(g: &crate::graph::Graph, op: Binary, a: NodeId, b: NodeId) -> TokenStream {
    let negative_constant =
        |id: NodeId| matches!(g.node(id), Node::Const(bits) if f64::from_bits(bits) < 0.0);
    let oa = operand(g, a);
    if negative_constant(b) {
        let ob = negated(g, b);
        return if op == Binary::Add {
            quote!(#oa - #ob)
        } else {
            quote!(#oa + #ob)
        };
    }
    let ob = operand(g, b);
    if op == Binary::Add && negative_constant(a) {
        let oa = negated(g, a);
        return quote!(#ob - #oa);
    }
    if op == Binary::Add {
        quote!(#oa + #ob)
    } else {
        quote!(#oa - #ob)
    }
}

/// Live `sin(a)` and `cos(a)` nodes by their argument `a` (both live: one `sin_cos`).
fn sin_cos_of(g: &Graph, live: &[bool]) -> (HashMap<NodeId, NodeId>, HashMap<NodeId, NodeId>) {
    let mut sin_of: HashMap<NodeId, NodeId> = HashMap::new();
    let mut cos_of: HashMap<NodeId, NodeId> = HashMap::new();
    for (id, n) in g.nodes().iter().enumerate() {
        if !live[id] {
            continue;
        }
        match *n {
            Node::Unary(Unary::Sin, a) => {
                sin_of.insert(a, id as NodeId);
            }
            Node::Unary(Unary::Cos, a) => {
                cos_of.insert(a, id as NodeId);
            }
            _ => {}
        }
    }
    (sin_of, cos_of)
}

/// Which products are fused into the sum that uses them (`mul_add`): a product used once,
/// by a sum, as C compilers contract `a*b + c` by default.
struct Fusion {
    uses: Vec<u32>,
    fused: Vec<bool>,
}

impl Fusion {
    fn new(k: &Kernel, live: &[bool]) -> Fusion {
        let g = &k.graph;
        let mut f = Fusion {
            uses: vec![0u32; g.nodes().len()],
            fused: vec![false; g.nodes().len()],
        };
        for (id, n) in g.nodes().iter().enumerate() {
            if !live[id] {
                continue;
            }
            match *n {
                Node::Unary(_, a) => f.uses[a as usize] += 1,
                Node::Binary(_, a, b) => {
                    f.uses[a as usize] += 1;
                    f.uses[b as usize] += 1;
                }
                _ => {}
            }
        }
        for o in &k.outputs {
            f.uses[o.node() as usize] += 1;
        }
        for (id, n) in g.nodes().iter().enumerate() {
            if !live[id] {
                continue;
            }
            if let Node::Binary(Binary::Add | Binary::Sub, a, b) = *n {
                if f.fusable(g, a).is_some() {
                    f.fused[a as usize] = true;
                } else if f.fusable(g, b).is_some() {
                    f.fused[b as usize] = true;
                }
            }
        }
        f
    }

    /// The factors of `id` if it is a product used once.
    fn fusable(&self, g: &Graph, id: NodeId) -> Option<(NodeId, NodeId)> {
        match g.node(id) {
            Node::Binary(Binary::Mul, x, y) if self.uses[id as usize] == 1 => Some((x, y)),
            _ => None,
        }
    }

    fn is_fused(&self, id: NodeId) -> bool {
        self.fused[id as usize]
    }
}

/// What differs between a kernel's scalar body and its batch body over a [`Lane`] type: the
/// paths of `a·b + c` and of `sin_cos` / `sin_cos_array`, the types of arguments, outputs and
/// the chunks' carry, how an output is stored, and the chunk functions' names and generics.
///
/// [`Lane`]: ../../gendyn_core/lanes/trait.Lane.html
struct Flavor {
    /// The `a·b + c` function.
    ma: TokenStream,
    /// `sin_cos` and `sin_cos_array`.
    sin_cos: TokenStream,
    sin_cos_array: TokenStream,
    /// The generic parameters of a chunk function, their `where` clause and the turbofish
    /// that calls it.
    generic: TokenStream,
    bounds: TokenStream,
    turbofish: TokenStream,
    /// Prefix of the chunk functions (`{kernel}` or `{kernel}_lanes`).
    prefix: String,
    /// The value type (`f64` or the lane type `L`): `None` for `f64`.
    lane: Option<TokenStream>,
}

impl Flavor {
    /// The scalar body, with `ma` (`F::mul_add` or the portable `scalar::mul_add`) and the
    /// chunks' generics.
    fn scalar(
        k: &Kernel,
        rt: &TokenStream,
        ma: TokenStream,
        generic: TokenStream,
        turbofish: TokenStream,
    ) -> Flavor {
        Flavor {
            ma,
            sin_cos: quote!(#rt::scalar::sin_cos),
            sin_cos_array: quote!(#rt::scalar::sin_cos_array),
            generic,
            bounds: quote!(),
            turbofish,
            prefix: k.name.clone(),
            lane: None,
        }
    }

    /// The batch body over a lane type `L: Lane` (a generic of the body and its chunks,
    /// with the bounds of constants on the left of an operator): fused `mul_add` for large
    /// kernels (their scalar bodies run fused on the paths the batch uses), the portable one
    /// for the small inlined kernels.
    fn lanes(k: &Kernel, rt: &TokenStream) -> Flavor {
        let ma = if k.operation_count() <= INLINE_LIMIT {
            quote!(L::mul_add_portable)
        } else {
            quote!(L::mul_add)
        };
        Flavor {
            ma,
            sin_cos: quote!(#rt::lanes::Lane::sin_cos),
            sin_cos_array: quote!(#rt::lanes::sin_cos_array),
            generic: quote!(<L: #rt::lanes::Lane>),
            bounds: lane_bounds(),
            turbofish: quote!(::<L>),
            prefix: format!("{}_lanes", k.name),
            lane: Some(quote!(L)),
        }
    }

    /// The type of one argument (`&SVector<f64, n>` or `&[L; n]`; a scalar argument `f64`
    /// or `L`).
    fn argument_type(&self, arg: &crate::kernels::Arg, rt: &TokenStream) -> TokenStream {
        let n = lit_usize(arg.len);
        match (&self.lane, arg.scalar) {
            (None, true) => quote!(f64),
            (None, false) => quote!(&#rt::nalgebra::SVector<f64, #n>),
            (Some(l), true) => quote!(#l),
            (Some(l), false) => quote!(&[#l; #n]),
        }
    }

    /// The chunks' carry array: its type and its initial value.
    fn carry(&self, slots: usize) -> (TokenStream, TokenStream) {
        let n = lit_usize(slots);
        match &self.lane {
            None => (quote!([f64; #n]), quote!([0.0f64; #n])),
            Some(l) => (quote!([#l; #n]), quote!([<#l>::ZERO; #n])),
        }
    }

    /// Store `v` in output slot `o[i]` (the scalar body writes uninitialised slots; the
    /// batch body plain lane arrays, a constant broadcast).
    fn store(&self, o: &proc_macro2::Ident, i: Literal, v: &TokenStream) -> TokenStream {
        match &self.lane {
            None => quote!(#o[#i].write(#v);),
            Some(l) => quote!(#o[#i] = ::core::convert::Into::<#l>::into(#v);),
        }
    }
}

/// The `where` clause of a function generic over the lane type `L`: `f64` with `L` on
/// either side of the four operators (constants on the left).
fn lane_bounds() -> TokenStream {
    quote! {
        where
            f64: ::core::ops::Add<L, Output = L>
                + ::core::ops::Sub<L, Output = L>
                + ::core::ops::Mul<L, Output = L>
                + ::core::ops::Div<L, Output = L>
    }
}

/// The statements of a kernel: a `let` per live node (inputs first, then one
/// vectorisable `sin_cos_array` over the joint angles, then the rest in graph order), and
/// the output operands, in the given flavor.
fn statements(k: &Kernel, flavor: &Flavor) -> (Vec<Statement>, Vec<NodeId>) {
    let ma = &flavor.ma;
    let g = &k.graph;
    let live = g.live(&k.outputs);
    let (sin_of, cos_of) = sin_cos_of(g, &live);
    let fusion = Fusion::new(k, &live);
    let variable = |id: NodeId| !matches!(g.node(id), Node::Const(_));
    let mut out: Vec<Statement> = Vec::new();
    let push = |out: &mut Vec<Statement>, tokens, defines, reads: &[NodeId]| {
        out.push(Statement {
            tokens,
            defines,
            uses: reads.iter().copied().filter(|&r| variable(r)).collect(),
            argument: None,
        });
    };
    let mut emitted = vec![false; g.nodes().len()];
    // Inputs: node -> (argument, index).
    let mut next = 0usize;
    let mut input_at: HashMap<NodeId, (usize, usize)> = HashMap::new();
    for (a, arg) in k.args.iter().enumerate() {
        for i in 0..arg.len {
            input_at.insert(g.inputs()[next].1, (a, i));
            next += 1;
        }
    }
    for (id, n) in g.nodes().iter().enumerate() {
        if live[id] {
            if let Node::Input(_) = n {
                let (a, i) = input_at[&(id as NodeId)];
                out.push(Statement {
                    tokens: read_input(k, ident(id as NodeId), a, i),
                    defines: vec![id as NodeId],
                    uses: Vec::new(),
                    argument: Some(a),
                });
                emitted[id] = true;
            }
        }
    }
    // One `sin_cos_array` over every input angle.
    let mut angles: Vec<NodeId> = sin_of.keys().chain(cos_of.keys()).copied().collect();
    angles.sort_unstable();
    angles.dedup();
    angles.retain(|a| matches!(g.node(*a), Node::Input(_)));
    if !angles.is_empty() {
        let name = |m: &HashMap<NodeId, NodeId>, a: &NodeId| match m.get(a) {
            Some(&id) => {
                let x = ident(id);
                quote!(#x)
            }
            None => quote!(_),
        };
        let sins = angles.iter().map(|a| name(&sin_of, a));
        let coss = angles.iter().map(|a| name(&cos_of, a));
        let args = angles.iter().map(|a| ident(*a));
        let mut defines = Vec::new();
        for a in &angles {
            for m in [&sin_of, &cos_of] {
                if let Some(&id) = m.get(a) {
                    emitted[id as usize] = true;
                    defines.push(id);
                }
            }
        }
        let sin_cos_array = &flavor.sin_cos_array;
        push(
            &mut out,
            quote!(let ([#(#sins),*], [#(#coss),*]) = #sin_cos_array([#(#args),*]);),
            defines,
            &angles,
        );
    }
    // The rest in graph order.
    let mut paired: Vec<bool> = vec![false; g.nodes().len()];
    for (id, n) in g.nodes().iter().enumerate() {
        let id = id as NodeId;
        if !live[id as usize] || emitted[id as usize] {
            continue;
        }
        let x = ident(id);
        match *n {
            Node::Const(_) | Node::Input(_) => continue,
            Node::Unary(Unary::Sin | Unary::Cos, a)
                if sin_of.contains_key(&a) && cos_of.contains_key(&a) =>
            {
                if paired[id as usize] {
                    continue;
                }
                let (sn, cn) = (sin_of[&a], cos_of[&a]);
                paired[sn as usize] = true;
                paired[cn as usize] = true;
                let (sx, cx, o) = (ident(sn), ident(cn), operand(g, a));
                let sin_cos = &flavor.sin_cos;
                push(
                    &mut out,
                    quote!(let (#sx, #cx) = #sin_cos(#o);),
                    vec![sn, cn],
                    &[a],
                );
            }
            Node::Binary(Binary::Mul, _, _) if fusion.is_fused(id) => continue,
            Node::Binary(op @ (Binary::Add | Binary::Sub), a, b)
                if fusion.is_fused(a) || fusion.is_fused(b) =>
            {
                let (e, reads) = fused_sum(g, &fusion, ma, op, a, b);
                push(&mut out, quote!(let #x = #e;), vec![id], &reads);
            }
            Node::Unary(op, a) => {
                let e = unary_expression(g, op, a);
                push(&mut out, quote!(let #x = #e;), vec![id], &[a]);
            }
            Node::Binary(op, a, b) => {
                let e = binary_expression(g, op, a, b);
                push(&mut out, quote!(let #x = #e;), vec![id], &[a, b]);
            }
        }
    }
    let outs = k.outputs.iter().map(|o| o.node()).collect();
    (out, outs)
}

/// `a ± b` with the product among them fused: `ma(p, r, ±b)` for `a = p·r`, or
/// `ma(±p, r, a)` for `b = p·r`. Returns the expression and the nodes it reads.
fn fused_sum(
    g: &Graph,
    fusion: &Fusion,
    ma: &TokenStream,
    op: Binary,
    a: NodeId,
    b: NodeId,
) -> (TokenStream, [NodeId; 3]) {
    let (product, other) = if fusion.is_fused(a) { (a, b) } else { (b, a) };
    let (p, r) = fusion.fusable(g, product).expect("fused product");
    let e = if fusion.is_fused(a) {
        // p·r ± b
        let (op_, or_) = (operand(g, p), operand(g, r));
        let ob = if op == Binary::Add {
            operand(g, b)
        } else {
            negated(g, b)
        };
        quote!(#ma(#op_, #or_, #ob))
    } else {
        // a ± p·r
        let op_ = if op == Binary::Add {
            operand(g, p)
        } else {
            negated(g, p)
        };
        let (or_, oa) = (operand(g, r), operand(g, a));
        quote!(#ma(#op_, #or_, #oa))
    };
    (e, [p, r, other])
}

/// A unary node's expression.
fn unary_expression(g: &Graph, op: Unary, a: NodeId) -> TokenStream {
    let r = receiver(g, a);
    match op {
        Unary::Neg => negated(g, a),
        Unary::Sin => quote!(#r.sin()),
        Unary::Cos => quote!(#r.cos()),
        Unary::Sqrt => quote!(#r.sqrt()),
        Unary::Exp => quote!(#r.exp()),
        Unary::Ln => quote!(#r.ln()),
        Unary::Abs => quote!(#r.abs()),
        Unary::Tan => quote!(#r.tan()),
    }
}

/// A binary node's expression (unfused).
fn binary_expression(g: &Graph, op: Binary, a: NodeId, b: NodeId) -> TokenStream {
    match op {
        Binary::Add | Binary::Sub => add_or_sub(g, op, a, b),
        Binary::Mul => {
            let (oa, ob) = (operand(g, a), operand(g, b));
            quote!(#oa * #ob)
        }
        Binary::Div => {
            let (oa, ob) = (operand(g, a), operand(g, b));
            quote!(#oa / #ob)
        }
        Binary::Pow => {
            let (r, ob) = (receiver(g, a), operand(g, b));
            quote!(#r.powf(#ob))
        }
        Binary::Atan2 => {
            let (r, ob) = (receiver(g, a), operand(g, b));
            quote!(#r.atan2(#ob))
        }
    }
}

/// The Rust type of a returned part.
pub fn part_type(shape: &PartShape, rt: &TokenStream) -> TokenStream {
    let u = |n: usize| lit_usize(n);
    match *shape {
        PartShape::Vector(n) => {
            let n = u(n);
            quote!(#rt::nalgebra::SVector<f64, #n>)
        }
        PartShape::Matrix(r, c) => {
            let (r, c) = (u(r), u(c));
            quote!(#rt::nalgebra::SMatrix<f64, #r, #c>)
        }
        PartShape::Transform => quote!(#rt::spatial::Transform<f64>),
    }
}

/// For the typed function of a kernel: the uninitialised storage of a part, its slots
/// (passed to the body) and the returned value.
fn part_storage(
    shape: &PartShape,
    o: &proc_macro2::Ident,
    rt: &TokenStream,
) -> (TokenStream, TokenStream, TokenStream) {
    match *shape {
        PartShape::Vector(_) | PartShape::Matrix(..) => {
            let ty = part_type(shape, rt);
            (
                quote!(let mut #o = ::core::mem::MaybeUninit::<#ty>::uninit();),
                quote!(#rt::kernel::matrix_slots(&mut #o)),
                quote!(#o.assume_init()),
            )
        }
        PartShape::Transform => (
            quote!(let mut #o = ::core::mem::MaybeUninit::<[f64; 12]>::uninit();),
            quote!(#rt::kernel::array_slots(&mut #o)),
            quote!(#rt::spatial::Transform::from_array(#o.assume_init())),
        ),
    }
}

/// Kernels with more statements than this are emitted in chunks of at most this many:
/// with debug info, rustc's LLVM backend recurses once per nested `let` scope and
/// overflows its stack between 2000 and 3000 nested `let`s (measured with rustc 1.95 on a
/// plain `let` chain), so a chunk stays well under that.
const CHUNK_STATEMENTS: usize = 1000;

/// The argument list `name: type` of a kernel's scalar entry points, and the argument names.
fn arguments(k: &Kernel, rt: &TokenStream) -> (Vec<TokenStream>, Vec<proc_macro2::Ident>) {
    flavored_arguments(k, rt, &Flavor::scalar(k, rt, quote!(), quote!(), quote!()))
}

/// The argument list `name: type` of a kernel in a flavor, and the argument names.
fn flavored_arguments(
    k: &Kernel,
    rt: &TokenStream,
    flavor: &Flavor,
) -> (Vec<TokenStream>, Vec<proc_macro2::Ident>) {
    let names: Vec<proc_macro2::Ident> =
        k.args.iter().map(|a| format_ident!("{}", a.name)).collect();
    let typed = k
        .args
        .iter()
        .zip(&names)
        .map(|(arg, a)| {
            let t = flavor.argument_type(arg, rt);
            quote!(#a: #t)
        })
        .collect();
    (typed, names)
}

/// `out_p[i] = value;` for every output of every part.
fn write_outputs(k: &Kernel, flavor: &Flavor, outs: &[TokenStream]) -> TokenStream {
    let mut at = 0;
    let mut writes = TokenStream::new();
    for (p, (_, shape)) in k.parts.iter().enumerate() {
        let o = out_ident(p);
        for (i, v) in outs[at..at + shape.len()].iter().enumerate() {
            writes.extend(flavor.store(&o, lit_usize(i), v));
        }
        at += shape.len();
    }
    writes
}

/// The output array of part `p`.
fn out_ident(p: usize) -> proc_macro2::Ident {
    format_ident!("out_{}", p)
}

/// The output parameters of a kernel: `out_p: &mut [f64; len]` (`_into`) or
/// `out_p: &mut Slots<len>` (the body and its entry points).
fn output_parameters(k: &Kernel, slots: Option<&TokenStream>) -> Vec<TokenStream> {
    k.parts
        .iter()
        .enumerate()
        .map(|(p, (_, shape))| {
            let (o, n) = (out_ident(p), lit_usize(shape.len()));
            match slots {
                Some(rt) => quote!(#o: &mut #rt::kernel::Slots<#n>),
                None => quote!(#o: &mut [f64; #n]),
            }
        })
        .collect()
}

/// The body of a kernel (statements, then the writes of its outputs) and, when it has more than
/// [`CHUNK_STATEMENTS`] statements, the chunk functions it calls. A chunk is an
/// `#[inline(always)]` associated function `{name}_chunk{i}` that reads the arguments it
/// needs and the values earlier chunks left in a carry array `c`, and stores there the
/// values later chunks or the return value read. Carry slots are reused once their value's
/// last reader has run. Optimised builds inline the chunks back into one function (the
/// loads of a slot forward from its store); debug builds get one lexical scope chain per
/// chunk.
fn chunked_body(k: &Kernel, rt: &TokenStream, flavor: &Flavor) -> (TokenStream, TokenStream) {
    let g = &k.graph;
    let (generic, bounds, turbofish) = (&flavor.generic, &flavor.bounds, &flavor.turbofish);
    let (stmts, outs) = statements(k, flavor);
    if stmts.len() <= CHUNK_STATEMENTS {
        let lets = stmts.iter().map(|s| &s.tokens);
        let outs: Vec<TokenStream> = outs.iter().map(|&o| operand(g, o)).collect();
        let writes = write_outputs(k, flavor, &outs);
        return (quote!(#(#lets)* #writes), quote!());
    }
    let chunks = stmts.len().div_ceil(CHUNK_STATEMENTS);
    let per_chunk = stmts.len().div_ceil(chunks);
    let chunk_of_stmt = |i: usize| i / per_chunk;
    // Where each node is defined, and the last chunk that reads it (`chunks` = the return
    // value).
    let mut defined_in: HashMap<NodeId, usize> = HashMap::new();
    for (i, st) in stmts.iter().enumerate() {
        for &d in &st.defines {
            defined_in.insert(d, chunk_of_stmt(i));
        }
    }
    let mut last_read: HashMap<NodeId, usize> = HashMap::new();
    let mut reads: Vec<Vec<NodeId>> = vec![Vec::new(); chunks + 1];
    let mut note_read = |node: NodeId, chunk: usize, reads: &mut Vec<Vec<NodeId>>| {
        if defined_in[&node] < chunk {
            let l = last_read.entry(node).or_insert(chunk);
            *l = (*l).max(chunk);
            if !reads[chunk].contains(&node) {
                reads[chunk].push(node);
            }
        }
    };
    for (i, st) in stmts.iter().enumerate() {
        for &u in &st.uses {
            note_read(u, chunk_of_stmt(i), &mut reads);
        }
    }
    for &o in &outs {
        if !matches!(g.node(o), Node::Const(_)) {
            note_read(o, chunks, &mut reads);
        }
    }
    // Slots: a value is stored at the end of its chunk and read at the start of later
    // ones, so a slot is free again for values stored at the end of its last reader.
    let mut slot: HashMap<NodeId, usize> = HashMap::new();
    let mut free: Vec<usize> = Vec::new();
    let mut slots = 0usize;
    let mut stores: Vec<Vec<NodeId>> = vec![Vec::new(); chunks];
    for (c, stores_c) in stores.iter_mut().enumerate() {
        let mut released: Vec<usize> = slot
            .iter()
            .filter(|(n, _)| last_read[n] == c)
            .map(|(_, &s)| s)
            .collect();
        released.sort_unstable();
        free.extend(released.into_iter().rev());
        for st in &stmts[c * per_chunk..((c + 1) * per_chunk).min(stmts.len())] {
            for &d in &st.defines {
                if last_read.contains_key(&d) {
                    let s = free.pop().unwrap_or_else(|| {
                        slots += 1;
                        slots - 1
                    });
                    slot.insert(d, s);
                    stores_c.push(d);
                }
            }
        }
    }
    let (carry_type, carry_init) = flavor.carry(slots);
    let mut chunk_fns = TokenStream::new();
    let mut calls = TokenStream::new();
    for c in 0..chunks {
        let range = c * per_chunk..((c + 1) * per_chunk).min(stmts.len());
        let mut used_args: Vec<usize> = stmts[range.clone()]
            .iter()
            .filter_map(|s| s.argument)
            .collect();
        used_args.sort_unstable();
        used_args.dedup();
        let (typed, names) = flavored_arguments(k, rt, flavor);
        let params = used_args.iter().map(|&a| &typed[a]);
        let passed = used_args.iter().map(|&a| &names[a]);
        let loads = reads[c].iter().map(|&n| {
            let (x, s) = (ident(n), lit_usize(slot[&n]));
            quote!(let #x = c[#s];)
        });
        let lets = stmts[range].iter().map(|s| &s.tokens);
        let saves = stores[c].iter().map(|&n| {
            let (x, s) = (ident(n), lit_usize(slot[&n]));
            quote!(c[#s] = #x;)
        });
        let f = format_ident!("{}_chunk{}", flavor.prefix, c);
        chunk_fns.extend(quote! {
            #[inline(always)]
            fn #f #generic(#(#params,)* c: &mut #carry_type) #bounds {
                #(#loads)*
                #(#lets)*
                #(#saves)*
            }
        });
        calls.extend(quote!(Self::#f #turbofish(#(#passed,)* &mut c);));
    }
    let outs: Vec<TokenStream> = outs
        .iter()
        .map(|&o| match g.node(o) {
            Node::Const(_) => operand(g, o),
            _ => {
                let s = lit_usize(slot[&o]);
                quote!(c[#s])
            }
        })
        .collect();
    let writes = write_outputs(k, flavor, &outs);
    (
        quote! {
            let mut c = #carry_init;
            #calls
            #writes
        },
        chunk_fns,
    )
}

/// One kernel as associated functions. `doc_suffix` is appended to its doc comment.
///
/// Small kernels (≤ `INLINE_LIMIT` operations) are one `#[inline]` function. A large
/// kernel has one body, `{name}_body`, generic over `scalar::MulAdd` and
/// `#[inline(always)]`, and thin entry points: the public function, which on x86-64 builds
/// without FMA in their target features dispatches once on `scalar::x86_level()` to an
/// AVX2 + FMA or an AVX-512 (VL) wrapper (`#[target_feature]`, the body inlined with
/// `f64::mul_add`, so every product feeding a single sum is fused; AVX-512 also has 32
/// vector registers, which the long RNEA-style chains need: measured on Panda `h`, 126 ns
/// with AVX2 + FMA, 106 ns with AVX-512VL), and otherwise runs the portable body
/// (`scalar::mul_add`, fused already on FMA targets such as `-C target-cpu=native`).
pub fn kernel_fn(k: &Kernel, doc_suffix: &str, rt: &TokenStream) -> TokenStream {
    let name = format_ident!("{}", k.name);
    let into = format_ident!("{}_into", k.name);
    let slots = format_ident!("{}_slots", k.name);
    let (args, arg_names) = arguments(k, rt);
    let outs = output_parameters(k, Some(rt));
    let arrays = output_parameters(k, None);
    let out_names: Vec<proc_macro2::Ident> = (0..k.parts.len()).map(out_ident).collect();
    let mut ret_types: Vec<TokenStream> = k.parts.iter().map(|(_, s)| part_type(s, rt)).collect();
    let ret = if ret_types.len() == 1 {
        ret_types.remove(0)
    } else {
        quote!((#(#ret_types),*))
    };
    let (mut inits, mut views, mut values) = (Vec::new(), Vec::new(), Vec::new());
    for ((_, shape), o) in k.parts.iter().zip(&out_names) {
        let (init, view, value) = part_storage(shape, o, rt);
        inits.push(init);
        views.push(view);
        values.push(value);
    }
    let value = if values.len() == 1 {
        values.remove(0)
    } else {
        quote!((#(#values),*))
    };
    let ops = k.operation_count();
    let doc = format!(" {}\n\n {doc_suffix} {ops} arithmetic operations.", k.doc);
    let into_doc = format!(
        " [`Self::{}`] written in place into column-major arrays (transforms: rotation \
         row-major, then translation): what the slice-based trait implementations call.",
        k.name
    );
    // Both entry points hand the one body its output slots: the typed function the
    // uninitialised storage of its result (the body writes every slot, so `assume_init`
    // is sound), `_into` the caller's arrays (the body only writes initialised values).
    let inline = if ops <= INLINE_LIMIT {
        quote!(#[inline])
    } else {
        quote!()
    };
    let entry_points = quote! {
        #[doc = #doc]
        #inline
        #[must_use]
        pub fn #name(#(#args),*) -> #ret {
            #(#inits)*
            Self::#slots(#(#arg_names,)* #(#views),*);
            unsafe { #value }
        }

        #[doc = #into_doc]
        #[inline]
        pub fn #into(#(#args,)* #(#arrays),*) {
            Self::#slots(#(#arg_names,)* #(unsafe { #rt::kernel::slots_of(#out_names) }),*);
        }
    };
    if ops <= INLINE_LIMIT {
        let flavor = Flavor::scalar(k, rt, quote!(#rt::scalar::mul_add), quote!(), quote!());
        let (b, chunks) = chunked_body(k, rt, &flavor);
        return quote! {
            #entry_points

            #[inline]
            fn #slots(#(#args,)* #(#outs),*) {
                #b
            }
            #chunks
        };
    }
    let body = format_ident!("{}_body", k.name);
    let avx2 = format_ident!("{}_avx2_fma", k.name);
    let avx512 = format_ident!("{}_avx512", k.name);
    let flavor = Flavor::scalar(
        k,
        rt,
        quote!(F::mul_add),
        quote!(<F: #rt::scalar::MulAdd>),
        quote!(::<F>),
    );
    let (b, chunks) = chunked_body(k, rt, &flavor);
    quote! {
        #entry_points

        fn #slots(#(#args,)* #(#outs),*) {
            #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
            match #rt::scalar::x86_level() {
                // SAFETY: the CPU has these features (detected at run time, cached).
                #rt::scalar::X86Level::Avx512 => return unsafe { Self::#avx512(#(#arg_names,)* #(#out_names),*) },
                #rt::scalar::X86Level::Avx2Fma => return unsafe { Self::#avx2(#(#arg_names,)* #(#out_names),*) },
                #rt::scalar::X86Level::Baseline => {}
            }
            Self::#body::<#rt::scalar::PortableMulAdd>(#(#arg_names,)* #(#out_names),*)
        }

        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn #avx2(#(#args,)* #(#outs),*) {
            Self::#body::<#rt::scalar::FusedMulAdd>(#(#arg_names,)* #(#out_names),*)
        }

        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
        unsafe fn #avx512(#(#args,)* #(#outs),*) {
            Self::#body::<#rt::scalar::FusedMulAdd>(#(#arg_names,)* #(#out_names),*)
        }

        #[inline(always)]
        fn #body<F: #rt::scalar::MulAdd>(#(#args,)* #(#outs),*) {
            #b
        }
        #chunks
    }
}

/// Format tokens as a Rust file with a leading comment.
pub fn format_file(header: &str, tokens: TokenStream) -> Result<String, String> {
    let file: syn::File =
        syn::parse2(tokens).map_err(|e| format!("emitted code does not parse: {e}"))?;
    let mut out = String::new();
    for line in header.lines() {
        out.push_str("// ");
        out.push_str(line);
        out.push('\n');
    }
    out.push('\n');
    out.push_str(&prettyplease::unparse(&file));
    Ok(out)
}

/// The batch form of a kernel over SIMD lanes (opt-in per kernel in the Builder): a public
/// `{name}_batch` that evaluates the kernel at every state of its slices (structure of
/// arrays inside: each scalar of the straight-line code becomes one value of a `Lane` type,
/// its `WIDTH` states per pass), dispatching once on `scalar::x86_level()` to an AVX-512
/// (`F64x8`) or AVX2 + FMA (`F64x4`) body, or on FMA targets to `TargetLanes`; elsewhere,
/// and for the states left
/// over, the scalar `_into`. Each state's result is bit-identical to the scalar kernel's
/// (every lane operation is the scalar body's, fused where it is fused). `Err` if the kernel
/// has a scalar argument (constraint kernels' time, parameters): batches are over states.
pub fn kernel_batch_fn(k: &Kernel, rt: &TokenStream) -> Result<TokenStream, String> {
    if let Some(a) = k.args.iter().find(|a| a.scalar) {
        return Err(format!(
            "kernel `{}` takes the scalar argument `{}`: only kernels of vector arguments \
             have a batch form",
            k.name, a.name
        ));
    }
    let flavor = Flavor::lanes(k, rt);
    let (body, chunks) = chunked_body(k, rt, &flavor);
    let (lane_args, names) = flavored_arguments(k, rt, &flavor);
    let (lane, bounds) = (flavor.lane.as_ref().expect("lane flavor"), &flavor.bounds);
    let outs: Vec<proc_macro2::Ident> = (0..k.parts.len()).map(out_ident).collect();
    let out_lens: Vec<Literal> = k.parts.iter().map(|(_, s)| lit_usize(s.len())).collect();
    let arg_lens: Vec<Literal> = k.args.iter().map(|a| lit_usize(a.len)).collect();
    let lane_outs = outs
        .iter()
        .zip(&out_lens)
        .map(|(o, n)| quote!(#o: &mut [#lane; #n]));
    let arg_types: Vec<TokenStream> = arg_lens.iter().map(|n| quote!(&[[f64; #n]])).collect();
    let out_types: Vec<TokenStream> = out_lens.iter().map(|n| quote!(&mut [[f64; #n]])).collect();
    let batch_args: Vec<TokenStream> = names
        .iter()
        .zip(&arg_types)
        .map(|(a, t)| quote!(#a: #t))
        .collect();
    let batch_outs: Vec<TokenStream> = outs
        .iter()
        .zip(&out_types)
        .map(|(o, t)| quote!(#o: #t))
        .collect();
    let name = &k.name;
    let (batch, lanes_body, run) = (
        format_ident!("{}_batch", name),
        format_ident!("{}_lanes", name),
        format_ident!("{}_batch_lanes", name),
    );
    let (avx2, avx512, into) = (
        format_ident!("{}_batch_avx2_fma", name),
        format_ident!("{}_batch_avx512", name),
        format_ident!("{}_into", name),
    );
    let first = &names[0];
    let lengths_agree = names
        .iter()
        .skip(1)
        .chain(&outs)
        .map(|a| quote!(#a.len() == count))
        .collect::<Vec<_>>();
    let doc = format!(
        " [`Self::{name}`] at every state: entry `i` of each output slice from entry `i` \
         of each argument slice (outputs column-major, as `_into` writes them), several \
         states per pass over SIMD lanes (8 with AVX-512, 4 with AVX2 + FMA), each result \
         bit-identical to the scalar kernel's.\n\n # Panics\n If the slices' lengths differ."
    );
    let gathers = names.iter().map(|a| {
        let l = format_ident!("{}_lanes", a);
        quote!(let #l = L::gather(&#a[s..s + L::WIDTH]);)
    });
    let lane_arg_refs = names.iter().map(|a| {
        let l = format_ident!("{}_lanes", a);
        quote!(&#l)
    });
    let lane_out_inits = outs.iter().zip(&out_lens).map(|(o, n)| {
        let l = format_ident!("{}_lanes", o);
        quote!(let mut #l = [L::ZERO; #n];)
    });
    let lane_out_refs = outs.iter().map(|o| {
        let l = format_ident!("{}_lanes", o);
        quote!(&mut #l)
    });
    let scatters = outs.iter().map(|o| {
        let l = format_ident!("{}_lanes", o);
        quote!(L::scatter(&#l, &mut #o[s..s + L::WIDTH]);)
    });
    if names.len() + outs.len() > 6 {
        return Err(format!(
            "kernel `{name}` has more than six arguments and outputs: no batch form"
        ));
    }
    let parallel = format_ident!("{}_batch_parallel", name);
    let parallel_doc = format!(
        " [`Self::{name}_batch`] split across threads (rayon's pool) for large batches: \
         parts of at most `gendyn_core::parallel::MIN_STATES_PER_THREAD` states, each a \
         batch over SIMD lanes on its thread; results identical to `{name}_batch`.\n\n \
         # Panics\n If the slices' lengths differ."
    );
    let part_types = arg_types.iter().chain(&out_types);
    Ok(quote! {
        #[doc = #parallel_doc]
        pub fn #parallel(#(#batch_args,)* #(#batch_outs),*) {
            let count = #first.len();
            assert!(
                #(#lengths_agree)&&*,
                concat!(#name, "_batch_parallel: every slice needs one entry per state")
            );
            #rt::parallel::split_across_threads(
                (#(#names,)* #(#outs,)*),
                &|(#(#names,)* #(#outs,)*): (#(#part_types,)*)| Self::#batch(#(#names,)* #(#outs),*),
            );
        }

        #[doc = #doc]
        pub fn #batch(#(#batch_args,)* #(#batch_outs),*) {
            let count = #first.len();
            assert!(
                #(#lengths_agree)&&*,
                concat!(#name, "_batch: every slice needs one entry per state")
            );
            #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
            match #rt::scalar::x86_level() {
                // SAFETY: the CPU has these features (detected at run time, cached).
                #rt::scalar::X86Level::Avx512 => return unsafe { Self::#avx512(#(#names,)* #(#outs),*) },
                #rt::scalar::X86Level::Avx2Fma => return unsafe { Self::#avx2(#(#names,)* #(#outs),*) },
                #rt::scalar::X86Level::Baseline => {}
            }
            #[cfg(target_feature = "fma")]
            return Self::#run::<#rt::lanes::TargetLanes>(#(#names,)* #(#outs),*);
            #[allow(unreachable_code)]
            for i in 0..count {
                Self::#into(#(&#rt::nalgebra::SVector::from(#names[i]),)* #(&mut #outs[i]),*);
            }
        }

        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn #avx2(#(#batch_args,)* #(#batch_outs),*) {
            Self::#run::<#rt::lanes::F64x4>(#(#names,)* #(#outs),*)
        }

        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
        unsafe fn #avx512(#(#batch_args,)* #(#batch_outs),*) {
            Self::#run::<#rt::lanes::F64x8>(#(#names,)* #(#outs),*)
        }

        /// Whole passes of `L::WIDTH` states over the lanes, the rest through the scalar
        /// kernel.
        #[inline(always)]
        fn #run<L: #rt::lanes::Lane>(#(#batch_args,)* #(#batch_outs),*) #bounds {
            let count = #first.len();
            let full = count - count % L::WIDTH;
            let mut s = 0;
            while s < full {
                #(#gathers)*
                #(#lane_out_inits)*
                Self::#lanes_body::<L>(#(#lane_arg_refs,)* #(#lane_out_refs),*);
                #(#scatters)*
                s += L::WIDTH;
            }
            for i in full..count {
                Self::#into(#(&#rt::nalgebra::SVector::from(#names[i]),)* #(&mut #outs[i]),*);
            }
        }

        #[inline(always)]
        fn #lanes_body<L: #rt::lanes::Lane>(#(#lane_args,)* #(#lane_outs),*) #bounds {
            #body
        }
        #chunks
    })
}
