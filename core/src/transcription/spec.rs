//! The run-time data of a DMOC problem: horizon, boundary conditions and
//! fixed controls, validated against the problem file.

use super::Units;
use crate::system::{System, TerminalConfiguration, TerminalVelocity, TimeMode};

/// The most nodes a transcription takes: at `N = 10⁵` a twelve-variable
/// system already has over a million unknowns and a KKT factor of about a
/// gigabyte; a larger `N` (a typo, most likely) would fail in allocation.
pub const MAX_NODES: usize = 100_000;

/// A free horizon: `h` is an unknown with `T_min ≤ (N−1) h ≤ T_max`, and the
/// objective gains `w_T (N−1) h` (fish spec §5, time-free).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FreeTime {
    /// `T_min`.
    pub min_duration: f64,
    /// `T_max`.
    pub max_duration: f64,
    /// `w_T`.
    pub weight: f64,
}

/// Everything an instance gives the transcription.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Spec {
    /// The number of nodes `N` (at least 2, at most [`MAX_NODES`]).
    pub nodes: usize,
    /// The duration `t_F − t_I`; with a free horizon, the initial guess.
    pub duration: f64,
    /// The free horizon, if any.
    pub free_time: Option<FreeTime>,
    /// `q_I`.
    pub start_q: Vec<f64>,
    /// `q̇_I`.
    pub start_qdot: Vec<f64>,
    /// `q_F` per coordinate (`None`: free).
    pub end_q: Vec<Option<f64>>,
    /// `q̇_F` per coordinate (`None`: free); any `Some` adds (A15).
    pub end_qdot: Vec<Option<f64>>,
    /// Prescribed outputs at the end, by name.
    pub end_outputs: Vec<(String, Vec<f64>)>,
    /// Controls held at a value at every node (e.g. `F2 = T3 = 0` for `rua`).
    pub fixed_controls: Vec<Option<f64>>,
    /// The units the solver works in (`None`: the spec's own); results
    /// are in the spec's own units either way ([`Units`]).
    pub units: Option<Units>,
}

/// Why a spec does not describe a solvable transcription.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TranscriptionError {
    /// A vector of the wrong length.
    #[error("{problem}: `{what}` has {got} entries, the problem has {expected}")]
    WrongLength {
        /// The problem.
        problem: &'static str,
        /// Which vector.
        what: &'static str,
        /// Its expected length.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// A value that is not a finite number.
    #[error("{problem}: {what} is not a finite number ({value})")]
    NotFinite {
        /// The problem.
        problem: &'static str,
        /// Which value.
        what: String,
        /// The value.
        value: f64,
    },
    /// A value outside its allowed range.
    #[error("{problem}: {what}")]
    OutOfRange {
        /// The problem.
        problem: &'static str,
        /// What is wrong.
        what: String,
    },
    /// Data the problem file does not allow, or that contradict each other.
    #[error("{problem}: {what}")]
    Inconsistent {
        /// The problem.
        problem: &'static str,
        /// What is wrong.
        what: String,
    },
}

impl Spec {
    /// Checks the spec against the system and its problem file's declarations.
    pub fn validate(&self, sys: &dyn System) -> Result<(), TranscriptionError> {
        let info = sys.info();
        let problem = info.name;
        let (n, m) = (info.nq(), info.nu());
        let len = |what: &'static str, got: usize, expected: usize| {
            if got == expected {
                Ok(())
            } else {
                Err(TranscriptionError::WrongLength {
                    problem,
                    what,
                    expected,
                    got,
                })
            }
        };
        len("start q", self.start_q.len(), n)?;
        len("start qdot", self.start_qdot.len(), n)?;
        len("end q", self.end_q.len(), n)?;
        len("end qdot", self.end_qdot.len(), n)?;
        len("fixed controls", self.fixed_controls.len(), m)?;
        let finite = |what: String, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(TranscriptionError::NotFinite {
                    problem,
                    what,
                    value: v,
                })
            }
        };
        for (i, c) in info.coords.iter().enumerate() {
            finite(format!("start coordinate `{c}`"), self.start_q[i])?;
            finite(format!("start velocity `{c}`"), self.start_qdot[i])?;
            if let Some(v) = self.end_q[i] {
                finite(format!("end coordinate `{c}`"), v)?;
            }
            if let Some(v) = self.end_qdot[i] {
                finite(format!("end velocity `{c}`"), v)?;
            }
        }
        for (i, c) in info.controls.iter().enumerate() {
            if let Some(v) = self.fixed_controls[i] {
                finite(format!("fixed control `{c}`"), v)?;
            }
        }
        let range = |what: String| Err(TranscriptionError::OutOfRange { problem, what });
        if self.nodes < 2 {
            return range(format!(
                "the number of nodes must be at least 2, got {}",
                self.nodes
            ));
        }
        if self.nodes > MAX_NODES {
            return range(format!(
                "the number of nodes must be at most {MAX_NODES}, got {}",
                self.nodes
            ));
        }
        finite("the duration".into(), self.duration)?;
        if self.duration <= 0.0 {
            return range(format!(
                "the duration must be positive, got {}",
                self.duration
            ));
        }
        let inconsistent = |what: String| Err(TranscriptionError::Inconsistent { problem, what });
        if let Some(ft) = &self.free_time {
            finite("the minimum duration".into(), ft.min_duration)?;
            finite("the maximum duration".into(), ft.max_duration)?;
            finite("the time weight".into(), ft.weight)?;
            if !(ft.min_duration > 0.0 && ft.min_duration <= ft.max_duration) {
                return range(format!(
                    "the duration bounds must satisfy 0 < T_min ≤ T_max, got [{}, {}]",
                    ft.min_duration, ft.max_duration
                ));
            }
            if ft.weight < 0.0 {
                return range(format!(
                    "the time weight must not be negative, got {}",
                    ft.weight
                ));
            }
            if self.duration < ft.min_duration || self.duration > ft.max_duration {
                return range(format!(
                    "the initial duration {} lies outside the duration bounds [{}, {}]",
                    self.duration, ft.min_duration, ft.max_duration
                ));
            }
        }
        // The problem file's declarations.
        match info.time {
            TimeMode::Fixed if self.free_time.is_some() => {
                return inconsistent(format!(
                    "{problem} has a fixed duration; a free horizon needs a time-free problem file"
                ));
            }
            TimeMode::Free if self.free_time.is_none() => {
                return inconsistent(format!(
                    "{problem} is time-free: the instance must give the duration bounds and the time weight"
                ));
            }
            _ => {}
        }
        let any_end_q = self.end_q.iter().any(Option::is_some);
        let all_end_q = self.end_q.iter().all(Option::is_some);
        match info.terminal {
            TerminalConfiguration::Coordinates if !all_end_q || !self.end_outputs.is_empty() => {
                return inconsistent(format!(
                    "{problem} prescribes the whole final configuration: give every end coordinate and no end output"
                ));
            }
            TerminalConfiguration::Output(name)
                if any_end_q || self.end_outputs.len() != 1 || self.end_outputs[0].0 != name =>
            {
                return inconsistent(format!(
                    "{problem} prescribes only the output `{name}` at the end: give it and no end coordinate"
                ));
            }
            TerminalConfiguration::Free if any_end_q || !self.end_outputs.is_empty() => {
                return inconsistent(format!("{problem} has a free end: give no end condition"));
            }
            _ => {}
        }
        let any_end_v = self.end_qdot.iter().any(Option::is_some);
        let all_end_v = self.end_qdot.iter().all(Option::is_some);
        match info.terminal_velocity {
            TerminalVelocity::Free if any_end_v => {
                return inconsistent(format!(
                    "{problem} leaves the final velocity free; a prescribed final velocity needs the fixed-velocity problem file"
                ));
            }
            TerminalVelocity::Fixed if !all_end_v => {
                return inconsistent(format!(
                    "{problem} prescribes the final velocity: give every end velocity"
                ));
            }
            _ => {}
        }
        for (name, target) in &self.end_outputs {
            let Some(k) = info.output_index(name) else {
                let known: Vec<&str> = info.outputs.iter().map(|o| o.name).collect();
                return inconsistent(format!(
                    "{problem} has no output `{name}` (outputs: {})",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ));
            };
            if target.len() != info.outputs[k].dim {
                return inconsistent(format!(
                    "the end output `{name}` has {} entries, the output has {}",
                    target.len(),
                    info.outputs[k].dim
                ));
            }
            for v in target {
                finite(format!("end output `{name}`"), *v)?;
            }
        }
        if self
            .end_outputs
            .iter()
            .enumerate()
            .any(|(i, (a, _))| self.end_outputs[..i].iter().any(|(b, _)| a == b))
        {
            return inconsistent("an end output is prescribed twice".into());
        }
        if let Some(units) = &self.units {
            len("coordinate units", units.coordinates.len(), n)?;
            len("control units", units.controls.len(), m)?;
            if let Some((name, _)) = units
                .outputs
                .iter()
                .find(|(name, _)| info.output_index(name).is_none())
            {
                return inconsistent(format!("{problem} has no output `{name}` to give a unit"));
            }
            len(
                "node constraint units",
                units.node_constraints.len(),
                info.node_constraints.len(),
            )?;
            len(
                "midpoint constraint units",
                units.midpoint_constraints.len(),
                info.midpoint_constraints.len(),
            )?;
            for (what, u) in units.named() {
                if !(u.is_finite() && u > 0.0) {
                    return range(format!(
                        "the {what} unit must be positive and finite, got {u}"
                    ));
                }
            }
        }
        // Boundary values against the simple bounds.
        let qb = sys.coord_bounds();
        for (i, c) in info.coords.iter().enumerate() {
            let b = qb[i];
            if !b.contains(self.start_q[i], 0.0) {
                return inconsistent(format!(
                    "impossible boundary condition: start `{c}` = {} violates its bounds [{}, {}]",
                    self.start_q[i], b.lo, b.hi
                ));
            }
            if let Some(v) = self.end_q[i]
                && !b.contains(v, 0.0)
            {
                return inconsistent(format!(
                    "impossible boundary condition: end `{c}` = {v} violates its bounds [{}, {}]",
                    b.lo, b.hi
                ));
            }
        }
        let ub = sys.control_bounds();
        for (i, c) in info.controls.iter().enumerate() {
            if ub[i].lo > ub[i].hi {
                return inconsistent(format!(
                    "the bounds of control `{c}` are empty: [{}, {}]",
                    ub[i].lo, ub[i].hi
                ));
            }
            if let Some(v) = self.fixed_controls[i]
                && !ub[i].contains(v, 0.0)
            {
                return inconsistent(format!(
                    "control `{c}` is fixed at {v}, outside its bounds [{}, {}]",
                    ub[i].lo, ub[i].hi
                ));
            }
        }
        for (i, c) in info.coords.iter().enumerate() {
            if qb[i].lo > qb[i].hi {
                return inconsistent(format!(
                    "the bounds of coordinate `{c}` are empty: [{}, {}]",
                    qb[i].lo, qb[i].hi
                ));
            }
        }
        Ok(())
    }
}
