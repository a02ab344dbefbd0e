//! `dmoc-macros`: the problem-file DSL.
//!
//! Users write `dmoc::problem! { ... }`; that declarative macro (in
//! `dmoc-core`) forwards here with the path of the core crate, so the
//! generated code names core items through `$crate` and works in any crate
//! that depends on `dmoc` alone. The grammar is documented on `dmoc::problem!`.
//!
//! - [`parse`]: the syntax of a problem file;
//! - [`check`]: which decision variables each expression mentions;
//! - [`codegen`]: the generated types and trait implementations.

use proc_macro::TokenStream;

mod check;
mod codegen;
mod parse;

/// Implementation of `dmoc::problem!`; call that macro instead.
#[doc(hidden)]
#[proc_macro]
pub fn problem_impl(input: TokenStream) -> TokenStream {
    let input = syn::parse_macro_input!(input as parse::Input);
    let mut out = proc_macro2::TokenStream::new();
    for file in &input.files {
        match codegen::generate(&input.krate, file) {
            Ok(ts) => out.extend(ts),
            Err(e) => out.extend(e.to_compile_error()),
        }
    }
    out.into()
}
