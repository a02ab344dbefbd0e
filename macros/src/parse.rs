//! The syntax of a problem file, parsed into [`ProblemFile`].
//!
//! ```text
//! file     := doc* vis? Name ( '=' Base )? '{' section* '}'
//! section  := params | derived | coords | controls | lagrangian | mass_matrix
//!           | potential | forces | cost | midpoint_cost | constraints
//!           | midpoint_constraints | outputs | terminal | time
//! ```
//!
//! Only syntax is checked here; names and the rules between sections are
//! checked in [`crate::check`].

use proc_macro2::{Span, TokenStream, TokenTree};
use syn::parse::{Parse, ParseStream};
use syn::{Attribute, Block, Expr, Ident, Path, Stmt, Token, Visibility, braced};

/// A parameter with its default: `m = 1.0`.
pub struct Param {
    pub name: Ident,
    pub default: Expr,
}

/// One statement of a `derived` block: a definition `name = expr;` or any Rust statement.
pub enum DerivedStmt {
    Define { name: Ident, value: Expr },
    Other(Stmt),
}

/// A `coordinate: expr` entry of `forces`.
pub struct ForceEntry {
    pub coord: Ident,
    pub value: Expr,
}

/// The `forces` section: statements, then `coord: expr` entries.
pub struct Forces {
    pub stmts: Vec<Stmt>,
    pub entries: Vec<ForceEntry>,
    pub span: Span,
}

/// A comparison operator in a constraint.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Cmp {
    Le,
    Ge,
    Eq,
}

/// One constraint: a chain `e0 op e1 (op e2)?`, with its source text.
pub struct Constraint {
    pub parts: Vec<Expr>,
    pub ops: Vec<Cmp>,
    pub text: String,
    /// All its tokens, so that errors can underline the whole constraint.
    pub tokens: TokenStream,
}

/// A named output `name: expr`.
pub struct Output {
    pub name: Ident,
    pub value: Expr,
}

/// `terminal { configuration = X, velocity = Y }`.
pub struct Terminal {
    pub configuration: Option<Ident>,
    pub velocity: Option<Ident>,
    pub span: Span,
}

/// A block section with the span of its keyword.
pub struct Section<T> {
    pub keyword: Ident,
    pub body: T,
}

/// A whole problem file.
pub struct ProblemFile {
    pub attrs: Vec<Attribute>,
    pub vis: Visibility,
    pub name: Ident,
    pub base: Option<Path>,
    pub params: Vec<Param>,
    pub derived: Vec<DerivedStmt>,
    pub coords: Option<Section<Vec<Ident>>>,
    pub controls: Option<Section<Vec<Ident>>>,
    pub lagrangian: Option<Section<Block>>,
    pub mass_matrix: Option<Section<Block>>,
    pub potential: Option<Section<Block>>,
    pub forces: Option<Section<Forces>>,
    pub input_matrix: Option<Section<Block>>,
    pub cost: Option<Section<Block>>,
    pub midpoint_cost: Option<Section<Block>>,
    pub constraints: Vec<Constraint>,
    pub midpoint_constraints: Vec<Constraint>,
    pub outputs: Vec<Output>,
    pub terminal: Option<Terminal>,
    pub time: Option<Ident>,
}

/// Everything the macro receives: the crate path, then one or more files.
pub struct Input {
    pub krate: TokenStream,
    pub files: Vec<ProblemFile>,
}

impl Parse for Input {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let content;
        syn::bracketed!(content in input);
        let krate: TokenStream = content.parse()?;
        let mut files = Vec::new();
        while !input.is_empty() {
            files.push(input.parse()?);
        }
        Ok(Input { krate, files })
    }
}

const SECTIONS: &str = "params, derived, coords, controls, lagrangian, mass_matrix, potential, \
forces, input_matrix, cost, midpoint_cost, constraints, midpoint_constraints, outputs, terminal, time";

fn set_once<T>(slot: &mut Option<T>, value: T, kw: &Ident) -> syn::Result<()> {
    if slot.is_some() {
        return Err(syn::Error::new(
            kw.span(),
            format!("the `{kw}` section appears twice"),
        ));
    }
    *slot = Some(value);
    Ok(())
}

impl Parse for ProblemFile {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        let name: Ident = input.parse()?;
        let base = if input.peek(Token![=]) {
            input.parse::<Token![=]>()?;
            Some(input.parse::<Path>()?)
        } else {
            None
        };
        let body;
        braced!(body in input);
        let mut file = ProblemFile {
            attrs,
            vis,
            name,
            base,
            params: Vec::new(),
            derived: Vec::new(),
            coords: None,
            controls: None,
            lagrangian: None,
            mass_matrix: None,
            potential: None,
            forces: None,
            input_matrix: None,
            cost: None,
            midpoint_cost: None,
            constraints: Vec::new(),
            midpoint_constraints: Vec::new(),
            outputs: Vec::new(),
            terminal: None,
            time: None,
        };
        let mut seen: Vec<String> = Vec::new();
        while !body.is_empty() {
            let kw: Ident = body.parse().map_err(|e| {
                syn::Error::new(
                    e.span(),
                    format!("expected a section name: one of {SECTIONS}"),
                )
            })?;
            let key = kw.to_string();
            let inner;
            braced!(inner in body);
            let repeatable = matches!(key.as_str(), "constraints" | "midpoint_constraints");
            if !repeatable && seen.contains(&key) {
                return Err(syn::Error::new(
                    kw.span(),
                    format!("the `{key}` section appears twice"),
                ));
            }
            seen.push(key.clone());
            let known = SECTIONS.split(", ").any(|s| s == key);
            if let Some(base) = &file.base
                && known
                && key != "terminal"
                && key != "time"
            {
                let base = quote::ToTokens::to_token_stream(base)
                    .to_string()
                    .replace(' ', "");
                return Err(syn::Error::new(
                    kw.span(),
                    format!(
                        "`{}` is a variant of `{base}`: it may only declare `terminal` and `time`, \
                         not `{key}`",
                        file.name
                    ),
                ));
            }
            match key.as_str() {
                "params" => file.params = parse_params(&inner)?,
                "derived" => file.derived = parse_derived(&inner)?,
                "coords" => set_once(
                    &mut file.coords,
                    Section {
                        keyword: kw.clone(),
                        body: parse_names(&inner)?,
                    },
                    &kw,
                )?,
                "controls" => set_once(
                    &mut file.controls,
                    Section {
                        keyword: kw.clone(),
                        body: parse_names(&inner)?,
                    },
                    &kw,
                )?,
                "lagrangian" => file.lagrangian = Some(block_section(kw, &inner)?),
                "mass_matrix" => file.mass_matrix = Some(block_section(kw, &inner)?),
                "potential" => file.potential = Some(block_section(kw, &inner)?),
                "input_matrix" => file.input_matrix = Some(block_section(kw, &inner)?),
                "cost" => file.cost = Some(block_section(kw, &inner)?),
                "midpoint_cost" => file.midpoint_cost = Some(block_section(kw, &inner)?),
                "forces" => {
                    let span = kw.span();
                    file.forces = Some(Section {
                        keyword: kw,
                        body: parse_forces(&inner, span)?,
                    })
                }
                "constraints" => file.constraints.extend(parse_constraints(&inner)?),
                "midpoint_constraints" => {
                    file.midpoint_constraints.extend(parse_constraints(&inner)?)
                }
                "outputs" => file.outputs = parse_outputs(&inner)?,
                "terminal" => file.terminal = Some(parse_terminal(&inner, kw.span())?),
                "time" => {
                    let mode: Ident = inner.parse()?;
                    if !inner.is_empty() {
                        return Err(inner.error("expected `time { fixed }` or `time { free }`"));
                    }
                    file.time = Some(mode);
                }
                _ => {
                    let hint = SECTIONS
                        .split(", ")
                        .find(|s| edit_distance(s, &key) <= 2)
                        .map(|s| format!("did you mean `{s}`? "))
                        .unwrap_or_default();
                    return Err(syn::Error::new(
                        kw.span(),
                        format!("unknown section `{key}`; {hint}sections are: {SECTIONS}"),
                    ));
                }
            }
        }
        Ok(file)
    }
}

/// Levenshtein distance, for suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

fn block_section(keyword: Ident, inner: ParseStream) -> syn::Result<Section<Block>> {
    let stmts = inner.call(Block::parse_within)?;
    Ok(Section {
        keyword,
        body: Block {
            brace_token: Default::default(),
            stmts,
        },
    })
}

fn parse_params(input: ParseStream) -> syn::Result<Vec<Param>> {
    let mut out = Vec::new();
    while !input.is_empty() {
        let name: Ident = input.parse()?;
        input.parse::<Token![=]>().map_err(|e| {
            syn::Error::new(e.span(), format!("expected `{name} = <default value>`"))
        })?;
        let default: Expr = input.parse()?;
        out.push(Param { name, default });
        if input.is_empty() {
            break;
        }
        if input.peek(Token![;]) {
            input.parse::<Token![;]>()?;
        } else {
            input.parse::<Token![,]>()?;
        }
    }
    Ok(out)
}

fn parse_names(input: ParseStream) -> syn::Result<Vec<Ident>> {
    let names = input.parse_terminated(Ident::parse, Token![,])?;
    Ok(names.into_iter().collect())
}

fn parse_derived(input: ParseStream) -> syn::Result<Vec<DerivedStmt>> {
    let stmts = input.call(Block::parse_within)?;
    let mut out = Vec::new();
    for stmt in stmts {
        if let Stmt::Expr(Expr::Assign(assign), Some(_)) = &stmt
            && let Expr::Path(p) = &*assign.left
            && let Some(name) = p.path.get_ident()
        {
            out.push(DerivedStmt::Define {
                name: name.clone(),
                value: (*assign.right).clone(),
            });
            continue;
        }
        out.push(DerivedStmt::Other(stmt));
    }
    Ok(out)
}

fn parse_forces(input: ParseStream, span: Span) -> syn::Result<Forces> {
    let mut stmts = Vec::new();
    let mut entries = Vec::new();
    while !input.is_empty() {
        if input.peek(Ident) && input.peek2(Token![:]) && !input.peek2(Token![::]) {
            let coord: Ident = input.parse()?;
            input.parse::<Token![:]>()?;
            let value: Expr = input.parse()?;
            entries.push(ForceEntry { coord, value });
            if !input.is_empty() {
                input.parse::<Token![,]>()?;
            }
        } else if !entries.is_empty() {
            return Err(
                input.error("expected `coordinate: expression` after the first force entry")
            );
        } else {
            let stmt: Stmt = input.parse()?;
            stmts.push(stmt);
        }
    }
    Ok(Forces {
        stmts,
        entries,
        span,
    })
}

/// Splits a token stream at top-level `<=`, `>=`, `==` and at `;` / `,` separators.
fn parse_constraints(input: ParseStream) -> syn::Result<Vec<Constraint>> {
    let tokens: Vec<TokenTree> = input.parse::<TokenStream>()?.into_iter().collect();
    let mut out = Vec::new();
    let mut items: Vec<Vec<TokenTree>> = vec![Vec::new()];
    for tt in tokens {
        match &tt {
            TokenTree::Punct(p) if p.as_char() == ';' || p.as_char() == ',' => {
                items.push(Vec::new());
            }
            _ => items.last_mut().expect("non-empty").push(tt),
        }
    }
    for item in items.into_iter().filter(|i| !i.is_empty()) {
        out.push(parse_constraint(item)?);
    }
    Ok(out)
}

fn parse_constraint(item: Vec<TokenTree>) -> syn::Result<Constraint> {
    let stream: TokenStream = item.iter().cloned().collect();
    let text = tidy(&stream.to_string());
    let mut parts: Vec<Vec<TokenTree>> = vec![Vec::new()];
    let mut ops = Vec::new();
    let mut i = 0;
    while i < item.len() {
        let two = match (&item[i], item.get(i + 1)) {
            (TokenTree::Punct(a), Some(TokenTree::Punct(b)))
                if b.as_char() == '=' && a.spacing() == proc_macro2::Spacing::Joint =>
            {
                match a.as_char() {
                    '<' => Some(Cmp::Le),
                    '>' => Some(Cmp::Ge),
                    '=' => Some(Cmp::Eq),
                    _ => None,
                }
            }
            _ => None,
        };
        if let Some(op) = two {
            ops.push(op);
            parts.push(Vec::new());
            i += 2;
            continue;
        }
        if let TokenTree::Punct(p) = &item[i]
            && (p.as_char() == '<' || p.as_char() == '>')
            && p.spacing() == proc_macro2::Spacing::Alone
            && !is_turbofish(&item, i)
        {
            return Err(syn::Error::new(
                p.span(),
                "strict comparisons are not constraints: use `<=` or `>=`",
            ));
        }
        parts.last_mut().expect("non-empty").push(item[i].clone());
        i += 1;
    }
    if ops.is_empty() {
        return Err(syn::Error::new_spanned(
            &stream,
            format!(
                "`{text}` is not a constraint: write a comparison such as \
                 `lo <= expr <= hi`, `expr >= lo` or `expr == value`"
            ),
        ));
    }
    if ops.len() > 2 {
        return Err(syn::Error::new_spanned(
            &stream,
            "a constraint has at most two comparisons: `lo <= expr <= hi`",
        ));
    }
    if ops.len() == 2 && (ops[0] != ops[1] || ops[0] == Cmp::Eq) {
        return Err(syn::Error::new_spanned(
            &stream,
            "a two-sided constraint reads `lo <= expr <= hi` or `hi >= expr >= lo`",
        ));
    }
    let mut exprs = Vec::new();
    for p in parts {
        if p.is_empty() {
            return Err(syn::Error::new_spanned(
                &stream,
                "a side of this comparison is empty",
            ));
        }
        let s: TokenStream = p.into_iter().collect();
        exprs.push(syn::parse2::<Expr>(s)?);
    }
    Ok(Constraint {
        parts: exprs,
        ops,
        text,
        tokens: stream,
    })
}

fn is_turbofish(item: &[TokenTree], i: usize) -> bool {
    i >= 1 && matches!(&item[i - 1], TokenTree::Punct(p) if p.as_char() == ':')
}

/// Makes `to_string()` output of tokens read like source (`u . tau` → `u.tau`).
pub fn tidy(s: &str) -> String {
    let s = s
        .replace(" . ", ".")
        .replace("( ", "(")
        .replace(" )", ")")
        .replace(" ,", ",");
    let ends_operand =
        |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || matches!(c, '_' | ')' | ']'));
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    for (i, &c) in chars.iter().enumerate() {
        if c == ' ' {
            // `f (x)` and `v [0]` are a call and an index; `a * (b)` keeps its space.
            if matches!(chars.get(i + 1), Some('(' | '[')) && ends_operand(out.chars().last()) {
                continue;
            }
            // `- x` is a negation unless it follows an operand (`a - x`).
            if let Some(before) = out.strip_suffix('-')
                && !ends_operand(before.trim_end().chars().last())
            {
                continue;
            }
        }
        out.push(c);
    }
    out
}

fn parse_outputs(input: ParseStream) -> syn::Result<Vec<Output>> {
    let mut out = Vec::new();
    while !input.is_empty() {
        let name: Ident = input.parse()?;
        input
            .parse::<Token![:]>()
            .map_err(|e| syn::Error::new(e.span(), format!("expected `{name}: <expression>`")))?;
        let value: Expr = input.parse()?;
        out.push(Output { name, value });
        if input.is_empty() {
            break;
        }
        if input.peek(Token![;]) {
            input.parse::<Token![;]>()?;
        } else {
            input.parse::<Token![,]>()?;
        }
    }
    Ok(out)
}

fn parse_terminal(input: ParseStream, span: Span) -> syn::Result<Terminal> {
    let mut t = Terminal {
        configuration: None,
        velocity: None,
        span,
    };
    while !input.is_empty() {
        let key: Ident = input.parse()?;
        input.parse::<Token![=]>()?;
        let value: Ident = input.parse()?;
        match key.to_string().as_str() {
            "configuration" => t.configuration = Some(value),
            "velocity" => t.velocity = Some(value),
            other => {
                return Err(syn::Error::new(
                    key.span(),
                    format!("unknown terminal key `{other}`: use `configuration` or `velocity`"),
                ));
            }
        }
        if !input.is_empty() {
            input.parse::<Token![,]>()?;
        }
    }
    Ok(t)
}
