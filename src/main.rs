//! The `dmoc` command-line program.
//!
//! ```text
//! dmoc list                                   the problem files
//! dmoc simulate PROBLEM [--steps N --dt H]    the variational integrator
//! dmoc solve PROBLEM [INSTANCE.toml] [...]    an optimal control problem
//! dmoc check PROBLEM                          exact derivatives against finite differences
//! dmoc fish ...                               the knifefish strike
//! ```
//!
//! Every subcommand lives in its own module under `cli/`; errors are
//! printed as one sentence naming the problem and the place, and the exit
//! code is 2 for bad input, 1 for a solve that did not end optimal.

mod cli;

fn main() {
    std::process::exit(cli::run());
}
