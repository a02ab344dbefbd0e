//! The problem files known to the command line, by name, with their default instances.

use dmoc_core::system::{ParamOverride, Problem, ProblemError, System, SystemInfo};

/// Builds a problem file's system from parameters.
type Builder = fn(&[ParamOverride]) -> Result<Box<dyn System>, ProblemError>;

/// A problem file as the command line sees it.
pub struct Entry {
    /// The name on the command line, e.g. `pendulum`.
    pub key: &'static str,
    /// What the file declares.
    pub info: &'static SystemInfo,
    /// The default instance (TOML) shipped with the file.
    pub default_instance: &'static str,
    build: Builder,
}

impl Entry {
    /// Builds the system with the given parameters.
    pub fn build(&self, params: &[ParamOverride]) -> Result<Box<dyn System>, ProblemError> {
        (self.build)(params)
    }
}

fn build<P: Problem>(params: &[ParamOverride]) -> Result<Box<dyn System>, ProblemError> {
    Ok(Box::new(P::with_params(params)?))
}

macro_rules! entry {
    ($key:literal, $ty:ty, $instance:literal) => {
        Entry {
            key: $key,
            info: &<$ty>::INFO,
            default_instance: include_str!($instance),
            build: build::<$ty>,
        }
    };
}

/// All problem files, in the order `dmoc list` shows them.
pub fn registry() -> &'static [Entry] {
    static ENTRIES: &[Entry] = &[
        entry!("pendulum", crate::Pendulum, "instances/pendulum.toml"),
        entry!(
            "double_pendulum",
            crate::DoublePendulum,
            "instances/double_pendulum.toml"
        ),
        entry!("cartpole", crate::CartPole, "instances/cartpole.toml"),
        entry!("rigid_body", crate::RigidBody, "instances/rigid_body.toml"),
    ];
    ENTRIES
}

/// The entry named `key`.
pub fn find(key: &str) -> Option<&'static Entry> {
    registry().iter().find(|e| e.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dmoc_core::fd_check::check_system;

    #[test]
    fn every_problem_file_has_exact_derivatives() {
        for e in registry() {
            let sys = e.build(&[]).expect("defaults build");
            let bad = check_system(sys.as_ref(), 5, 7, 1e-6);
            assert!(
                bad.is_empty(),
                "{}: {} mismatches, first: {}",
                e.key,
                bad.len(),
                bad[0]
            );
        }
    }
}
