//! Code generation: from a checked [`ProblemFile`] to the problem type, its
//! named scalar-generic structs, its evaluation functions and its
//! `System`/`Problem` implementations.
//!
//! Every expression the user wrote is emitted with its own spans, inside a
//! function generic over the number type `D` and evaluated as `Real<D>`; the
//! parameters are plain `f64` locals. The `System` methods wrap those
//! functions in small kernels that the engine differentiates in the space of
//! the expression's active variables.

use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote, quote_spanned};
use syn::{Expr, Ident, LitStr};

use crate::check::{Names, Root, Uses, no_duplicates, scan};
use crate::parse::{Cmp, Constraint, DerivedStmt, ProblemFile};

/// A constraint after normalization to `lo <= e <= hi`.
struct Normalized {
    expr: TokenStream,
    lo: Option<Expr>,
    hi: Option<Expr>,
    text: String,
    uses: Uses,
}

/// A simple bound `lo <= q.x <= hi` or `lo <= u.x <= hi`.
struct SimpleBound {
    root: Root,
    index: usize,
    lo: Option<Expr>,
    hi: Option<Expr>,
}

fn lit(s: &str) -> LitStr {
    LitStr::new(s, Span::call_site())
}

fn doc_string(file: &ProblemFile) -> String {
    let mut lines = Vec::new();
    for attr in &file.attrs {
        if attr.path().is_ident("doc")
            && let syn::Meta::NameValue(nv) = &attr.meta
            && let Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
        {
            lines.push(s.value().trim().to_string());
        }
    }
    lines.join("\n")
}

/// The terminal and time declarations; what a file leaves out is `Any`, or
/// for a variant (`base` given) what its base declares.
fn terminal_tokens(
    k: &TokenStream,
    file: &ProblemFile,
    outputs: Option<&[String]>,
    base: Option<&syn::Path>,
) -> syn::Result<(TokenStream, TokenStream, TokenStream)> {
    let (mut conf, mut vel, default_time) = match base {
        Some(b) => (
            quote!(#b::INFO.terminal),
            quote!(#b::INFO.terminal_velocity),
            quote!(#b::INFO.time),
        ),
        None => (
            quote!(#k::system::TerminalConfiguration::Any),
            quote!(#k::system::TerminalVelocity::Any),
            quote!(#k::system::TimeMode::Any),
        ),
    };
    if let Some(t) = &file.terminal {
        if let Some(c) = &t.configuration {
            let s = c.to_string();
            conf = match s.as_str() {
                "q" => quote!(#k::system::TerminalConfiguration::Coordinates),
                "any" => quote!(#k::system::TerminalConfiguration::Any),
                "free" => quote!(#k::system::TerminalConfiguration::Free),
                name => {
                    if let Some(outs) = outputs
                        && !outs.iter().any(|o| o == name)
                    {
                        return Err(syn::Error::new(
                            c.span(),
                            format!(
                                "terminal configuration `{name}` is neither `q`, `free`, `any` nor an output \
                                 (outputs: {})",
                                outs.join(", ")
                            ),
                        ));
                    }
                    let l = lit(name);
                    quote!(#k::system::TerminalConfiguration::Output(#l))
                }
            };
        }
        if let Some(v) = &t.velocity {
            vel = match v.to_string().as_str() {
                "free" => quote!(#k::system::TerminalVelocity::Free),
                "fixed" => quote!(#k::system::TerminalVelocity::Fixed),
                "any" => quote!(#k::system::TerminalVelocity::Any),
                _ => {
                    return Err(syn::Error::new(
                        v.span(),
                        "terminal velocity is `free`, `fixed` or `any`",
                    ));
                }
            };
        }
        let _ = t.span;
    }
    let time = match &file.time {
        None => default_time,
        Some(t) => match t.to_string().as_str() {
            "fixed" => quote!(#k::system::TimeMode::Fixed),
            "free" => quote!(#k::system::TimeMode::Free),
            "any" => quote!(#k::system::TimeMode::Any),
            _ => {
                return Err(syn::Error::new(
                    t.span(),
                    "the time mode is `fixed`, `free` or `any`",
                ));
            }
        },
    };
    Ok((conf, vel, time))
}

/// Generates a variant `pub B = A { terminal {...} time {...} }`.
fn variant(k: &TokenStream, file: &ProblemFile, base: &syn::Path) -> syn::Result<TokenStream> {
    let allowed_only = file.params.is_empty()
        && file.derived.is_empty()
        && file.coords.is_none()
        && file.controls.is_none()
        && file.lagrangian.is_none()
        && file.mass_matrix.is_none()
        && file.potential.is_none()
        && file.forces.is_none()
        && file.input_matrix.is_none()
        && file.cost.is_none()
        && file.midpoint_cost.is_none()
        && file.constraints.is_empty()
        && file.midpoint_constraints.is_empty()
        && file.outputs.is_empty();
    if !allowed_only {
        return Err(syn::Error::new(
            file.name.span(),
            format!(
                "`{}` is a variant of another problem: it may only declare `terminal` and `time`",
                file.name
            ),
        ));
    }
    let name = &file.name;
    let vis = &file.vis;
    let attrs = &file.attrs;
    let doc = lit(&doc_string(file));
    let name_lit = lit(&name.to_string());
    let (conf, vel, time) = terminal_tokens(k, file, None, Some(base))?;
    let mut checks = TokenStream::new();
    if let Some(t) = &file.terminal
        && let Some(c) = &t.configuration
        && !matches!(c.to_string().as_str(), "q" | "any" | "free")
    {
        // The base's outputs are known only to the compiler: look the name up
        // in a constant, so that a wrong name fails with a message at it.
        let out_name = lit(&c.to_string());
        let message = lit(&format!(
            "terminal configuration `{c}` is neither `q`, `free`, `any` nor an output of `{}`",
            quote!(#base).to_string().replace(' ', "")
        ));
        checks.extend(quote_spanned! {c.span()=>
            const _: () = {
                const fn same(a: &str, b: &str) -> bool {
                    let (a, b) = (a.as_bytes(), b.as_bytes());
                    if a.len() != b.len() {
                        return false;
                    }
                    let mut i = 0;
                    while i < a.len() {
                        if a[i] != b[i] {
                            return false;
                        }
                        i += 1;
                    }
                    true
                }
                let outputs = #base::INFO.outputs;
                let mut i = 0;
                let mut found = false;
                while i < outputs.len() {
                    found |= same(outputs[i].name, #out_name);
                    i += 1;
                }
                ::core::assert!(found, #message);
            };
        });
    }
    Ok(quote! {
        #(#attrs)*
        #[derive(Clone, Copy, Debug, PartialEq)]
        #vis struct #name(pub #base);

        #checks

        impl #name {
            /// What this problem file declares.
            pub const INFO: #k::system::SystemInfo = #k::system::SystemInfo {
                name: #name_lit,
                doc: #doc,
                terminal: #conf,
                terminal_velocity: #vel,
                time: #time,
                ..#base::INFO
            };
        }

        impl ::core::ops::Deref for #name {
            type Target = #base;
            fn deref(&self) -> &#base {
                &self.0
            }
        }

        impl #k::system::System for #name {
            fn info(&self) -> &'static #k::system::SystemInfo {
                static INFO: #k::system::SystemInfo = #name::INFO;
                &INFO
            }
            fn parameters(&self) -> ::std::vec::Vec<(&'static str, f64)> { self.0.parameters() }
            fn coord_bounds(&self) -> ::std::vec::Vec<#k::system::Interval> { self.0.coord_bounds() }
            fn control_bounds(&self) -> ::std::vec::Vec<#k::system::Interval> { self.0.control_bounds() }
            fn node_constraint_bounds(&self) -> ::std::vec::Vec<#k::system::Interval> { self.0.node_constraint_bounds() }
            fn midpoint_constraint_bounds(&self) -> ::std::vec::Vec<#k::system::Interval> { self.0.midpoint_constraint_bounds() }
            fn lagrangian_jet(&self, y: &[f64], order: #k::jet::Order, w: ::core::option::Option<&[f64]>, out: &mut #k::jet::ScalarJet) {
                self.0.lagrangian_jet(y, order, w, out)
            }
            fn lagrangian_jet_reference(&self, y: &[f64], order: #k::jet::Order, w: ::core::option::Option<&[f64]>, out: &mut #k::jet::ScalarJet) {
                self.0.lagrangian_jet_reference(y, order, w, out)
            }
            fn forces_jet(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) { self.0.forces_jet(x, order, out) }
            fn forces_jet_contracted(&self, x: &[f64], mu: &[f64], out: &mut #k::jet::VectorJet, hess: &mut [f64]) { self.0.forces_jet_contracted(x, mu, out, hess) }
            fn forces_jet_reference(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) { self.0.forces_jet_reference(x, order, out) }
            fn node_cost_jet(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::ScalarJet) { self.0.node_cost_jet(x, order, out) }
            fn midpoint_cost_jet(&self, y: &[f64], order: #k::jet::Order, out: &mut #k::jet::ScalarJet) { self.0.midpoint_cost_jet(y, order, out) }
            fn node_constraints_jet(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) { self.0.node_constraints_jet(x, order, out) }
            fn midpoint_constraints_jet(&self, y: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) { self.0.midpoint_constraints_jet(y, order, out) }
            fn output_jet(&self, index: usize, q: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) { self.0.output_jet(index, q, order, out) }
        }

        impl #k::system::Problem for #name {
            fn with_params(overrides: &[#k::system::ParamOverride]) -> ::core::result::Result<Self, #k::system::ProblemError> {
                <#base as #k::system::Problem>::with_params(overrides).map(#name)
            }
        }
    })
}

fn is_simple_var(e: &Expr) -> Option<(Root, String)> {
    let Expr::Field(f) = e else { return None };
    let Expr::Path(p) = &*f.base else { return None };
    let root = match p.path.get_ident()?.to_string().as_str() {
        "q" => Root::Q,
        "u" => Root::U,
        _ => return None,
    };
    match &f.member {
        syn::Member::Named(id) => Some((root, id.to_string())),
        _ => None,
    }
}

fn normalize(
    c: &Constraint,
    names: &Names,
    allowed: &[Root],
    why: &dyn Fn(Root) -> String,
) -> syn::Result<Normalized> {
    let uses: Vec<Uses> = c
        .parts
        .iter()
        .map(|p| scan(p, names, allowed, why))
        .collect::<syn::Result<_>>()?;
    let text = c.text.clone();
    let mut uses = uses;
    if c.ops.len() == 2 {
        if uses[0].any() || uses[2].any() {
            let side = if uses[0].any() {
                &c.parts[0]
            } else {
                &c.parts[2]
            };
            return Err(syn::Error::new_spanned(
                side,
                format!(
                    "in `{text}` the outer sides of a two-sided constraint must be constants; \
                     write two one-sided constraints instead"
                ),
            ));
        }
        if !uses[1].any() {
            return Err(syn::Error::new_spanned(
                &c.tokens,
                format!("`{text}` involves no coordinate, velocity or control"),
            ));
        }
        let e = &c.parts[1];
        let (lo, hi) = match c.ops[0] {
            Cmp::Le => (c.parts[0].clone(), c.parts[2].clone()),
            _ => (c.parts[2].clone(), c.parts[0].clone()),
        };
        return Ok(Normalized {
            expr: quote!(#e),
            lo: Some(lo),
            hi: Some(hi),
            text,
            uses: uses.swap_remove(1),
        });
    }
    let (a, b) = (&c.parts[0], &c.parts[1]);
    let op = c.ops[0];
    let zero: Expr = syn::parse_quote!(0.0);
    let (expr, lo, hi, u) = match (uses[0].any(), uses[1].any()) {
        (false, false) => {
            return Err(syn::Error::new_spanned(
                &c.tokens,
                format!("`{text}` involves no coordinate, velocity or control"),
            ));
        }
        (true, false) => {
            let (lo, hi) = match op {
                Cmp::Le => (None, Some(b.clone())),
                Cmp::Ge => (Some(b.clone()), None),
                Cmp::Eq => (Some(b.clone()), Some(b.clone())),
            };
            (quote!(#a), lo, hi, uses.swap_remove(0))
        }
        (false, true) => {
            let (lo, hi) = match op {
                Cmp::Le => (Some(a.clone()), None),
                Cmp::Ge => (None, Some(a.clone())),
                Cmp::Eq => (Some(a.clone()), Some(a.clone())),
            };
            (quote!(#b), lo, hi, uses.swap_remove(1))
        }
        (true, true) => {
            let (lo, hi) = match op {
                Cmp::Le => (None, Some(zero)),
                Cmp::Ge => (Some(zero), None),
                Cmp::Eq => (Some(zero.clone()), Some(zero)),
            };
            let mut u = uses.swap_remove(0);
            u.merge(uses.swap_remove(0));
            (quote!((#a) - (#b)), lo, hi, u)
        }
    };
    Ok(Normalized {
        expr,
        lo,
        hi,
        text,
        uses: u,
    })
}

fn bound_tokens(b: &Option<Expr>, inf: TokenStream) -> TokenStream {
    match b {
        Some(e) => quote!({ #[allow(clippy::unnecessary_cast)] let v = (#e) as f64; v }),
        None => inf,
    }
}

fn index_list(v: impl IntoIterator<Item = usize>) -> (usize, TokenStream) {
    let v: Vec<usize> = v.into_iter().collect();
    (v.len(), quote!([#(#v),*]))
}

fn why_for(section: &'static str) -> impl Fn(Root) -> String {
    move |r: Root| match (section, r) {
        ("lagrangian", Root::U) => {
            "controls cannot appear in the Lagrangian: a control acts through `forces`".into()
        }
        ("mass_matrix" | "potential" | "input_matrix", Root::U) => {
            format!("controls cannot appear in the `{section}`: a control acts through `forces`")
        }
        ("input_matrix", Root::Qd) => {
            "the `input_matrix` depends on the configuration `q` only".into()
        }
        ("mass_matrix" | "potential", Root::Qd) => format!(
            "the `{section}` depends on the configuration `q` only; velocities enter through `½ qdᵀ M qd`"
        ),
        ("forces", Root::Qd) => {
            "the forces are `Q(q, u)`: they cannot depend on the velocities `qd` \
             (velocity-dependent forces such as damping are not supported)"
                .into()
        }
        ("cost" | "constraints" | "outputs", Root::Qd) => format!(
            "velocities `qd` live at interval midpoints, not at nodes: use them in `midpoint_cost` or \
             `midpoint_constraints`, not in `{section}`"
        ),
        ("outputs", Root::U) => "outputs are functions of the configuration `q` only".into(),
        ("midpoint_cost" | "midpoint_constraints", Root::U) => format!(
            "controls live at nodes, not at interval midpoints: use them in `cost` or `constraints`, not in `{section}`"
        ),
        (_, r) => format!(
            "`{}` cannot appear in `{section}`: parameters and derived values are constants",
            match r {
                Root::Q => "q",
                Root::Qd => "qd",
                Root::U => "u",
            }
        ),
    }
}

/// The body of `mass_matrix` or `input_matrix`: a nested array literal gets
/// its entries converted one by one (so `f64` and `Real` entries mix);
/// anything else goes through `IntoMatrix` (nested arrays, nalgebra matrices).
fn matrix_body(
    k: &TokenStream,
    body: &syn::Block,
    rows: usize,
    cols: usize,
    what: &str,
    span: Span,
) -> syn::Result<TokenStream> {
    let (init, tail) = match body.stmts.split_last() {
        Some((syn::Stmt::Expr(e, None), init)) => (init, e),
        _ => {
            return Err(syn::Error::new(
                span,
                format!(
                    "`{what}` must end with the matrix: `[[a, b], [c, d]]` or a nalgebra matrix"
                ),
            ));
        }
    };
    if let Expr::Array(rs) = tail
        && rs.elems.iter().all(|r| matches!(r, Expr::Array(_)))
    {
        if rs.elems.len() != rows {
            return Err(syn::Error::new_spanned(
                tail,
                format!(
                    "the {what} must have {rows} rows, one per coordinate; this one has {}",
                    rs.elems.len()
                ),
            ));
        }
        let mut out_rows = Vec::new();
        for r in &rs.elems {
            let Expr::Array(r) = r else { unreachable!() };
            if r.elems.len() != cols {
                return Err(syn::Error::new_spanned(
                    r,
                    format!(
                        "each row of the {what} must have {cols} entries; this one has {}",
                        r.elems.len()
                    ),
                ));
            }
            let es: Vec<&Expr> = r.elems.iter().collect();
            out_rows.push(quote!([#( #k::Real::<D>::from(#es) ),*]));
        }
        return Ok(quote!({ #(#init)* [#(#out_rows),*] }));
    }
    // Spanned at the user's matrix, so that a matrix of the wrong size is
    // reported there rather than at the whole `problem!` call.
    let span = syn::spanned::Spanned::span(tail);
    Ok(quote_spanned! {span=>
        #k::__private::IntoMatrix::<D, #rows, #cols>::into_matrix({ #(#init)* #tail })
    })
}

/// Generates everything for one problem file.
pub fn generate(k: &TokenStream, file: &ProblemFile) -> syn::Result<TokenStream> {
    if let Some(base) = &file.base {
        return variant(k, file, base);
    }
    let name = &file.name;
    let vis = &file.vis;
    let attrs = &file.attrs;
    let name_lit = lit(&name.to_string());
    let doc = lit(&doc_string(file));

    let Some(coords_sec) = &file.coords else {
        return Err(syn::Error::new(
            name.span(),
            format!("`{name}` declares no coordinates: add `coords {{ ... }}`"),
        ));
    };
    let coords = &coords_sec.body;
    if coords.is_empty() {
        return Err(syn::Error::new(
            coords_sec.keyword.span(),
            "declare at least one coordinate",
        ));
    }
    no_duplicates(coords, "coordinate")?;
    let controls: Vec<Ident> = file
        .controls
        .as_ref()
        .map(|c| c.body.clone())
        .unwrap_or_default();
    no_duplicates(&controls, "control")?;
    let param_names: Vec<Ident> = file
        .params
        .iter()
        .map(|p| p.name.clone())
        .chain(file.derived.iter().filter_map(|d| match d {
            DerivedStmt::Define { name, .. } => Some(name.clone()),
            DerivedStmt::Other(_) => None,
        }))
        .collect();
    no_duplicates(&param_names, "parameter")?;
    for p in &param_names {
        if matches!(p.to_string().as_str(), "q" | "qd" | "u") {
            return Err(syn::Error::new(
                p.span(),
                format!("`{p}` is reserved for the decision variables; rename the parameter"),
            ));
        }
    }
    let names = Names {
        coords: coords.iter().map(|c| c.to_string()).collect(),
        controls: controls.iter().map(|c| c.to_string()).collect(),
    };
    let n = coords.len();
    let m = controls.len();

    // Parameters may not mention decision variables.
    let none: [Root; 0] = [];
    for p in &file.params {
        scan(&p.default, &names, &none, &why_for("params"))?;
    }
    for d in &file.derived {
        match d {
            DerivedStmt::Define { value, .. } => {
                scan(value, &names, &none, &why_for("derived"))?;
            }
            DerivedStmt::Other(s) => {
                scan(s, &names, &none, &why_for("derived"))?;
            }
        }
    }

    // The decision variables are bound with the user's hygiene, so that the
    // user's `q.theta` resolves to them.
    let q_id = Ident::new("q", name.span());
    let qd_id = Ident::new("qd", name.span());
    let u_id = Ident::new("u", name.span());
    let coords_ty = format_ident!("{}Coords", name);
    let lag_kernel = format_ident!("__{}Lagrangian", name);
    let controls_ty = format_ident!("{}Controls", name);
    let coord_lits: Vec<LitStr> = names.coords.iter().map(|s| lit(s)).collect();
    let control_lits: Vec<LitStr> = names.controls.iter().map(|s| lit(s)).collect();
    let param_lits: Vec<LitStr> = file
        .params
        .iter()
        .map(|p| lit(&p.name.to_string()))
        .collect();
    let derived_names: Vec<Ident> = param_names[file.params.len()..].to_vec();
    let derived_lits: Vec<LitStr> = derived_names.iter().map(|d| lit(&d.to_string())).collect();
    let all_fields = &param_names;
    let unpack = quote! { let #name { #(#all_fields),* } = *self; };

    // ---- the Lagrangian ----
    let mass_form = file.mass_matrix.is_some();
    if file.lagrangian.is_some() && mass_form {
        return Err(syn::Error::new(
            file.mass_matrix
                .as_ref()
                .map(|s| s.keyword.span())
                .unwrap_or(name.span()),
            "give either `lagrangian { ... }` or `mass_matrix { ... }` (with `potential`), not both",
        ));
    }
    if file.potential.is_some() && !mass_form {
        return Err(syn::Error::new(
            file.potential
                .as_ref()
                .map(|s| s.keyword.span())
                .unwrap_or(name.span()),
            "`potential` goes with `mass_matrix`; with `lagrangian { ... }` write `T - V` directly",
        ));
    }
    let y_all: Vec<usize> = (0..2 * n).collect();
    let (y_all_len, y_all_list) = index_list(y_all);
    let lagrangian_items;
    let lagrangian_jet;
    if let Some(l) = &file.lagrangian {
        let uses = scan(
            &l.body,
            &names,
            &[Root::Q, Root::Qd],
            &why_for("lagrangian"),
        )?;
        let active = uses.q.iter().copied().chain(uses.qd.iter().map(|i| n + i));
        let (kk, list) = index_list(active);
        let stmts = &l.body.stmts;
        lagrangian_items = quote! {
            /// The Lagrangian `L(q, q̇)` as the problem file writes it.
            #[allow(unused_variables, clippy::all)]
            pub fn lagrangian<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>, #qd_id: &#coords_ty<#k::Real<D>>) -> #k::Real<D> {
                #unpack
                #k::Real::<D>::from({ #(#stmts)* })
            }
        };
        lagrangian_jet = quote! {
            fn lagrangian_jet(&self, y: &[f64], order: #k::jet::Order, w: ::core::option::Option<&[f64]>, out: &mut #k::jet::ScalarJet) {
                #k::lagrangian::general_jet::<#kk, _>(&#lag_kernel(self), y, &#list, order, w, out)
            }
            fn lagrangian_jet_reference(&self, y: &[f64], order: #k::jet::Order, w: ::core::option::Option<&[f64]>, out: &mut #k::jet::ScalarJet) {
                #k::lagrangian::general_jet::<#y_all_len, _>(&#lag_kernel(self), y, &#y_all_list, order, w, out)
            }
        };
    } else if let Some(mm) = &file.mass_matrix {
        let uses_m = scan(&mm.body, &names, &[Root::Q], &why_for("mass_matrix"))?;
        let (km, mlist) = index_list(uses_m.q.iter().copied());
        let nu = n * (n + 1) / 2;
        let mass_body = matrix_body(k, &mm.body, n, n, "mass matrix", mm.keyword.span())?;
        let (kv, vlist, pot_body, has_pot) = match &file.potential {
            Some(p) => {
                let uses_v = scan(&p.body, &names, &[Root::Q], &why_for("potential"))?;
                let (kv, vlist) = index_list(uses_v.q.iter().copied());
                let stmts = &p.body.stmts;
                (kv, vlist, quote!(#k::Real::<D>::from({ #(#stmts)* })), true)
            }
            None => (0, quote!([]), quote!(#k::Real::constant(0.0)), false),
        };
        let pot_arg = if has_pot {
            quote!(::core::option::Option::Some(&__Potential(self)))
        } else {
            quote!(::core::option::Option::None::<&__Potential>)
        };
        lagrangian_items = quote! {
            /// The mass matrix `M(q)` as the problem file writes it.
            #[allow(unused_variables, clippy::all)]
            pub fn mass_matrix<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>) -> [[#k::Real<D>; #n]; #n] {
                #unpack
                #mass_body
            }
            /// The potential `V(q)` (zero if the file declares none).
            #[allow(unused_variables, clippy::all)]
            pub fn potential<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>) -> #k::Real<D> {
                #unpack
                #pot_body
            }
            /// The Lagrangian `L = ½ q̇ᵀ M(q) q̇ − V(q)`.
            pub fn lagrangian<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>, #qd_id: &#coords_ty<#k::Real<D>>) -> #k::Real<D> {
                let mm = self.mass_matrix(#q_id);
                let v = #qd_id.to_array();
                let mut t = #k::Real::constant(0.0);
                for i in 0..#n {
                    for j in 0..#n {
                        t += v[i] * mm[i][j] * v[j];
                    }
                }
                0.5 * t - self.potential(#q_id)
            }
        };
        lagrangian_jet = quote! {
            fn lagrangian_jet(&self, y: &[f64], order: #k::jet::Order, w: ::core::option::Option<&[f64]>, out: &mut #k::jet::ScalarJet) {
                struct __Mass<'a>(&'a #name);
                impl #k::jet::VectorFn for __Mass<'_> {
                    fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>], out: &mut [#k::Real<D>]) {
                        let q = #coords_ty::from_slice(x);
                        // The upper triangle, row by row; ½ q̇ᵀ M q̇ sees the symmetric
                        // part of `M` alone, so a non-symmetric body is symmetrized
                        // (bit for bit a no-op on a symmetric one).
                        let mm = self.0.mass_matrix(&q);
                        let mut r = 0;
                        for i in 0..#n {
                            out[r] = mm[i][i];
                            r += 1;
                            for j in i + 1..#n {
                                out[r] = #k::Real(#k::Dual::symmetrized(mm[i][j].0, mm[j][i].0));
                                r += 1;
                            }
                        }
                    }
                }
                struct __Potential<'a>(&'a #name);
                impl #k::jet::ScalarFn for __Potential<'_> {
                    fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>]) -> #k::Real<D> {
                        self.0.potential(&#coords_ty::from_slice(x))
                    }
                }
                #k::lagrangian::mass_matrix_jet::<#km, #kv, #nu, _, _>(&__Mass(self), &#mlist, #pot_arg, &#vlist, y, order, w, out)
            }
            fn lagrangian_jet_reference(&self, y: &[f64], order: #k::jet::Order, w: ::core::option::Option<&[f64]>, out: &mut #k::jet::ScalarJet) {
                #k::lagrangian::general_jet::<#y_all_len, _>(&#lag_kernel(self), y, &#y_all_list, order, w, out)
            }
        };
    } else {
        return Err(syn::Error::new(
            name.span(),
            format!(
                "`{name}` has no Lagrangian: add `lagrangian {{ ... }}`, or `mass_matrix {{ ... }}` \
                 with an optional `potential {{ ... }}`"
            ),
        ));
    }

    // ---- forces ----
    let xa_all: Vec<usize> = (0..n + m).collect();
    let (xa_len, xa_list) = index_list(xa_all);
    let forces_reference = quote! {
        fn forces_jet_reference(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) {
            struct __FR<'a>(&'a #name);
            impl #k::jet::VectorFn for __FR<'_> {
                fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>], out: &mut [#k::Real<D>]) {
                    let q = #coords_ty::from_slice(&x[..#n]);
                    let u = #controls_ty::from_slice(&x[#n..]);
                    out.copy_from_slice(&self.0.forces(&q, &u).to_array());
                }
            }
            #k::jet::vector_jet::<#xa_len, _>(&__FR(self), x, &#xa_list, order, out)
        }
    };
    if let (Some(f), Some(b)) = (&file.forces, &file.input_matrix) {
        let _ = f;
        return Err(syn::Error::new(
            b.keyword.span(),
            "give either `forces { ... }` or `input_matrix { ... }`, not both",
        ));
    }
    let input_matrix_form = file.input_matrix.is_some();
    // `B(q)` flattened row-major, the kernel the input-matrix jets differentiate.
    let b_kernel = format_ident!("__{}InputMatrix", name);
    let input_matrix_kernel = if input_matrix_form {
        quote! {
            #[doc(hidden)]
            struct #b_kernel<'a>(&'a #name);
            impl #k::jet::VectorFn for #b_kernel<'_> {
                fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>], out: &mut [#k::Real<D>]) {
                    let b = self.0.input_matrix(&#coords_ty::from_slice(x));
                    for i in 0..#n {
                        for j in 0..#m {
                            out[i * #m + j] = b[i][j];
                        }
                    }
                }
            }
        }
    } else {
        TokenStream::new()
    };
    let (forces_fn, forces_jet) = if let Some(b) = &file.input_matrix {
        if m == 0 {
            return Err(syn::Error::new(
                b.keyword.span(),
                "an `input_matrix` needs controls: declare `controls { ... }`",
            ));
        }
        let uses = scan(&b.body, &names, &[Root::Q], &why_for("input_matrix"))?;
        let (kb, blist) = index_list(uses.q.iter().copied());
        let nm = n * m;
        let body = matrix_body(k, &b.body, n, m, "input matrix", b.keyword.span())?;
        (
            quote! {
                /// The input matrix `B(q)` as the problem file writes it: `Q = B(q) u`.
                #[allow(unused_variables, clippy::all)]
                pub fn input_matrix<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>) -> [[#k::Real<D>; #m]; #n] {
                    #unpack
                    #body
                }
                /// The generalized forces `Q(q, u) = B(q) u`.
                pub fn forces<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>, #u_id: &#controls_ty<#k::Real<D>>) -> #coords_ty<#k::Real<D>> {
                    let b = self.input_matrix(#q_id);
                    let u = #u_id.to_array();
                    let f: [#k::Real<D>; #n] = ::std::array::from_fn(|i| {
                        (0..#m).fold(#k::Real::constant(0.0), |s, j| s + b[i][j] * u[j])
                    });
                    #coords_ty::from_slice(&f)
                }
            },
            quote! {
                fn forces_jet(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) {
                    #k::forces::input_matrix_jet::<#kb, #nm, _>(&#b_kernel(self), &#blist, #n, x, order, out)
                }
                fn forces_jet_contracted(&self, x: &[f64], mu: &[f64], out: &mut #k::jet::VectorJet, hess: &mut [f64]) {
                    #k::forces::input_matrix_jet_contracted::<#kb, #nm, _>(&#b_kernel(self), &#blist, #n, x, mu, out, hess)
                }
                #forces_reference
            },
        )
    } else {
        match &file.forces {
            Some(f) => {
                let mut uses = Uses::default();
                for s in &f.body.stmts {
                    uses.merge(scan(s, &names, &[Root::Q, Root::U], &why_for("forces"))?);
                }
                let mut seen: Vec<Ident> = Vec::new();
                let mut assigns = TokenStream::new();
                for e in &f.body.entries {
                    let Some(i) = names.coords.iter().position(|c| e.coord == c) else {
                        if names.controls.iter().any(|c| e.coord == c) {
                            return Err(syn::Error::new(
                                e.coord.span(),
                                format!(
                                    "`{}` is a control, not a coordinate; forces are given per coordinate \
                                 ({}), e.g. `{}: u.{}`",
                                    e.coord,
                                    names.coords.join(", "),
                                    names.coords[0],
                                    e.coord
                                ),
                            ));
                        }
                        return Err(syn::Error::new(
                            e.coord.span(),
                            format!(
                                "`{}` is not a coordinate; forces are given per coordinate ({})",
                                e.coord,
                                names.coords.join(", ")
                            ),
                        ));
                    };
                    if seen.contains(&e.coord) {
                        return Err(syn::Error::new(
                            e.coord.span(),
                            format!("the force on `{}` is given twice", e.coord),
                        ));
                    }
                    seen.push(e.coord.clone());
                    uses.merge(scan(
                        &e.value,
                        &names,
                        &[Root::Q, Root::U],
                        &why_for("forces"),
                    )?);
                    let c = &coords[i];
                    let v = &e.value;
                    assigns.extend(quote! { __f.#c = #k::Real::<D>::from(#v); });
                }
                let _ = f.body.span;
                let stmts = &f.body.stmts;
                let active = uses.q.iter().copied().chain(uses.u.iter().map(|i| n + i));
                let (kk, list) = index_list(active);
                (
                    quote! {
                        /// The generalized forces `Q(q, u)` as the problem file writes them.
                        #[allow(unused_variables, unused_mut, clippy::all)]
                        pub fn forces<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>, #u_id: &#controls_ty<#k::Real<D>>) -> #coords_ty<#k::Real<D>> {
                            #unpack
                            #(#stmts)*
                            let mut __f = #coords_ty::<#k::Real<D>>::zero();
                            #assigns
                            __f
                        }
                    },
                    quote! {
                        fn forces_jet(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) {
                            struct __F<'a>(&'a #name);
                            impl #k::jet::VectorFn for __F<'_> {
                                fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>], out: &mut [#k::Real<D>]) {
                                    let q = #coords_ty::from_slice(&x[..#n]);
                                    let u = #controls_ty::from_slice(&x[#n..]);
                                    out.copy_from_slice(&self.0.forces(&q, &u).to_array());
                                }
                            }
                            #k::jet::vector_jet::<#kk, _>(&__F(self), x, &#list, order, out)
                        }
                        #forces_reference
                    },
                )
            }
            None => (
                quote! {
                    /// The generalized forces: none are declared.
                    pub fn forces<D: #k::Dual>(&self, _q: &#coords_ty<#k::Real<D>>, _u: &#controls_ty<#k::Real<D>>) -> #coords_ty<#k::Real<D>> {
                        #coords_ty::<#k::Real<D>>::zero()
                    }
                },
                quote! {
                    fn forces_jet(&self, _x: &[f64], _order: #k::jet::Order, out: &mut #k::jet::VectorJet) {
                        out.zero();
                    }
                },
            ),
        }
    };

    // ---- costs ----
    let scalar_section = |sec: &Option<crate::parse::Section<syn::Block>>,
                          fname: &str,
                          jet_name: &str,
                          second: Root,
                          doc: &str|
     -> syn::Result<(TokenStream, TokenStream)> {
        let fname = format_ident!("{}", fname);
        let jet_name = format_ident!("{}", jet_name);
        let (second_ty, second_name) = match second {
            Root::U => (quote!(#controls_ty), quote!(#u_id)),
            _ => (quote!(#coords_ty), quote!(#qd_id)),
        };
        let doc = lit(doc);
        match sec {
            Some(s) => {
                let sec_name = if second == Root::U {
                    "cost"
                } else {
                    "midpoint_cost"
                };
                let uses = scan(&s.body, &names, &[Root::Q, second], &why_for(sec_name))?;
                let second_set = if second == Root::U { &uses.u } else { &uses.qd };
                let active = uses
                    .q
                    .iter()
                    .copied()
                    .chain(second_set.iter().map(|i| n + i));
                let (kk, list) = index_list(active);
                let stmts = &s.body.stmts;
                Ok((
                    quote! {
                        #[doc = #doc]
                        #[allow(unused_variables, clippy::all)]
                        pub fn #fname<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>, #second_name: &#second_ty<#k::Real<D>>) -> #k::Real<D> {
                            #unpack
                            #k::Real::<D>::from({ #(#stmts)* })
                        }
                    },
                    quote! {
                        fn #jet_name(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::ScalarJet) {
                            struct __K<'a>(&'a #name);
                            impl #k::jet::ScalarFn for __K<'_> {
                                fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>]) -> #k::Real<D> {
                                    let q = #coords_ty::from_slice(&x[..#n]);
                                    let s = #second_ty::from_slice(&x[#n..]);
                                    self.0.#fname(&q, &s)
                                }
                            }
                            #k::jet::scalar_jet::<#kk, _>(&__K(self), x, &#list, order, out)
                        }
                    },
                ))
            }
            None => Ok((
                TokenStream::new(),
                quote! {
                    fn #jet_name(&self, _x: &[f64], _order: #k::jet::Order, out: &mut #k::jet::ScalarJet) {
                        out.clear();
                    }
                },
            )),
        }
    };
    let (cost_fn, cost_jet) = scalar_section(
        &file.cost,
        "cost",
        "node_cost_jet",
        Root::U,
        "The running cost `K(q, u)` at a node (integrated by the trapezoidal rule).",
    )?;
    let (mcost_fn, mcost_jet) = scalar_section(
        &file.midpoint_cost,
        "midpoint_cost",
        "midpoint_cost_jet",
        Root::Qd,
        "The running cost at an interval midpoint `K(q̄, q̇̄)` (integrated by the midpoint rule).",
    )?;

    // ---- constraints ----
    let node_why = why_for("constraints");
    let mut simple: Vec<SimpleBound> = Vec::new();
    let mut node_general: Vec<Normalized> = Vec::new();
    for c in &file.constraints {
        let norm = normalize(c, &names, &[Root::Q, Root::U], &node_why)?;
        let parsed: Option<Expr> = syn::parse2(norm.expr.clone()).ok();
        if let Some((root, var)) = parsed.as_ref().and_then(is_simple_var) {
            let list = if root == Root::U {
                &names.controls
            } else {
                &names.coords
            };
            if let Some(index) = list.iter().position(|c| *c == var) {
                simple.push(SimpleBound {
                    root,
                    index,
                    lo: norm.lo,
                    hi: norm.hi,
                });
                continue;
            }
        }
        node_general.push(norm);
    }
    let mid_why = why_for("midpoint_constraints");
    let mid_general: Vec<Normalized> = file
        .midpoint_constraints
        .iter()
        .map(|c| normalize(c, &names, &[Root::Q, Root::Qd], &mid_why))
        .collect::<syn::Result<_>>()?;

    let inf = quote!(f64::INFINITY);
    let ninf = quote!(f64::NEG_INFINITY);
    let bounds_of = |root: Root| -> TokenStream {
        let mut t = TokenStream::new();
        for b in simple.iter().filter(|b| b.root == root) {
            let i = b.index;
            let lo = bound_tokens(&b.lo, ninf.clone());
            let hi = bound_tokens(&b.hi, inf.clone());
            t.extend(
                quote! { b[#i] = b[#i].intersect(#k::system::Interval { lo: #lo, hi: #hi }); },
            );
        }
        t
    };
    let coord_bounds = bounds_of(Root::Q);
    let control_bounds = bounds_of(Root::U);

    let constraint_set = |list: &[Normalized],
                          fname: &str,
                          jet_name: &str,
                          bounds_name: &str,
                          second: Root|
     -> (TokenStream, TokenStream, Vec<LitStr>) {
        let fname = format_ident!("{}", fname);
        let jet_name = format_ident!("{}", jet_name);
        let bounds_name = format_ident!("{}", bounds_name);
        let (second_ty, second_name) = match second {
            Root::U => (quote!(#controls_ty), quote!(#u_id)),
            _ => (quote!(#coords_ty), quote!(#qd_id)),
        };
        let count = list.len();
        let exprs: Vec<&TokenStream> = list.iter().map(|c| &c.expr).collect();
        let los: Vec<TokenStream> = list
            .iter()
            .map(|c| bound_tokens(&c.lo, ninf.clone()))
            .collect();
        let his: Vec<TokenStream> = list
            .iter()
            .map(|c| bound_tokens(&c.hi, inf.clone()))
            .collect();
        let texts: Vec<LitStr> = list.iter().map(|c| lit(&c.text)).collect();
        let mut uses = Uses::default();
        for c in list {
            uses.q.extend(c.uses.q.iter().copied());
            uses.qd.extend(c.uses.qd.iter().copied());
            uses.u.extend(c.uses.u.iter().copied());
        }
        let second_set = if second == Root::U { &uses.u } else { &uses.qd };
        let active = uses
            .q
            .iter()
            .copied()
            .chain(second_set.iter().map(|i| n + i));
        let (kk, idx) = index_list(active);
        let items = quote! {
            #[allow(unused_variables, clippy::all)]
            fn #fname<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>, #second_name: &#second_ty<#k::Real<D>>) -> [#k::Real<D>; #count] {
                #unpack
                [#( #k::Real::<D>::from(#exprs) ),*]
            }
        };
        let jet = if count == 0 {
            quote! {
                fn #jet_name(&self, _x: &[f64], _order: #k::jet::Order, _out: &mut #k::jet::VectorJet) {}
                fn #bounds_name(&self) -> ::std::vec::Vec<#k::system::Interval> { ::std::vec::Vec::new() }
            }
        } else {
            quote! {
                fn #jet_name(&self, x: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) {
                    struct __C<'a>(&'a #name);
                    impl #k::jet::VectorFn for __C<'_> {
                        fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>], out: &mut [#k::Real<D>]) {
                            let q = #coords_ty::from_slice(&x[..#n]);
                            let s = #second_ty::from_slice(&x[#n..]);
                            out.copy_from_slice(&self.0.#fname(&q, &s));
                        }
                    }
                    #k::jet::vector_jet::<#kk, _>(&__C(self), x, &#idx, order, out)
                }
                #[allow(unused_variables, clippy::all)]
                fn #bounds_name(&self) -> ::std::vec::Vec<#k::system::Interval> {
                    #unpack
                    ::std::vec![#( #k::system::Interval { lo: #los, hi: #his } ),*]
                }
            }
        };
        (items, jet, texts)
    };
    let (node_c_fn, node_c_jet, node_texts) = constraint_set(
        &node_general,
        "__node_constraints",
        "node_constraints_jet",
        "node_constraint_bounds",
        Root::U,
    );
    let (mid_c_fn, mid_c_jet, mid_texts) = constraint_set(
        &mid_general,
        "__midpoint_constraints",
        "midpoint_constraints_jet",
        "midpoint_constraint_bounds",
        Root::Qd,
    );

    // ---- outputs ----
    let mut output_fns = TokenStream::new();
    let mut output_arms = TokenStream::new();
    let mut output_infos = Vec::new();
    let mut output_consts = TokenStream::new();
    let out_names: Vec<String> = file.outputs.iter().map(|o| o.name.to_string()).collect();
    no_duplicates(
        &file
            .outputs
            .iter()
            .map(|o| o.name.clone())
            .collect::<Vec<_>>(),
        "output",
    )?;
    for (idx, o) in file.outputs.iter().enumerate() {
        let uses = scan(&o.value, &names, &[Root::Q], &why_for("outputs"))?;
        let (kk, list) = index_list(uses.q.iter().copied());
        let (dim, body) = match &o.value {
            Expr::Array(a) => {
                let elems: Vec<&Expr> = a.elems.iter().collect();
                (elems.len(), quote!([#( #k::Real::<D>::from(#elems) ),*]))
            }
            Expr::Block(b) => match b.block.stmts.last() {
                Some(syn::Stmt::Expr(Expr::Array(a), None)) => {
                    let dim = a.elems.len();
                    let v = &o.value;
                    (dim, quote!(#v))
                }
                _ => {
                    let v = &o.value;
                    (1, quote!([#k::Real::<D>::from(#v)]))
                }
            },
            v => (1, quote!([#k::Real::<D>::from(#v)])),
        };
        let fname = format_ident!("output_{}", o.name);
        let kname = format_ident!("__OUTPUT_{}", o.name);
        let doc = lit(&format!("The output `{}` of the configuration.", o.name));
        let oname = lit(&o.name.to_string());
        output_fns.extend(quote! {
            #[doc = #doc]
            #[allow(unused_variables, clippy::all)]
            pub fn #fname<D: #k::Dual>(&self, #q_id: &#coords_ty<#k::Real<D>>) -> [#k::Real<D>; #dim] {
                #unpack
                #body
            }
        });
        output_consts.extend(quote! {
            #[doc(hidden)]
            #[allow(non_upper_case_globals)]
            pub const #kname: usize = #idx;
        });
        output_arms.extend(quote! {
            #idx => {
                struct __O<'a>(&'a #name);
                impl #k::jet::VectorFn for __O<'_> {
                    fn eval<D: #k::Dual>(&self, x: &[#k::Real<D>], out: &mut [#k::Real<D>]) {
                        out.copy_from_slice(&self.0.#fname(&#coords_ty::from_slice(x)));
                    }
                }
                #k::jet::vector_jet::<#kk, _>(&__O(self), q, &#list, order, out)
            }
        });
        output_infos.push(quote!(#k::system::OutputInfo { name: #oname, dim: #dim }));
    }
    let (conf, vel, time) = terminal_tokens(k, file, Some(&out_names), None)?;

    // ---- parameters ----
    let param_idents: Vec<&Ident> = file.params.iter().map(|p| &p.name).collect();
    let param_defaults: Vec<&Expr> = file.params.iter().map(|p| &p.default).collect();
    let param_indices: Vec<usize> = (0..file.params.len()).collect();
    let mut derived_body = TokenStream::new();
    for d in &file.derived {
        match d {
            DerivedStmt::Define { name, value } => derived_body.extend(quote! {
                #[allow(clippy::unnecessary_cast)]
                let #name: f64 = (#value) as f64;
            }),
            DerivedStmt::Other(s) => derived_body.extend(quote!(#s)),
        }
    }
    let has_cost = file.cost.is_some();
    let has_mcost = file.midpoint_cost.is_some();
    let no_controls_marker = if m == 0 {
        quote!(#[doc(hidden)] pub __marker: ::core::marker::PhantomData<T>,)
    } else {
        TokenStream::new()
    };
    let no_controls_init = if m == 0 {
        quote!(__marker: ::core::marker::PhantomData,)
    } else {
        TokenStream::new()
    };
    let coord_idx: Vec<usize> = (0..n).collect();
    let control_idx: Vec<usize> = (0..m).collect();
    let coords_doc = lit(&format!(
        "The generalized coordinates of [`{name}`], by name."
    ));
    let controls_doc = lit(&format!("The controls of [`{name}`], by name."));
    let general_lagrangian_kernel = quote! {
        #[doc(hidden)]
        struct #lag_kernel<'a>(&'a #name);
        impl #k::jet::ScalarFn for #lag_kernel<'_> {
            fn eval<D: #k::Dual>(&self, y: &[#k::Real<D>]) -> #k::Real<D> {
                let q = #coords_ty::from_slice(&y[..#n]);
                let qd = #coords_ty::from_slice(&y[#n..]);
                self.0.lagrangian(&q, &qd)
            }
        }
    };

    Ok(quote! {
        #(#attrs)*
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #vis struct #name {
            #( #[doc = "A parameter of the problem file."] pub #param_idents: f64, )*
            #( #[doc = "A parameter derived from the others."] pub #derived_names: f64, )*
        }

        #[doc = #coords_doc]
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #vis struct #coords_ty<T> {
            #( #[doc = "A generalized coordinate."] pub #coords: T, )*
        }

        impl<T: Copy> #coords_ty<T> {
            /// The coordinates' names, in order.
            pub const NAMES: &'static [&'static str] = &[#(#coord_lits),*];
            /// From a slice in declaration order.
            pub fn from_slice(x: &[T]) -> Self {
                Self { #( #coords: x[#coord_idx], )* }
            }
            /// To an array in declaration order.
            pub fn to_array(&self) -> [T; #n] {
                [#( self.#coords ),*]
            }
        }
        impl<D: #k::Dual> #coords_ty<#k::Real<D>> {
            /// All zero.
            pub fn zero() -> Self {
                Self { #( #coords: #k::Real::constant(0.0), )* }
            }
        }

        #[doc = #controls_doc]
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #vis struct #controls_ty<T> {
            #( #[doc = "A control."] pub #controls: T, )*
            #no_controls_marker
        }

        impl<T: Copy> #controls_ty<T> {
            /// The controls' names, in order.
            pub const NAMES: &'static [&'static str] = &[#(#control_lits),*];
            /// From a slice in declaration order.
            #[allow(unused_variables)]
            pub fn from_slice(x: &[T]) -> Self {
                Self { #( #controls: x[#control_idx], )* #no_controls_init }
            }
            /// To an array in declaration order.
            pub fn to_array(&self) -> [T; #m] {
                [#( self.#controls ),*]
            }
        }

        impl #name {
            /// What this problem file declares.
            pub const INFO: #k::system::SystemInfo = #k::system::SystemInfo {
                name: #name_lit,
                doc: #doc,
                coords: &[#(#coord_lits),*],
                controls: &[#(#control_lits),*],
                params: &[#(#param_lits),*],
                derived: &[#(#derived_lits),*],
                node_constraints: &[#(#node_texts),*],
                midpoint_constraints: &[#(#mid_texts),*],
                outputs: &[#(#output_infos),*],
                has_node_cost: #has_cost,
                has_midpoint_cost: #has_mcost,
                mass_matrix_form: #mass_form,
                input_matrix_form: #input_matrix_form,
                terminal: #conf,
                terminal_velocity: #vel,
                time: #time,
            };
            #output_consts

            #lagrangian_items
            #forces_fn
            #cost_fn
            #mcost_fn
            #node_c_fn
            #mid_c_fn
            #output_fns
        }

        #general_lagrangian_kernel
        #input_matrix_kernel

        impl #k::system::System for #name {
            fn info(&self) -> &'static #k::system::SystemInfo {
                static INFO: #k::system::SystemInfo = #name::INFO;
                &INFO
            }
            fn parameters(&self) -> ::std::vec::Vec<(&'static str, f64)> {
                ::std::vec![#( (stringify!(#all_fields), self.#all_fields) ),*]
            }
            #[allow(unused_variables, unused_mut, clippy::all)]
            fn coord_bounds(&self) -> ::std::vec::Vec<#k::system::Interval> {
                #unpack
                let mut b = ::std::vec![#k::system::Interval::FREE; #n];
                #coord_bounds
                b
            }
            #[allow(unused_variables, unused_mut, clippy::all)]
            fn control_bounds(&self) -> ::std::vec::Vec<#k::system::Interval> {
                #unpack
                let mut b = ::std::vec![#k::system::Interval::FREE; #m];
                #control_bounds
                b
            }
            #lagrangian_jet
            #forces_jet
            #cost_jet
            #mcost_jet
            #node_c_jet
            #mid_c_jet
            #[allow(unused_variables)]
            fn output_jet(&self, index: usize, q: &[f64], order: #k::jet::Order, out: &mut #k::jet::VectorJet) {
                match index {
                    #output_arms
                    _ => out.zero(),
                }
            }
        }

        impl #k::system::Problem for #name {
            #[allow(unused_variables, unused_mut, clippy::all)]
            fn with_params(overrides: &[#k::system::ParamOverride]) -> ::core::result::Result<Self, #k::system::ProblemError> {
                const NAMES: &[&str] = &[#(#param_lits),*];
                #k::system::check_overrides(#name_lit, NAMES, overrides)?;
                let __get = |i: usize| overrides.iter().rev().find(|(n, _)| n == NAMES[i]).map(|(_, v)| *v);
                #(
                    #[allow(clippy::unnecessary_cast)]
                    let #param_idents: f64 = match __get(#param_indices) {
                        ::core::option::Option::Some(v) => v,
                        ::core::option::Option::None => (#param_defaults) as f64,
                    };
                )*
                let __derived = (|| -> ::core::result::Result<_, ::std::boxed::Box<dyn ::std::error::Error + Send + Sync>> {
                    #derived_body
                    ::core::result::Result::Ok((#(#derived_names,)*))
                })();
                let (#(#derived_names,)*) = __derived.map_err(|e| #k::system::ProblemError::Derived {
                    problem: #name_lit,
                    message: e.to_string(),
                })?;
                #k::system::check_finite(#name_lit, &[#( (stringify!(#all_fields), #all_fields) ),*])?;
                ::core::result::Result::Ok(#name { #(#all_fields),* })
            }
        }
    })
}
