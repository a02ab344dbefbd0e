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
    keep_freed_memory();
    std::process::exit(cli::run());
}

/// Asks glibc's `malloc` to keep freed memory for reuse instead of handing
/// it back to the kernel (trimming the heap, unmapping blocks above 128 KiB):
/// every solve allocates and frees its KKT buffers and symbolic analysis,
/// and on a virtual machine each page touched afresh costs microseconds.
/// 100 straight-line solves of the reference strike took about 157 page
/// faults each by default, 10 with this (BENCHMARKS.md, ninth session).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    use std::ffi::c_int;
    unsafe extern "C" {
        fn mallopt(param: c_int, value: c_int) -> c_int;
    }
    // glibc's <malloc.h>.
    const M_TRIM_THRESHOLD: c_int = -1;
    const M_MMAP_THRESHOLD: c_int = -3;
    // SAFETY: `mallopt` sets two allocator parameters; it is called before
    // any other thread exists. A refusal (return value 0) leaves glibc's
    // defaults, which are correct, only slower.
    unsafe {
        // 32 MiB, the largest threshold glibc accepts on 64-bit.
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
}

/// Other platforms keep their allocator's defaults.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}
