//! Name analysis of a problem file: which coordinates, velocities and controls
//! each expression mentions, and the rules between sections.
//!
//! The analysis reads tokens, not the syntax tree, so names inside macro
//! calls (`vector![q.x, q.y]`) count too. `q.theta` is a use of coordinate
//! `theta`; a bare `q` (passed whole to a helper) uses every coordinate.
//! The set of names an expression uses is its *active set*: the engine
//! differentiates only with respect to those.

use std::collections::BTreeSet;

use proc_macro2::{Span, TokenStream, TokenTree};
use quote::ToTokens;

/// The three kinds of decision variable an expression can mention.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Root {
    Q,
    Qd,
    U,
}

impl Root {
    fn from_ident(s: &str) -> Option<Root> {
        match s {
            "q" => Some(Root::Q),
            "qd" => Some(Root::Qd),
            "u" => Some(Root::U),
            _ => None,
        }
    }
    fn word(self) -> &'static str {
        match self {
            Root::Q => "q",
            Root::Qd => "qd",
            Root::U => "u",
        }
    }
}

/// What one expression mentions.
#[derive(Default, Debug)]
pub struct Uses {
    pub q: BTreeSet<usize>,
    pub qd: BTreeSet<usize>,
    pub u: BTreeSet<usize>,
    first: [Option<Span>; 3],
}

impl Uses {
    /// Whether the expression mentions any decision variable.
    pub fn any(&self) -> bool {
        !(self.q.is_empty() && self.qd.is_empty() && self.u.is_empty())
    }
    fn set(&mut self, root: Root) -> &mut BTreeSet<usize> {
        match root {
            Root::Q => &mut self.q,
            Root::Qd => &mut self.qd,
            Root::U => &mut self.u,
        }
    }
    /// Merges another expression's uses into this one.
    pub fn merge(&mut self, other: Uses) {
        self.q.extend(other.q);
        self.qd.extend(other.qd);
        self.u.extend(other.u);
        for i in 0..3 {
            if self.first[i].is_none() {
                self.first[i] = other.first[i];
            }
        }
    }
}

/// The names declared by a file, for lookups.
pub struct Names {
    pub coords: Vec<String>,
    pub controls: Vec<String>,
}

impl Names {
    fn list(&self, root: Root) -> &[String] {
        match root {
            Root::Q | Root::Qd => &self.coords,
            Root::U => &self.controls,
        }
    }
}

/// Scans `tokens` for `q.name`, `qd.name`, `u.name` and bare `q`, `qd`, `u`.
///
/// `allowed` lists the roots this section may mention; `why` explains, for
/// each forbidden root, why it may not appear here.
pub fn scan(
    tokens: impl ToTokens,
    names: &Names,
    allowed: &[Root],
    why: &dyn Fn(Root) -> String,
) -> syn::Result<Uses> {
    let mut uses = Uses::default();
    scan_stream(tokens.into_token_stream(), names, allowed, why, &mut uses)?;
    Ok(uses)
}

fn scan_stream(
    ts: TokenStream,
    names: &Names,
    allowed: &[Root],
    why: &dyn Fn(Root) -> String,
    uses: &mut Uses,
) -> syn::Result<()> {
    let tokens: Vec<TokenTree> = ts.into_iter().collect();
    for (i, tt) in tokens.iter().enumerate() {
        match tt {
            TokenTree::Group(g) => scan_stream(g.stream(), names, allowed, why, uses)?,
            TokenTree::Ident(id) => {
                let Some(root) = Root::from_ident(&id.to_string()) else {
                    continue;
                };
                // `x.q` or `path::q` is not ours.
                if i > 0
                    && let TokenTree::Punct(p) = &tokens[i - 1]
                    && (p.as_char() == '.' || p.as_char() == ':')
                {
                    continue;
                }
                // `let q = ...` or `|q|` shadows: not ours either (rare; we do not track scopes).
                let field = match (tokens.get(i + 1), tokens.get(i + 2), tokens.get(i + 3)) {
                    (Some(TokenTree::Punct(dot)), Some(TokenTree::Ident(f)), next)
                        if dot.as_char() == '.' =>
                    {
                        let is_call = matches!(next, Some(TokenTree::Group(g)) if g.delimiter() == proc_macro2::Delimiter::Parenthesis);
                        if is_call { None } else { Some(f.clone()) }
                    }
                    _ => None,
                };
                if !allowed.contains(&root) {
                    // Underline `u.tau` whole, or the bare `u`.
                    let end = if field.is_some() { i + 3 } else { i + 1 };
                    let used: TokenStream = tokens[i..end].iter().cloned().collect();
                    return Err(syn::Error::new_spanned(used, why(root)));
                }
                if uses.first[root as usize].is_none() {
                    uses.first[root as usize] = Some(id.span());
                }
                let list = names.list(root);
                match field {
                    Some(f) => {
                        let name = f.to_string();
                        let Some(k) = list.iter().position(|c| *c == name) else {
                            let what = match root {
                                Root::U => "control",
                                Root::Q => "coordinate",
                                Root::Qd => "velocity",
                            };
                            let known = if list.is_empty() {
                                "none are declared".to_string()
                            } else {
                                list.join(", ")
                            };
                            return Err(syn::Error::new(
                                f.span(),
                                format!(
                                    "unknown {what} `{}.{name}`; the {what}s are: {known}",
                                    root.word()
                                ),
                            ));
                        };
                        uses.set(root).insert(k);
                    }
                    None => {
                        let all = 0..list.len();
                        uses.set(root).extend(all);
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Checks an identifier list for duplicates (e.g. two coordinates named `theta`).
pub fn no_duplicates(list: &[syn::Ident], what: &str) -> syn::Result<()> {
    for (i, a) in list.iter().enumerate() {
        if list[..i].iter().any(|b| b == a) {
            return Err(syn::Error::new(a.span(), format!("duplicate {what} `{a}`")));
        }
    }
    Ok(())
}
