//! # gendyn-macros
//!
//! `robot!`: the same generated code as the `build.rs` Builder ([`gendyn_codegen::Robot`]),
//! inline. Use it through the facade, `gendyn::robot!`. Errors are `compile_error!` at the
//! offending span: the URDF path, a link, a kernel name, or the exact tokens of a
//! constraint expression (unknown link or joint, unknown function, wrong arity, parse
//! error, a velocity term that is not affine), with "did you mean" where that helps.

use gendyn_codegen::suggest::suggestion_among;
use gendyn_codegen::{CodegenError, OptionalKernel, Robot};
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote, ToTokens};
use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{braced, bracketed, Expr, Ident, LitStr, Token};

/// Generate a robot's dynamics (and constraint sets) at compile time.
///
/// ```ignore
/// gendyn::robot! {
///     name: Planar2,                       // the generated type
///     urdf: "urdf/planar2.urdf",           // relative to CARGO_MANIFEST_DIR
///     links: ["tip"],                      // optional: placement + Jacobian kernels
///     kernels: ["coriolis"],               // optional: as `gendyn generate --kernels` (ABA is on by default)
///     constraints: {                       // optional: one generated type per set
///         reach = {
///             let p = position("tip");
///             [p.x - param("x"), p.z - param("z")]
///         },
///     },
///     mimic: false,                        // optional: the URDF's <mimic> rows as set `mimic`
///     runtime: gendyn,                     // optional: crate path of the runtime (default `gendyn`)
/// }
/// ```
///
/// expands to `Planar2` (the `Dynamics` type with typed kernels) and `Planar2Reach` (a
/// `Constraint` with `terms(q, qd, t, params, reference, reference_d, reference_dd)`).
/// The URDF is `include_bytes!`d, so editing it rebuilds.
#[proc_macro]
pub fn robot(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let spec = syn::parse_macro_input!(input as Spec);
    match expand(&spec) {
        Ok(t) => t.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

struct ConstraintDef {
    name: Ident,
    expr: Expr,
}

struct Spec {
    name: Ident,
    urdf: LitStr,
    links: Vec<LitStr>,
    kernels: Vec<LitStr>,
    constraints: Vec<ConstraintDef>,
    mimic: Option<syn::LitBool>,
    runtime: Option<syn::Path>,
}

const KEYS: [&str; 7] = [
    "name",
    "urdf",
    "links",
    "kernels",
    "constraints",
    "mimic",
    "runtime",
];

fn strings(input: ParseStream) -> syn::Result<Vec<LitStr>> {
    let content;
    bracketed!(content in input);
    let list = Punctuated::<LitStr, Token![,]>::parse_terminated(&content)?;
    Ok(list.into_iter().collect())
}

impl Parse for Spec {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let mut name = None;
        let mut urdf = None;
        let (mut links, mut kernels, mut constraints) = (Vec::new(), Vec::new(), Vec::new());
        let (mut mimic, mut runtime) = (None, None);
        let mut seen: Vec<String> = Vec::new();
        while !input.is_empty() {
            let key: Ident = input.parse()?;
            let k = key.to_string();
            if !KEYS.contains(&k.as_str()) {
                return Err(syn::Error::new(
                    key.span(),
                    format!("unknown key `{k}`{}", suggestion_among(&k, KEYS, "keys")),
                ));
            }
            if seen.contains(&k) {
                return Err(syn::Error::new(key.span(), format!("`{k}` is given twice")));
            }
            seen.push(k.clone());
            input.parse::<Token![:]>()?;
            match k.as_str() {
                "name" => name = Some(input.parse::<Ident>()?),
                "urdf" => urdf = Some(input.parse::<LitStr>()?),
                "links" => links = strings(input)?,
                "kernels" => kernels = strings(input)?,
                "mimic" => mimic = Some(input.parse::<syn::LitBool>()?),
                "runtime" => runtime = Some(input.parse::<syn::Path>()?),
                _ => {
                    let content;
                    braced!(content in input);
                    while !content.is_empty() {
                        let name: Ident = content.parse()?;
                        content.parse::<Token![=]>()?;
                        let expr: Expr = content.parse()?;
                        constraints.push(ConstraintDef { name, expr });
                        if content.is_empty() {
                            break;
                        }
                        content.parse::<Token![,]>()?;
                    }
                }
            }
            if input.is_empty() {
                break;
            }
            input.parse::<Token![,]>()?;
        }
        let missing = |what: &str| {
            syn::Error::new(
                Span::call_site(),
                format!("`robot!` needs `{what}: …` (keys: {})", KEYS.join(", ")),
            )
        };
        Ok(Spec {
            name: name.ok_or_else(|| missing("name"))?,
            urdf: urdf.ok_or_else(|| missing("urdf"))?,
            links,
            kernels,
            constraints,
            mimic,
            runtime,
        })
    }
}

/// A constraint's tokens: a block's statements (spans kept), or the expression itself.
fn constraint_body(expr: &Expr) -> TokenStream {
    match expr {
        Expr::Block(b) if b.attrs.is_empty() && b.label.is_none() => {
            let stmts = &b.block.stmts;
            quote!(#(#stmts)*)
        }
        e => e.to_token_stream(),
    }
}

fn expand(spec: &Spec) -> syn::Result<TokenStream> {
    let dir = std::env::var("CARGO_MANIFEST_DIR").map_err(|_| {
        syn::Error::new(
            spec.urdf.span(),
            "CARGO_MANIFEST_DIR is not set (is this cargo?)",
        )
    })?;
    let path = std::path::Path::new(&dir).join(spec.urdf.value());
    let at_urdf = |e: &dyn std::fmt::Display| syn::Error::new(spec.urdf.span(), e.to_string());
    let mut robot = Robot::from_urdf(&path).map_err(|e| at_urdf(&e))?;
    for link in &spec.links {
        if robot.model().frame_index(&link.value()).is_none() {
            let names = robot.model().frame_names();
            return Err(syn::Error::new(
                link.span(),
                format!(
                    "unknown link `{}`{}",
                    link.value(),
                    suggestion_among(&link.value(), names, "links")
                ),
            ));
        }
    }
    robot = robot
        .name(&spec.name.to_string())
        .links(spec.links.iter().map(LitStr::value));
    for k in &spec.kernels {
        let Some(kernel) = OptionalKernel::from_short_name(&k.value()) else {
            let names = OptionalKernel::ALL.map(OptionalKernel::short_name);
            return Err(syn::Error::new(
                k.span(),
                format!(
                    "unknown kernel `{}`{}",
                    k.value(),
                    suggestion_among(&k.value(), names, "optional kernels")
                ),
            ));
        };
        robot = robot.kernel(kernel);
    }
    let runtime = spec.runtime.as_ref().map_or_else(
        || "gendyn".to_string(),
        |p| p.to_token_stream().to_string().replace(' ', ""),
    );
    robot = robot.runtime_crate(&runtime);
    for c in &spec.constraints {
        let n = c.name.to_string();
        if syn::parse_str::<Ident>(&n).is_err() || n.starts_with('_') {
            return Err(syn::Error::new(
                c.name.span(),
                "a constraint name is a snake_case identifier",
            ));
        }
    }
    for c in &spec.constraints {
        robot = robot.constraint_tokens(&c.name.to_string(), constraint_body(&c.expr));
    }
    if spec.mimic.as_ref().is_some_and(|b| b.value) {
        robot = robot.mimic_constraints();
    }
    let (tokens, _) = robot.tokens().map_err(|e| match e {
        CodegenError::ConstraintSyntax { error, .. } => error,
        CodegenError::BadName(_) => syn::Error::new(spec.name.span(), e.to_string()),
        CodegenError::Constraint { .. } => match &spec.mimic {
            Some(m) => syn::Error::new(m.span, e.to_string()),
            None => syn::Error::new(Span::call_site(), e.to_string()),
        },
        other => syn::Error::new(Span::call_site(), other.to_string()),
    })?;
    let module = format_ident!("__gendyn_{}", spec.name.to_string().to_lowercase());
    let urdf_path = path.to_string_lossy().into_owned();
    Ok(quote! {
        #[allow(clippy::all, clippy::pedantic, unused, missing_docs, non_snake_case)]
        #[doc(hidden)]
        mod #module {
            // Rebuild when the URDF changes (stable proc macros have no other file tracking).
            const _: &[u8] = include_bytes!(#urdf_path);
            #tokens
        }
        pub use #module::*;
    })
}
