//! Emission: kernels → straight-line Rust (`quote` tokens, formatted by `prettyplease`).
//!
//! Each live node becomes one single-assignment `let` (rustc compiles these fast and keeps
//! values in registers); constants are inlined as literals; a `sin`/`cos` pair of the same
//! argument becomes one `sin_cos()` call; outputs fill fixed-size nalgebra types. The
//! emitted code depends only on the runtime crate (and nalgebra through it).

use crate::graph::{Binary, Node, NodeId, Unary};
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

fn literal(x: f64) -> TokenStream {
    if x.is_nan() {
        quote!(f64::NAN)
    } else if x.is_infinite() {
        if x > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        }
    } else {
        let l = Literal::f64_suffixed(x.abs());
        if x < 0.0 {
            quote!((-#l))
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

/// The body of a kernel: `let` bindings for every live node.
fn body(k: &Kernel, rt: &TokenStream, ma: &TokenStream) -> (TokenStream, Vec<TokenStream>) {
    let g = &k.graph;
    let live = g.live(&k.outputs);
    // input node -> (argument, index)
    let mut input_at: HashMap<NodeId, (usize, usize)> = HashMap::new();
    let mut next = 0usize;
    for (a, arg) in k.args.iter().enumerate() {
        for i in 0..arg.len {
            input_at.insert(g.inputs()[next].1, (a, i));
            next += 1;
        }
    }
    // sin/cos of the same argument, both live: emit one sin_cos.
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
    let operand = |id: NodeId| -> TokenStream {
        match g.node(id) {
            Node::Const(b) => literal(f64::from_bits(b)),
            _ => {
                let i = ident(id);
                quote!(#i)
            }
        }
    };
    let receiver = |id: NodeId| -> TokenStream {
        match g.node(id) {
            Node::Const(b) => {
                let l = literal(f64::from_bits(b));
                quote!((#l))
            }
            _ => operand(id),
        }
    };
    // Uses of each node by live nodes and outputs: a product used once, by a sum, is fused
    // into it (`scalar::mul_add`), as C compilers contract `a*b + c` by default.
    let mut uses = vec![0u32; g.nodes().len()];
    for (id, n) in g.nodes().iter().enumerate() {
        if !live[id] {
            continue;
        }
        match *n {
            Node::Unary(_, a) => uses[a as usize] += 1,
            Node::Binary(_, a, b) => {
                uses[a as usize] += 1;
                uses[b as usize] += 1;
            }
            _ => {}
        }
    }
    for o in &k.outputs {
        uses[o.node() as usize] += 1;
    }
    let fusable = |id: NodeId| -> Option<(NodeId, NodeId)> {
        match g.node(id) {
            Node::Binary(Binary::Mul, x, y) if uses[id as usize] == 1 => Some((x, y)),
            _ => None,
        }
    };
    let mut fused = vec![false; g.nodes().len()];
    for (id, n) in g.nodes().iter().enumerate() {
        if !live[id] {
            continue;
        }
        if let Node::Binary(Binary::Add | Binary::Sub, a, b) = *n {
            if fusable(a).is_some() {
                fused[a as usize] = true;
            } else if fusable(b).is_some() {
                fused[b as usize] = true;
            }
        }
    }
    let mut lets = TokenStream::new();
    let mut paired: Vec<bool> = vec![false; g.nodes().len()];
    // Every live input first, then one vectorisable `sin_cos_array` over all angles whose
    // sine or cosine is used (the joint angles), then the rest.
    let mut emitted = vec![false; g.nodes().len()];
    for (id, n) in g.nodes().iter().enumerate() {
        if live[id] {
            if let Node::Input(_) = n {
                let (a, i) = input_at[&(id as NodeId)];
                lets.extend(read_input(k, ident(id as NodeId), a, i));
                emitted[id] = true;
            }
        }
    }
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
        lets.extend(
            quote!(let ([#(#sins),*], [#(#coss),*]) = #rt::scalar::sin_cos_array([#(#args),*]);),
        );
        for a in &angles {
            for m in [&sin_of, &cos_of] {
                if let Some(&id) = m.get(a) {
                    emitted[id as usize] = true;
                }
            }
        }
    }
    for (id, n) in g.nodes().iter().enumerate() {
        let id = id as NodeId;
        if !live[id as usize] || emitted[id as usize] {
            continue;
        }
        let x = ident(id);
        let stmt = match *n {
            Node::Const(_) => continue,
            Node::Input(_) => {
                let (a, i) = input_at[&id];
                read_input(k, x, a, i)
            }
            Node::Unary(Unary::Sin | Unary::Cos, a)
                if sin_of.contains_key(&a) && cos_of.contains_key(&a) =>
            {
                if paired[id as usize] {
                    continue;
                }
                let (sn, cn) = (sin_of[&a], cos_of[&a]);
                paired[sn as usize] = true;
                paired[cn as usize] = true;
                let (sx, cx, o) = (ident(sn), ident(cn), operand(a));
                quote!(let (#sx, #cx) = #rt::scalar::sin_cos(#o);)
            }
            Node::Unary(op, a) => {
                let r = receiver(a);
                let e = match op {
                    Unary::Neg => {
                        let o = operand(a);
                        quote!(-#o)
                    }
                    Unary::Sin => quote!(#r.sin()),
                    Unary::Cos => quote!(#r.cos()),
                    Unary::Sqrt => quote!(#r.sqrt()),
                    Unary::Exp => quote!(#r.exp()),
                    Unary::Ln => quote!(#r.ln()),
                    Unary::Abs => quote!(#r.abs()),
                    Unary::Tan => quote!(#r.tan()),
                };
                quote!(let #x = #e;)
            }
            Node::Binary(Binary::Mul, _, _) if fused[id as usize] => continue,
            Node::Binary(op @ (Binary::Add | Binary::Sub), a, b)
                if fused[a as usize] || fused[b as usize] =>
            {
                let fma = |m: NodeId| {
                    let (x, y) = fusable(m).expect("fused product");
                    (operand(x), operand(y))
                };
                let e = if fused[a as usize] {
                    // x·y ± b
                    let ((p, r), ob) = (fma(a), operand(b));
                    if op == Binary::Add {
                        quote!(#ma(#p, #r, #ob))
                    } else {
                        quote!(#ma(#p, #r, -#ob))
                    }
                } else {
                    // a ± x·y
                    let ((p, r), oa) = (fma(b), operand(a));
                    if op == Binary::Add {
                        quote!(#ma(#p, #r, #oa))
                    } else {
                        quote!(#ma(-#p, #r, #oa))
                    }
                };
                quote!(let #x = #e;)
            }
            Node::Binary(op, a, b) => {
                let (oa, ob) = (operand(a), operand(b));
                let e = match op {
                    Binary::Add => quote!(#oa + #ob),
                    Binary::Sub => quote!(#oa - #ob),
                    Binary::Mul => quote!(#oa * #ob),
                    Binary::Div => quote!(#oa / #ob),
                    Binary::Pow => {
                        let r = receiver(a);
                        quote!(#r.powf(#ob))
                    }
                    Binary::Atan2 => {
                        let r = receiver(a);
                        quote!(#r.atan2(#ob))
                    }
                };
                quote!(let #x = #e;)
            }
        };
        lets.extend(stmt);
    }
    let outs = k.outputs.iter().map(|o| operand(o.node())).collect();
    (lets, outs)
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

fn part_value(shape: &PartShape, vals: &[TokenStream], rt: &TokenStream) -> TokenStream {
    match *shape {
        PartShape::Vector(n) => {
            let n = lit_usize(n);
            quote!(#rt::nalgebra::SVector::<f64, #n>::from_column_slice(&[#(#vals),*]))
        }
        PartShape::Matrix(r, c) => {
            let (r, c) = (lit_usize(r), lit_usize(c));
            quote!(#rt::nalgebra::SMatrix::<f64, #r, #c>::from_column_slice(&[#(#vals),*]))
        }
        PartShape::Transform => {
            let (r0, r1, r2, t) = (&vals[0..3], &vals[3..6], &vals[6..9], &vals[9..12]);
            quote!(#rt::spatial::Transform {
                rot: #rt::spatial::Mat3([[#(#r0),*], [#(#r1),*], [#(#r2),*]]),
                trans: #rt::spatial::Vec3([#(#t),*]),
            })
        }
    }
}

/// One kernel as an associated function. `doc_suffix` is appended to its doc comment.
pub fn kernel_fn(k: &Kernel, doc_suffix: &str, rt: &TokenStream) -> TokenStream {
    let name = format_ident!("{}", k.name);
    let arg_names: Vec<proc_macro2::Ident> =
        k.args.iter().map(|a| format_ident!("{}", a.name)).collect();
    let args: Vec<TokenStream> = k
        .args
        .iter()
        .map(|arg| {
            let a = format_ident!("{}", arg.name);
            let n = lit_usize(arg.len);
            if arg.scalar {
                quote!(#a: f64)
            } else {
                quote!(#a: &#rt::nalgebra::SVector<f64, #n>)
            }
        })
        .collect();
    let mut ret_types = Vec::new();
    for (_, shape) in &k.parts {
        ret_types.push(part_type(shape, rt));
    }
    let ret = if ret_types.len() == 1 {
        ret_types.remove(0)
    } else {
        quote!((#(#ret_types),*))
    };
    let body_with = |ma: &TokenStream| {
        let (lets, outs) = body(k, rt, ma);
        let mut at = 0;
        let mut values = Vec::new();
        for (_, shape) in &k.parts {
            values.push(part_value(shape, &outs[at..at + shape.len()], rt));
            at += shape.len();
        }
        let value = if values.len() == 1 {
            values.remove(0)
        } else {
            quote!((#(#values),*))
        };
        quote!(#lets #value)
    };
    let ops = k.operation_count();
    let doc = format!(" {}\n\n {doc_suffix} {ops} arithmetic operations.", k.doc);
    if ops <= INLINE_LIMIT {
        let b = body_with(&quote!(#rt::scalar::mul_add));
        return quote! {
            #[doc = #doc]
            #[inline]
            #[must_use]
            pub fn #name(#(#args),*) -> #ret {
                #b
            }
        };
    }
    // Large kernels are emitted three times: a portable body, and for x86-64 builds without
    // FMA in their target features an AVX2 + FMA body and an AVX-512 (VL) body, one chosen
    // once at run time. The fused bodies fuse every product that feeds a single sum; the
    // AVX-512 one also has 32 vector registers, which the long RNEA-style chains need
    // (measured on Panda h: 126 ns with AVX2 + FMA, 106 ns with AVX-512VL). Builds with FMA
    // enabled (`-C target-cpu=native`) use the portable body, fused already.
    let portable = format_ident!("{}_portable", k.name);
    let avx2 = format_ident!("{}_avx2_fma", k.name);
    let avx512 = format_ident!("{}_avx512", k.name);
    let portable_body = body_with(&quote!(#rt::scalar::mul_add));
    let fused_body = body_with(&quote!(f64::mul_add));
    quote! {
        #[doc = #doc]
        #[must_use]
        pub fn #name(#(#args),*) -> #ret {
            #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
            match #rt::scalar::x86_level() {
                // SAFETY: the CPU has these features (detected at run time, cached).
                #rt::scalar::X86Level::Avx512 => return unsafe { Self::#avx512(#(#arg_names),*) },
                #rt::scalar::X86Level::Avx2Fma => return unsafe { Self::#avx2(#(#arg_names),*) },
                #rt::scalar::X86Level::Baseline => {}
            }
            Self::#portable(#(#arg_names),*)
        }

        #[doc(hidden)]
        #[must_use]
        pub fn #portable(#(#args),*) -> #ret {
            #portable_body
        }

        #[doc(hidden)]
        #[must_use]
        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[target_feature(enable = "avx2,fma")]
        pub unsafe fn #avx2(#(#args),*) -> #ret {
            #fused_body
        }

        #[doc(hidden)]
        #[must_use]
        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
        pub unsafe fn #avx512(#(#args),*) -> #ret {
            #fused_body
        }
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
