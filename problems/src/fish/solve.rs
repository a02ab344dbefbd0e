//! Solving a fish instance: the right problem file for its variant, the
//! initial guesses, the default multistart, and the result record.
//!
//! The reference instance already has two local optima (spec §7): from the
//! straight line the solver lands on one about 3 % costlier than the best
//! known. The default therefore solves a small deterministic set of starts in
//! parallel — the straight line, the quadratic guess, and the straight line
//! with a half-sine bump `±a sin(πt/T)` on one coordinate (rolling either
//! way, yawing, pitching, heaving, surging), for the rugged kinds and for
//! fully actuated strikes on grids coarser than the paper's seeded random
//! perturbations of the straight line too — and keeps the best. For an
//! underactuated mode the fully actuated optimum, with the missing controls
//! set to zero, is one more start (a warm start that often lands on the
//! branch the fully actuated fish takes); for an underactuated time-free
//! strike the optimum of the same strike with the guess's duration fixed is
//! one more; for a head-only terminal, the best full-terminal optima over a
//! grid of final orientations.
//!
//! On fine grids the multistart runs by continuation in `N`
//! ([`Starts::Continuation`]): the starts are solved at [`COARSE_NODES`]
//! nodes, where a solve is cheap, and only the best few distinct coarse
//! optima are resampled to finer grids, twice as fine at a time, and refined
//! there up to the instance's nodes, each staying on its branch.

use std::f64::consts::PI;

use dmoc_core::Real;
use dmoc_core::basin_hopping::{self, Hopping, Round};
use dmoc_core::multistart::{self, NamedStart, StartRun};
use dmoc_core::ocp::{self, OcpError, OcpResult, StartPoint};
use dmoc_core::resolution::{self, PassedOver, ResolutionCheck};
use dmoc_core::rotation::euler_xyz;
use dmoc_core::sqp::{Settings, Start, Status};
use dmoc_core::system::{Problem, ProblemError, System};
use dmoc_core::transcription::{Dmoc, Guess, Layout, TranscriptionError};
use rayon::prelude::*;

use super::instance::{Actuation, FishInstance, Variant};
use super::units::FishUnits;
use super::{FishFixedVelocity, FishHeadOnly, FishStrike, FishTimeFree};

/// Index of the pitch `θ` among the coordinates.
const THETA: usize = 4;
/// Index of the yaw `ψ` among the coordinates.
const PSI: usize = 5;

/// A named start: its name, its shape, and an optional bump `(coordinate, amplitude)`.
pub type StartShape = (&'static str, Guess, Option<(usize, f64)>);

/// The named starts of the default multistart, in the order they are used.
///
/// The two `pitch-over` starts pitch the body half-way to the `±84°` bound
/// and back (a half-sine of 1.2 rad on the straight line). Near `θ = ±90°`
/// roll and yaw turn about nearly the same axis, so a strike that must both
/// roll and yaw far (a target behind, `|Δψ| ≳ 1.5`) is cheaper pitched over:
/// the best optimum of many such instances rests on or near the pitch bound,
/// and no other shaped start reaches it (BENCHMARKS.md, "Pitch-over starts").
pub const STARTS: [StartShape; 12] = [
    ("linear", Guess::Linear, None),
    ("quadratic", Guess::Quadratic, None),
    ("roll-", Guess::Linear, Some((3, -1.0))),
    ("roll+", Guess::Linear, Some((3, 1.0))),
    ("yaw+", Guess::Linear, Some((5, 1.0))),
    ("yaw-", Guess::Linear, Some((5, -1.0))),
    ("pitch-over-", Guess::Linear, Some((4, -1.2))),
    ("pitch-over+", Guess::Linear, Some((4, 1.2))),
    ("pitch-", Guess::Linear, Some((4, -0.5))),
    ("pitch+", Guess::Linear, Some((4, 0.5))),
    ("heave-", Guess::Linear, Some((2, -1.0))),
    ("surge", Guess::Linear, Some((0, 2.0))),
];

/// The default number of starts of `dmoc fish strike` (fully actuated): the
/// straight line, the quadratic guess, rolling, yawing and pitching over
/// (and the [`PITCH_OVER_TURNS`] when the strike turns far, see
/// [`adds_pitch_over_turns`]).
pub const DEFAULT_STARTS: usize = 8;

/// A pitch-over start that also rolls or yaws: its name and its two
/// half-sine bumps `(coordinate, amplitude)` on the straight line.
pub type TurnShape = (&'static str, [(usize, f64); 2]);

/// The pitch-over starts combined with a roll or a yaw of ±1 rad, which a
/// multistart adds when the strike turns its heading far (see
/// [`adds_pitch_over_turns`]). Pitched over, which way the body rolls or
/// yaws on the way decides the optimum: on 54 fully actuated strikes of
/// `robustness.py --spread wide` the eight found a cheaper optimum than the
/// eight shaped starts on 8 (by 0.9–24 %), all with `|ψ_F − ψ_I| ≥ 1.2`, and
/// on 18 `eua` ones a cheaper one than the default's on 6 (all with
/// `|ψ_F − ψ_I| ≥ 0.9`); on the paper's spread, whose strikes turn less,
/// they found nothing on 24 fully actuated and 33 `eua` strikes, at 3–6
/// times the time for the former (BENCHMARKS.md, "Pitch-over turns").
pub const PITCH_OVER_TURNS: [TurnShape; 8] = [
    ("pitch-over-, roll+", [(THETA, -1.2), (3, 1.0)]),
    ("pitch-over-, roll-", [(THETA, -1.2), (3, -1.0)]),
    ("pitch-over-, yaw+", [(THETA, -1.2), (PSI, 1.0)]),
    ("pitch-over-, yaw-", [(THETA, -1.2), (PSI, -1.0)]),
    ("pitch-over+, roll+", [(THETA, 1.2), (3, 1.0)]),
    ("pitch-over+, roll-", [(THETA, 1.2), (3, -1.0)]),
    ("pitch-over+, yaw+", [(THETA, 1.2), (PSI, 1.0)]),
    ("pitch-over+, yaw-", [(THETA, 1.2), (PSI, -1.0)]),
];

/// The change of heading `|ψ_F − ψ_I|` (rad) from which a multistart adds
/// the [`PITCH_OVER_TURNS`]: 1.5 % of the strikes of the paper's spread, most
/// of those of the wide one.
pub const TURN_YAW: f64 = 0.9;

/// Whether a multistart of `inst` adds the [`PITCH_OVER_TURNS`]: a full
/// terminal (fixed or free final velocity) turning the heading by
/// [`TURN_YAW`] or more, fully actuated (fixed or free duration) or without
/// a surge force at a fixed duration (`eua`; the rugged kinds, but for
/// head-only strikes, which have their own seeds).
pub fn adds_pitch_over_turns(inst: &FishInstance) -> bool {
    let s = &inst.spec;
    (inst.actuation.mask == Actuation::FULL.mask || surgeless(inst))
        && inst.variant != Variant::HeadOnly
        && s.end_q[PSI].is_some_and(|end| (end - s.start_q[PSI]).abs() >= TURN_YAW)
}

/// The [`random_start`]s a multistart of a fully actuated strike (not
/// head-only) on a grid coarser than [`COARSE_NODES`] adds, after its
/// numbered starts (see [`adds_coarse_random_starts`]).
///
/// Coarse grids have more optima (some of them artefacts of the grid), and
/// the eight shaped starts and their basin hopping miss some: on 24 fully
/// actuated strikes of `robustness.py --spread wide` (seeds 2205, 2206) the
/// default missed the best of 40 starts on 2, both on coarse grids (by
/// 0.5 % at N = 30, whose cheaper optimum rolls to −1.2 rad where every
/// shaped start's stays above −0.4, and by 1.1 % at N = 20); four random
/// starts found both, and changed no other of those 17 coarse strikes, for
/// 0.41 → 0.55 s of mean wall time. On the 43 strikes at N = 40 (the
/// paper's spread and the wide one) they found nothing cheaper, at
/// 0.33 → 0.50 s: there they are not added (BENCHMARKS.md, "Random starts
/// on coarse grids").
pub const COARSE_RANDOM_STARTS: usize = 4;

/// Whether a multistart of `k` starts of `inst` adds the
/// [`COARSE_RANDOM_STARTS`]: fully actuated, not head-only (which has random
/// starts of its own), fewer than [`COARSE_NODES`] nodes, and at least the
/// default's [`DEFAULT_STARTS`] (not the two-start seeds of underactuated
/// strikes).
pub fn adds_coarse_random_starts(inst: &FishInstance, k: usize) -> bool {
    inst.actuation.mask == Actuation::FULL.mask
        && inst.variant != Variant::HeadOnly
        && inst.spec.nodes < COARSE_NODES
        && k >= DEFAULT_STARTS
}

/// The default for an underactuated mode: every shaped start. Measured on
/// six random `eua` instances when there were ten shaped starts: with the
/// first six the best of all ten was missed twice (by 14 % and 5 %), both times found by a pitching
/// start, which converges in 12–25 iterations.
pub const UNDERACTUATED_STARTS: usize = STARTS.len();

/// The default for a head-only terminal (and, before
/// [`SURGELESS_STARTS`], for no surge force too): every shaped start and
/// five [`random_start`]s.
///
/// A fish without a surge force must turn its sway and heave forces
/// forward, and its cheapest strikes roll or yaw far from every shaped
/// guess: on 33 random `eua` instances the ten shaped starts of then (before
/// the pitch-over ones) missed the
/// best optimum known (of up to 40 starts) on 9, by up to 6.8 %, with the
/// five random starts on 3, by up to 1.9 %, for 0.31 → 0.47 s of wall time.
/// On 44 random head-only instances they found a cheaper optimum on 2 (by
/// 24 % and 8.7 %) for 1.2–1.4 × the time. On 14 random `rua` instances
/// (surge actuated) random starts found nothing cheaper, at twice the time;
/// on 8 time-free `eua` instances (in the multistart and in that of its
/// fixed-duration seed) optima 0.25 % and 0.5 % cheaper on 2 for 1.9 × the
/// time: neither gets them (BENCHMARKS.md, "Random starts").
pub const WIDE_STARTS: usize = STARTS.len() + 5;

/// The default without a surge force at a fixed duration (`eua`, or a mask
/// without `F1`): every shaped start and fifteen [`random_start`]s — the
/// rugged kind whose cheapest strikes only random starts reach.
///
/// With the five of [`WIDE_STARTS`] the default multistart (with its basin
/// hopping) ended above the cheapest optimum known (runs with 5, 10 and 15
/// random starts, and an earlier one of 41–61 starts) on 5 of the 18 `eua`
/// strikes of the wide spread, by up to
/// 15.4 % (1.94 % on average), and on 1 of the 8 of the paper spread, by
/// 44 %; with fifteen on 2 of 18 (0.83 % on average) and 0 of 8, for
/// 31.2 → 39.6 s and 5.0 → 8.7 s of wall time. Ten were not enough (4 of
/// 18). More starts can also move the hopping's centre to a branch whose
/// hops end costlier: one wide strike lost 8.3 % that way (BENCHMARKS.md,
/// "Fifteen random starts without a surge force").
pub const SURGELESS_STARTS: usize = STARTS.len() + 15;

/// Whether the strike has no surge force (`F1 = 0`: `eua`, or a mask without
/// `F1`) at a fixed duration.
fn surgeless(inst: &FishInstance) -> bool {
    !inst.actuation.mask[0] && inst.variant != Variant::TimeFree
}

/// The default number of starts for the instance: [`SURGELESS_STARTS`]
/// without a surge force at a fixed duration, [`WIDE_STARTS`] for a
/// head-only terminal, else [`UNDERACTUATED_STARTS`] underactuated and
/// [`DEFAULT_STARTS`] fully actuated.
pub fn default_starts(inst: &FishInstance) -> usize {
    let mask = inst.actuation.mask;
    if surgeless(inst) {
        SURGELESS_STARTS
    } else if inst.variant == Variant::HeadOnly {
        WIDE_STARTS
    } else if mask != Actuation::FULL.mask {
        UNDERACTUATED_STARTS
    } else {
        DEFAULT_STARTS
    }
}

/// The node count at which [`Starts::Continuation`] runs its multistart.
pub const COARSE_NODES: usize = 40;

pub use dmoc_core::continuation::{REFINE_ITERATIONS, REFINED_OPTIMA};

/// How to start.
#[derive(Clone, Debug, PartialEq)]
pub enum Starts {
    /// The first `k` of [`STARTS`] (beyond them, `k − 12` [`random_start`]s)
    /// and the seeded starts of the variant (for
    /// an underactuated mode the fully actuated optimum, for an underactuated
    /// time-free strike the fixed-duration optimum, for a head-only terminal
    /// the best full-terminal optima, for a fully actuated or surge-less
    /// strike that turns its heading far the [`PITCH_OVER_TURNS`]).
    Multistart(usize),
    /// [`Starts::Multistart`]`(k)` at [`COARSE_NODES`] nodes, then its best
    /// [`REFINED_OPTIMA`] distinct optima (see
    /// [`dmoc_core::continuation::to_refine`]) refined on grids twice as fine at a
    /// time up to the instance's nodes (continuation in `N`); the plain
    /// multistart for an instance of at most [`COARSE_NODES`] nodes.
    Continuation(usize),
    /// A single guess of the given shape.
    Single(Guess),
    /// A single start from a trajectory (resampled to the instance's nodes).
    Trajectory(TrajectoryGuess),
}

/// A trajectory to start from: node times, configurations and controls.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct TrajectoryGuess {
    /// Node times.
    pub t: Vec<f64>,
    /// Configurations (any number of nodes × 6).
    pub q: Vec<Vec<f64>>,
    /// Controls (same nodes × 6).
    pub u: Vec<Vec<f64>>,
}

impl TrajectoryGuess {
    /// The trajectory of a solve's result.
    pub fn of(r: &OcpResult) -> Self {
        TrajectoryGuess {
            t: r.t.clone(),
            q: r.q.clone(),
            u: r.u.clone(),
        }
    }
}

/// Why a fish solve could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FishError {
    /// The body or parameters are invalid.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The instance does not fit its problem file.
    #[error(transparent)]
    Transcription(#[from] TranscriptionError),
    /// The solve could not run.
    #[error(transparent)]
    Ocp(#[from] OcpError),
    /// A guess trajectory is unusable.
    #[error("guess trajectory: {0}")]
    Guess(String),
    /// No start ended optimal.
    #[error("no start reached an optimum: {0}")]
    NoOptimum(String),
    /// Boundary data no trajectory can meet ([`super::reachability`]).
    #[error("the strike is impossible: {0}")]
    Unreachable(String),
}

/// The result of a fish solve, as written to `result.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StrikeResult {
    /// The best result (status, objective, cost, trajectory, ...).
    #[serde(flatten)]
    pub best: OcpResult,
    /// The problem file's variant.
    pub variant: Variant,
    /// The actuation.
    pub actuation: Actuation,
    /// Every start.
    pub starts: Vec<StartRun>,
    /// The name of the start that gave the best result.
    pub best_start: String,
    /// How many starts reached it.
    pub reached_best: usize,
    /// Wall-clock seconds of the whole solve: every start, and the solves that seed starts.
    pub total_seconds: f64,
    /// The nose `b + R (l1, 0, 0)ᵀ` at the last node.
    pub final_nose: [f64; 3],
    /// Whether the pitch rests on its `±84°` bound somewhere (spec §6).
    pub pitch_bound_active: bool,
    /// Things a user should know (under-resolution, pitch bound).
    pub warnings: Vec<String>,
    /// The length and time units the solver worked in, when not centimetres
    /// and seconds ([`super::units`]); every figure above is in cm and s.
    pub solver_units: Option<FishUnits>,
    /// The rounds of basin hopping after the multistart, if any (on the
    /// coarse grid of a continuation, whose `starts` are its refinements,
    /// and on a grid whose refinements all ended and whose starts were solved).
    pub hop_rounds: Vec<Round>,
    /// How many of `starts` are hops (`hop-R.J`): its last ones.
    pub hops: usize,
    /// The resolution check of the best optimum ([`check_resolution`]), if it ran.
    pub resolution: Option<ResolutionCheck>,
    /// A cheaper optimum [`prefer_resolved`] passed over because it is
    /// under-resolved, and the cheapest resolved one is reported instead.
    pub passed_over: Option<PassedOver>,
    /// The next-cheapest distinct optima after the best, cheapest first (at
    /// most [`resolution::CANDIDATES`]), with their starts: the candidates of
    /// [`prefer_resolved`]. Not written to the result file.
    #[serde(skip)]
    pub alternatives: Vec<(String, OcpResult)>,
}

/// The problem file's system for the instance's variant.
pub fn build_system(inst: &FishInstance) -> Result<Box<dyn System>, ProblemError> {
    let p = inst.params();
    Ok(match inst.variant {
        Variant::Strike => Box::new(FishStrike::with_params(&p)?),
        Variant::FixedVelocity => Box::new(FishFixedVelocity::with_params(&p)?),
        Variant::HeadOnly => Box::new(FishHeadOnly::with_params(&p)?),
        Variant::TimeFree => Box::new(FishTimeFree::with_params(&p)?),
    })
}

/// The nose position `b + R(η) (l1, 0, 0)ᵀ` of configuration `q`.
pub fn nose(l1: f64, q: &[f64]) -> [f64; 3] {
    let r = euler_xyz(
        Real::<f64>::constant(q[3]),
        Real::constant(q[4]),
        Real::constant(q[5]),
    );
    [
        q[0] + l1 * r[(0, 0)].re(),
        q[1] + l1 * r[(1, 0)].re(),
        q[2] + l1 * r[(2, 0)].re(),
    ]
}

/// The end configuration guesses aim at: `q_F`, or for the head-only terminal
/// the start orientation placed so that the nose is at the target.
fn guess_end(inst: &FishInstance) -> Vec<f64> {
    let s = &inst.spec;
    if let Some((_, target)) = s.end_outputs.first() {
        let eta = [s.start_q[3], s.start_q[4], s.start_q[5]];
        body_at_nose(inst.body.semi_axes[0], target, &eta)
    } else {
        s.end_q.iter().map(|v| v.expect("full terminal")).collect()
    }
}

/// The configuration with orientation `η` whose nose is at `target`.
fn body_at_nose(l1: f64, target: &[f64], eta: &[f64; 3]) -> Vec<f64> {
    let mut q = vec![0.0, 0.0, 0.0, eta[0], eta[1], eta[2]];
    let n0 = nose(l1, &q);
    for i in 0..3 {
        q[i] = target[i] - n0[i];
    }
    q
}

/// The named start `k` of [`STARTS`] for the instance.
fn shaped_start(inst: &FishInstance, nlp: &Dmoc<'_>, k: usize) -> NamedStart {
    let (name, shape, bump) = STARTS[k];
    bumped_start(inst, nlp, name, shape, bump.as_slice())
}

/// The guess of `shape` with half-sine `bumps` `(coordinate, amplitude)`
/// added, clamped to the bounds.
fn bumped_start(
    inst: &FishInstance,
    nlp: &Dmoc<'_>,
    name: &str,
    shape: Guess,
    bumps: &[(usize, f64)],
) -> NamedStart {
    let end = guess_end(inst);
    let mut x = nlp.guess(shape, Some(&end));
    // Amplitudes in the spec's units: a heave of 1 is one length unit.
    let units = inst.spec.units.as_ref();
    for &(c, a) in bumps {
        nlp.add_sine(&mut x, c, 1, a * units.map_or(1.0, |u| u.coordinates[c]));
    }
    if !bumps.is_empty() {
        nlp.clamp(&mut x);
    }
    NamedStart {
        name: name.to_string(),
        start: StartPoint::Point(Start::cold(x)),
    }
}

/// Start `k` of a multistart: the shaped starts ([`STARTS`]) first, then
/// seeded random ones ([`random_start`]).
fn numbered_start(inst: &FishInstance, nlp: &Dmoc<'_>, k: usize) -> NamedStart {
    if k < STARTS.len() {
        shaped_start(inst, nlp, k)
    } else {
        random_start(inst, nlp, k - STARTS.len())
    }
}

/// The largest amplitudes of a random start's terms, per coordinate: the
/// half-sine `a sin(πt/T)` has `|a|` up to this, the full sine
/// `b sin(2πt/T)` up to half of it. Positions in units of the semi-axis
/// `l1`, angles in rad. The pitch gets half the roll's and yaw's, to keep
/// starts off the `±84°` bound: with `±1.5` rad, 11 % of 600 trial solves
/// ended `numerical_error`; with these, 1.5 % of 1170 (BENCHMARKS.md,
/// "Random starts").
pub const RANDOM_AMPLITUDES: [f64; 6] = [0.5, 0.5, 0.5, 1.5, 0.75, 1.5];

/// Random start `i` (from 0): [`multistart::random_start`] on the straight
/// line with [`RANDOM_AMPLITUDES`] (positions times `l1`) — the same start on
/// every run. Underactuated and head-only strikes have optima that no
/// shaped start reaches (BENCHMARKS.md, "Random starts"): asking for more
/// starts than there are shaped ones searches with these.
pub fn random_start(inst: &FishInstance, nlp: &Dmoc<'_>, i: usize) -> NamedStart {
    let base = nlp.guess(Guess::Linear, Some(&guess_end(inst)));
    let l1 = inst.body.semi_axes[0];
    let units = [l1, l1, l1, 1.0, 1.0, 1.0];
    multistart::random_start(nlp, &base, &RANDOM_AMPLITUDES, &units, i)
}

/// A start from a trajectory, linearly resampled in normalized time to the instance's nodes.
pub fn trajectory_start(
    inst: &FishInstance,
    nlp: &Dmoc<'_>,
    name: &str,
    guess: &TrajectoryGuess,
    keep_masked: bool,
) -> Result<NamedStart, FishError> {
    let k = guess.t.len();
    if k < 2 || guess.q.len() != k || guess.u.len() != k {
        return Err(FishError::Guess(format!(
            "needs at least 2 nodes with t, q and u of the same length (got {}, {}, {})",
            k,
            guess.q.len(),
            guess.u.len()
        )));
    }
    if guess.q.iter().chain(&guess.u).any(|r| r.len() != 6) {
        return Err(FishError::Guess(
            "every q and u row must have 6 entries".into(),
        ));
    }
    if guess
        .t
        .iter()
        .chain(guess.q.iter().flatten())
        .chain(guess.u.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return Err(FishError::Guess(
            "contains a value that is not finite".into(),
        ));
    }
    let (t0, t1) = (guess.t[0], guess.t[k - 1]);
    if t1 <= t0 || guess.t.windows(2).any(|w| w[1] <= w[0]) {
        return Err(FishError::Guess("node times must increase".into()));
    }
    let l = nlp.layout();
    let mut x = nlp.guess(Guess::Linear, Some(&guess_end(inst)));
    nlp.resample_into(&mut x, &guess.t, &guess.q, &guess.u);
    if !keep_masked {
        for node in 0..l.nodes {
            for (i, free) in inst.actuation.mask.iter().enumerate() {
                if !free {
                    x[l.u(node).start + i] = 0.0;
                }
            }
        }
    }
    nlp.clamp(&mut x);
    Ok(NamedStart {
        name: name.to_string(),
        start: StartPoint::Point(Start::cold(x)),
    })
}

/// Final orientations tried by [`terminal_orientation_starts`], as offsets
/// of roll and yaw from the start orientation.
const ROLL_OFFSETS: [f64; 3] = [0.0, PI, -PI];
const YAW_OFFSETS: [f64; 7] = [0.0, 0.8, -0.8, 1.6, -1.6, PI, -PI];
/// Iteration limit of the fixed-duration solves behind a time-free strike's
/// "fixed-duration optimum" start: on eight time-free `eua` instances their
/// starts converged in 8–52 iterations but for a tail of 91–471 (the 91 the
/// best of its instance); the limit cuts the tail's time.
const FIXED_DURATION_ITERATIONS: usize = 100;

/// How many of the best full-terminal optima seed the head-only solve.
const TERMINAL_SEEDS: usize = 5;
/// Iteration limit of the full-terminal solves behind the seeds. On 32
/// random head-only instances every seed that reached the best optimum came
/// from a full-terminal solve of at most 23 iterations but one (35, on an
/// instance where all fifteen starts reached it), while a fifth of the 704
/// full-terminal solves ran into the limit of 40 then and took half of the
/// seeding time. With 25: the same optima on 48 instances, their default
/// multistarts 46.9 s → 41.0 s in all (BENCHMARKS.md, "Bordered working-set
/// changes").
const PROXY_ITERATIONS: usize = 25;

/// The most nodes a full-terminal proxy of [`terminal_orientation_starts`] is
/// solved on: a seed needs the shape of a strike, not its last digits, and is
/// resampled to the instance's grid. At N = 40, on 30 nodes the default
/// head-only multistarts of 48 paper-spread instances took 52.9 s instead of
/// 57.8 s and reached the same optima (and the same on 18 wide-spread ones);
/// on 20 nodes 50.9 s, but one optimum was lost (2599.77 → 2602.09, its only
/// start a seed that the coarser proxies no longer ranked among the best).
const PROXY_NODES: usize = 30;

/// Starts for the head-only terminal (§4.1 of the paper): full-terminal
/// optima for a grid of final orientations, the best few of them.
///
/// With only the nose prescribed, the final orientation is free, and the
/// cost is a rugged function of it: the head-only problem has many local
/// optima, and from a guess whose final orientation is poor the SQP crawls
/// through a curved valley for hundreds of iterations. A full-terminal
/// strike (orientation `η_F` fixed, body placed so that the nose is on the
/// target) solves in a handful of iterations, and on the instance's grid its
/// optimum is feasible for the head-only problem, so a head-only solve started
/// there ends no costlier; here the proxies are solved on at most
/// [`PROXY_NODES`] nodes, and a resampled seed is a start close to feasible.
/// The grid (22 orientations): roll `φ_I + {0, ±π}` (the two
/// windings of turning over), yaw `ψ_I + {0, ±0.8, ±1.6, ±π}`, pitch `θ_I`
/// (kept 0.1 rad inside the pitch bound), and the orientation that points the
/// body from the start at the target. The seeds are the best optima of
/// distinct (roll, yaw) cells. On six random head-only instances the seeds
/// found a better optimum than the shaped starts once (849.38 against
/// 884.74) and matched it on four; a pitch grid `θ_I + {0, ±0.6}` (64
/// solves) found nothing more and tripled the seeding time.
fn terminal_orientation_starts(
    inst: &FishInstance,
    nlp: &Dmoc<'_>,
    settings: &Settings,
) -> Result<Vec<NamedStart>, FishError> {
    let s = &inst.spec;
    let Some((_, target)) = s.end_outputs.first() else {
        return Ok(Vec::new());
    };
    let l1 = inst.body.semi_axes[0];
    let eta0 = [s.start_q[3], s.start_q[4], s.start_q[5]];
    let limit = 84f64.to_radians() - 0.1;
    // (name, cell, orientation): seeds come from distinct cells.
    let mut orientations: Vec<(String, usize, [f64; 3])> = Vec::new();
    for (i, dphi) in ROLL_OFFSETS.iter().enumerate() {
        for (j, dpsi) in YAW_OFFSETS.iter().enumerate() {
            orientations.push((
                format!("terminal φ{dphi:+.1} ψ{dpsi:+.1}"),
                i * YAW_OFFSETS.len() + j,
                [eta0[0] + dphi, eta0[1].clamp(-limit, limit), eta0[2] + dpsi],
            ));
        }
    }
    let d: Vec<f64> = (0..3).map(|i| target[i] - s.start_q[i]).collect();
    orientations.push((
        "terminal aimed".to_string(),
        usize::MAX,
        [
            0.0,
            (-d[2].atan2(d[0].hypot(d[1]))).clamp(-limit, limit),
            d[1].atan2(d[0]),
        ],
    ));
    let t0 = std::time::Instant::now();
    let mut proxy = inst.clone();
    proxy.variant = Variant::Strike;
    proxy.spec.end_outputs.clear();
    proxy.spec.nodes = proxy.spec.nodes.min(PROXY_NODES);
    let proxy_sys = build_system(&proxy)?;
    // A full-terminal strike converges in 5–30 iterations where it is a good
    // seed at all; the rest (rolled or reversed orientations that fight the
    // start's momentum) are cut off rather than solved to the end.
    let proxy_settings = Settings {
        max_iterations: settings.max_iterations.min(PROXY_ITERATIONS),
        verbose: false,
        ..settings.clone()
    };
    let results: Vec<(String, usize, OcpResult)> = orientations
        .par_iter()
        .filter_map(|(name, group, eta)| {
            let mut spec = proxy.spec.clone();
            spec.end_q = body_at_nose(l1, target, eta)
                .into_iter()
                .map(Some)
                .collect();
            let r = ocp::solve(
                proxy_sys.as_ref(),
                &spec,
                &proxy_settings,
                &StartPoint::Guess(Guess::Linear),
            )
            .ok()?;
            (r.status == Status::Optimal).then(|| (name.clone(), *group, r))
        })
        .collect();
    log::info!(
        "{} full-terminal proxies at N = {}: {} optimal — {:.2} s",
        orientations.len(),
        proxy.spec.nodes,
        results.len(),
        t0.elapsed().as_secs_f64()
    );
    let mut ranked: Vec<&(String, usize, OcpResult)> = results.iter().collect();
    ranked.sort_by(|a, b| a.2.objective.total_cmp(&b.2.objective));
    let mut seeds: Vec<&(String, usize, OcpResult)> = Vec::new();
    for r in ranked {
        if seeds.len() < TERMINAL_SEEDS && seeds.iter().all(|k| k.1 != r.1) {
            seeds.push(r);
        }
    }
    seeds
        .into_iter()
        .map(|(name, _, r)| trajectory_start(inst, nlp, name, &TrajectoryGuess::of(r), true))
        .collect()
}

/// The largest perturbation of a basin hop, as a fraction of
/// [`RANDOM_AMPLITUDES`]: half-sine bumps of at most `0.1 l1` in position,
/// 0.3 rad in roll and yaw, 0.15 rad in pitch. Measured against the plain
/// multistart on 204 random instances (BENCHMARKS.md, "Basin hopping"):
/// with 0.2, 8 hops a round and
/// a patience of 2 rounds, cheaper optima on 20 (by up to 19 %) and never a
/// costlier one, for about 1.3–1.6 × the time; with 0.3 or 0.5 the wide
/// spread's optima were costlier on the whole and the hops slower.
pub const HOP_AMPLITUDE: f64 = 0.2;

/// Hops per round without a surge force and with a head-only terminal
/// (eight, [`Hopping::around`]'s default, otherwise).
///
/// Measured with `--hops 8` (the default before), 12 and 16 (BENCHMARKS.md,
/// "Sixteen hops a round for the rugged kinds"): on 20 `eua` strikes (the
/// wide spread's 18 and two new ones) 16 found cheaper optima on 6, by
/// 2.3–18.8 %, and a costlier one on 1, by 0.5 %, for 49.0 → 57.9 s of wall
/// time; on the paper spread's 8 `eua` strikes nothing changed (9.4 →
/// 10.6 s); on 66 head-only strikes cheaper optima on 2 (by 1.4 % and
/// 3.8 %), none costlier, for 76.4 → 99.0 s. Twelve left as many misses.
/// Time-free without a surge force, with the free step's objective scale
/// (BENCHMARKS.md, "The objective scale of a free step"): on 19 strikes
/// cheaper optima on 5 (by up to 4.9 %) and costlier on 2 (by up to 3.0 %)
/// than eight hops before that scale, in the same wall time.
pub const WIDE_HOPS: usize = 16;

/// The default basin hopping of a fish multistart ([`basin_hopping`]):
/// [`Hopping::around`] with [`HOP_AMPLITUDE`] times [`RANDOM_AMPLITUDES`],
/// [`WIDE_HOPS`] a round for the rugged kinds.
pub fn hopping(inst: &FishInstance) -> Hopping {
    let l1 = inst.body.semi_axes[0];
    let mut h = Hopping::around(
        RANDOM_AMPLITUDES
            .iter()
            .map(|a| HOP_AMPLITUDE * a)
            .collect(),
        vec![l1, l1, l1, 1.0, 1.0, 1.0],
    );
    // Without a surge force also at a free duration (the objective scale of
    // `FREE_STEP_OBJECTIVE_MAX_GRADIENT` saved the time it takes there).
    if !inst.actuation.mask[0] || inst.variant == Variant::HeadOnly {
        h.hops = WIDE_HOPS;
    }
    h
}

/// Solves a fish instance from the given starts; a multistart (also the
/// coarse one of a continuation) then hops around its best optimum with
/// [`hopping`].
pub fn solve(
    inst: &FishInstance,
    starts: &Starts,
    settings: &Settings,
) -> Result<StrikeResult, FishError> {
    solve_hopping(inst, starts, settings, Some(&hopping(inst)))
}

/// [`solve`] with the given basin hopping after a multistart (`None`: none).
pub fn solve_hopping(
    inst: &FishInstance,
    starts: &Starts,
    settings: &Settings,
    hopping: Option<&Hopping>,
) -> Result<StrikeResult, FishError> {
    let t0 = std::time::Instant::now();
    super::reachability::check(inst).map_err(FishError::Unreachable)?;
    if let Starts::Continuation(k) = starts {
        if inst.spec.nodes <= COARSE_NODES {
            return solve_hopping(inst, &Starts::Multistart(*k), settings, hopping);
        }
        return continuation(inst, *k, settings, hopping);
    }
    let sys = build_system(inst)?;
    let ms = solve_all(inst, sys.as_ref(), starts, settings)?;
    let (ms, rounds) = match (starts, hopping) {
        (Starts::Multistart(_), Some(h)) => {
            basin_hopping::improve(sys.as_ref(), &inst.spec, settings, ms, h)?
        }
        _ => (ms, Vec::new()),
    };
    let mut r = report(inst, ms, t0)?;
    r.hops = rounds.iter().map(|h| h.hops).sum();
    r.hop_rounds = rounds;
    Ok(r)
}

/// The named starts of `starts` on `inst` (those of the multistart for
/// [`Starts::Continuation`], whose refinements [`continuation`] makes).
fn named_starts(
    inst: &FishInstance,
    nlp: &Dmoc<'_>,
    starts: &Starts,
    settings: &Settings,
) -> Result<Vec<NamedStart>, FishError> {
    let mut named: Vec<NamedStart> = match starts {
        Starts::Single(g) => {
            let k = STARTS
                .iter()
                .position(|s| s.1 == *g && s.2.is_none())
                .expect("plain shapes are listed");
            vec![shaped_start(inst, nlp, k)]
        }
        Starts::Multistart(k) | Starts::Continuation(k) => (0..(*k).max(1))
            .map(|i| numbered_start(inst, nlp, i))
            .collect(),
        Starts::Trajectory(g) => vec![trajectory_start(inst, nlp, "file", g, false)?],
    };
    let multistart = matches!(starts, Starts::Multistart(_) | Starts::Continuation(_));
    if multistart && inst.actuation.mask != Actuation::FULL.mask {
        let full = inst.with_actuation(Actuation::FULL);
        // With the pitch-over turns when the strike turns far: without them
        // the seed took half the time on 36 wide-spread `rua` and `eua`
        // strikes, and two defaults ended costlier (by 3.4 % and 10.6 %).
        if let Ok(r) = solve_hopping(&full, &Starts::Multistart(2), settings, None) {
            named.push(trajectory_start(
                inst,
                nlp,
                "full-actuation optimum",
                &TrajectoryGuess::of(&r.best),
                false,
            )?);
        }
    }
    if multistart && inst.variant == Variant::HeadOnly {
        named.extend(terminal_orientation_starts(inst, nlp, settings)?);
    }
    if let Starts::Multistart(k) = starts
        && adds_coarse_random_starts(inst, *k)
    {
        // After the random starts the numbered ones already hold, if any.
        let first = k.saturating_sub(STARTS.len());
        named.extend((first..first + COARSE_RANDOM_STARTS).map(|i| random_start(inst, nlp, i)));
    }
    if multistart && adds_pitch_over_turns(inst) {
        named.extend(
            PITCH_OVER_TURNS
                .iter()
                .map(|(name, bumps)| bumped_start(inst, nlp, name, Guess::Linear, bumps)),
        );
    }
    // An underactuated time-free strike crawled along long valleys from the
    // shaped guesses (an `eua` one: nine of eleven starts at the iteration
    // limit) before the free step's objective scale; the strike of the
    // guess's fixed duration converges in a few dozen iterations, and
    // freeing the duration from its optimum finds a lower valley floor
    // (BENCHMARKS.md, "Time-free starts from the fixed-duration optimum").
    // With the scale the seed's optimum is still cheaper than every other
    // start's (before basin hopping) on 2 of 27 `eua` strikes, and as cheap
    // on 17. Fully actuated, every shaped start converges.
    if let (Starts::Multistart(k) | Starts::Continuation(k), Variant::TimeFree) =
        (starts, inst.variant)
        && inst.actuation.mask != Actuation::FULL.mask
        && let Ok(r) = solve_hopping(
            &inst.with_fixed_duration(),
            &Starts::Multistart(*k),
            &Settings {
                max_iterations: settings.max_iterations.min(FIXED_DURATION_ITERATIONS),
                verbose: false,
                ..settings.clone()
            },
            None,
        )
    {
        named.push(trajectory_start(
            inst,
            nlp,
            "fixed-duration optimum",
            &TrajectoryGuess::of(&r.best),
            false,
        )?);
    }
    Ok(named)
}

/// [`Starts::Continuation`] on an instance of more than [`COARSE_NODES`] nodes.
///
/// The multistart runs at [`COARSE_NODES`]; its best distinct optima are
/// refined on grids of twice as many nodes at a time up to the instance's
/// (40 → 80 → 160, ...), the best distinct optima of each grid carried to the
/// next, trajectory and multipliers: a refinement from a grid half as fine
/// starts close to its branch's optimum ([`dmoc_core::continuation`], with
/// the fish's own starts). Measured on the reference instance and random ones of every kind
/// at N = 80 and 160 (BENCHMARKS.md, "Continuation in N").
fn continuation(
    inst: &FishInstance,
    k: usize,
    settings: &Settings,
    hopping: Option<&Hopping>,
) -> Result<StrikeResult, FishError> {
    let t0 = std::time::Instant::now();
    let sys = build_system(inst)?;
    let c = dmoc_core::continuation::solve_with(
        sys.as_ref(),
        &inst.spec,
        settings,
        COARSE_NODES,
        |nlp| {
            let level = inst.with_nodes(nlp.layout().nodes);
            named_starts(&level, nlp, &Starts::Multistart(k), settings)
        },
        |fine, coarse_layout, name, r| refinement_start(inst, fine, coarse_layout, name, r),
        hopping,
    )?;
    let mut r = report(inst, c.last, t0)?;
    r.warnings.extend(c.warnings);
    r.hop_rounds = c.hop_rounds;
    Ok(r)
}

/// The start on the finer grid `fine` from `r`, an optimum of `inst` on
/// `coarse_layout`: its trajectory resampled and its multipliers carried.
///
/// The coarse multipliers come along: started with zero multipliers
/// (`H_qq = 0`) a head-only refinement to N = 320 failed at its first step,
/// and others took up to the iteration limit instead of 5–8 iterations
/// (BENCHMARKS.md, "Continuation in N").
fn refinement_start(
    inst: &FishInstance,
    fine: &Dmoc<'_>,
    coarse_layout: &Layout,
    name: &str,
    r: &OcpResult,
) -> Result<NamedStart, FishError> {
    let level = inst.with_nodes(fine.layout().nodes);
    let mut start = trajectory_start(&level, fine, name, &TrajectoryGuess::of(r), false)?;
    if let StartPoint::Point(p) = &mut start.start {
        p.lambda = fine.layout().carry_multipliers(coarse_layout, &r.lambda);
    }
    Ok(start)
}

/// Every start of `starts` solved, in parallel.
fn solve_all(
    inst: &FishInstance,
    sys: &dyn System,
    starts: &Starts,
    settings: &Settings,
) -> Result<multistart::Multistart, FishError> {
    let nlp = Dmoc::new(sys, inst.spec.clone())?;
    let named = named_starts(inst, &nlp, starts, settings)?;
    drop(nlp);
    Ok(multistart::solve(sys, &inst.spec, settings, &named)?)
}

/// The best result of a multistart, as a [`StrikeResult`].
fn report(
    inst: &FishInstance,
    ms: multistart::Multistart,
    t0: std::time::Instant,
) -> Result<StrikeResult, FishError> {
    let reached_best = ms.reached_best();
    let Some(best_idx) = ms.best else {
        // No optimum: report the start with the smallest constraint violation.
        let fallback = ms
            .results
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.as_ref().map(|r| (i, r)))
            .min_by(|a, b| {
                a.1.primal_infeasibility
                    .total_cmp(&b.1.primal_infeasibility)
            });
        return match fallback {
            Some((i, r)) => Ok(record(
                inst,
                r.clone(),
                ms.runs.clone(),
                &ms.runs[i].name,
                0,
                t0.elapsed().as_secs_f64(),
            )),
            None => Err(FishError::NoOptimum(
                ms.runs
                    .iter()
                    .map(|r| format!("{} {}", r.name, r.status))
                    .collect::<Vec<_>>()
                    .join(", "),
            )),
        };
    };
    let best = ms.results[best_idx].clone().expect("best is a result");
    let name = ms.runs[best_idx].name.clone();
    // The next-cheapest distinct optima after the best (which
    // `distinct_optima` lists first).
    let alternatives: Vec<(String, OcpResult)> = ms
        .distinct_optima(resolution::CANDIDATES + 1)
        .into_iter()
        .filter_map(|i| Some((ms.runs[i].name.clone(), ms.results[i].clone()?)))
        .filter(|(_, r)| !multistart::same_optimum(r.objective, best.objective))
        .take(resolution::CANDIDATES)
        .collect();
    let mut r = record(
        inst,
        best,
        ms.runs,
        &name,
        reached_best,
        t0.elapsed().as_secs_f64(),
    );
    r.alternatives = alternatives;
    Ok(r)
}

fn record(
    inst: &FishInstance,
    best: OcpResult,
    starts: Vec<StartRun>,
    best_start: &str,
    reached_best: usize,
    total_seconds: f64,
) -> StrikeResult {
    let pitch_bound_active = rests_on_pitch_bound(&best);
    let mut warnings = dmoc_core::ocp::resolution_warnings(&best);
    if pitch_bound_active {
        warnings.push(PITCH_BOUND_WARNING.to_string());
    }
    if best.status != Status::Optimal {
        warnings.push(format!(
            "no start reached an optimum; reporting the least infeasible ({})",
            best.status
        ));
    }
    let last = best.q.last().cloned().unwrap_or_default();
    StrikeResult {
        final_nose: nose(inst.body.semi_axes[0], &last),
        variant: inst.variant,
        actuation: inst.actuation,
        starts,
        best_start: best_start.to_string(),
        reached_best,
        total_seconds,
        pitch_bound_active,
        warnings,
        solver_units: inst.spec.units.as_ref().map(|u| FishUnits {
            length: u.coordinates[0],
            time: u.time,
        }),
        hop_rounds: Vec::new(),
        hops: 0,
        resolution: None,
        passed_over: None,
        alternatives: Vec::new(),
        best,
    }
}

const PITCH_BOUND_WARNING: &str = "the pitch rests on its |θ| ≤ 84° bound: an artefact of the Euler-angle model, not of the fish (spec §6)";

/// Whether the pitch of `r` rests on its `±84°` bound at some node.
fn rests_on_pitch_bound(r: &OcpResult) -> bool {
    let limit = 84f64.to_radians();
    r.q.iter().any(|q| q[THETA].abs() >= limit - 1e-7)
}

/// Checks the resolution of `r`'s optimum ([`dmoc_core::resolution`]): refined
/// on `2N − 1` nodes from its trajectory and multipliers, like a step of
/// the continuation in N. Records the check in `r.resolution` and, when the
/// optimum is not resolved, its warning in `r.warnings`; when it is, drops
/// the trajectory's signs of under-resolution from them
/// ([`ocp::resolution_warnings`], which the measurement supersedes). Does nothing to a
/// result that is not optimal or whose finer grid would exceed the node limit.
pub fn check_resolution(
    inst: &FishInstance,
    r: &mut StrikeResult,
    settings: &Settings,
) -> Result<(), FishError> {
    if r.best.status != Status::Optimal || resolution::fine_nodes(inst.spec.nodes).is_none() {
        return Ok(());
    }
    let sys = build_system(inst)?;
    let check = resolution::check(
        sys.as_ref(),
        &inst.spec,
        settings,
        &r.best,
        |fine, coarse_layout, name, best| refinement_start(inst, fine, coarse_layout, name, best),
    )?;
    match check.warning() {
        Some(w) => r.warnings.push(w),
        // The measurement supersedes the trajectory's signs.
        None => {
            let signs = ocp::resolution_warnings(&r.best);
            r.warnings.retain(|w| !signs.contains(w));
        }
    }
    r.resolution = Some(check);
    Ok(())
}

/// Reports the cheapest resolved optimum instead of a cheaper under-resolved
/// one: when [`check_resolution`] found `r`'s optimum under-resolved, checks
/// the next-cheapest distinct optima of the run ([`StrikeResult::alternatives`],
/// cheapest first) and makes the first resolved one `r`'s optimum, the one
/// passed over recorded in [`StrikeResult::passed_over`] with a warning.
/// Leaves `r` as it is (with a warning saying so) when none of them is
/// resolved, and does nothing when the optimum is resolved or was not checked.
///
/// The discrete problem's cheapest optimum is the under-resolved one; a
/// study of strikes wants optima that the finer grids keep (a head-only
/// strike's cheapest optimum at N = 40 swings roll and yaw by 2.2 rad in one
/// step, and moved by +6853 % at N = 79, while twelve starts reached a
/// resolved one 11 % costlier).
pub fn prefer_resolved(
    inst: &FishInstance,
    r: &mut StrikeResult,
    settings: &Settings,
) -> Result<(), FishError> {
    if r.resolution.as_ref().is_none_or(|c| c.resolved) {
        return Ok(());
    }
    let sys = build_system(inst)?;
    let candidates: Vec<&OcpResult> = r.alternatives.iter().map(|(_, a)| a).collect();
    let found = resolution::first_resolved(
        sys.as_ref(),
        &inst.spec,
        settings,
        &candidates,
        |fine, coarse_layout, name, best| refinement_start(inst, fine, coarse_layout, name, best),
    )?;
    if let Some((k, check)) = found {
        let (start, alternative) = r.alternatives.remove(k);
        let cheaper = std::mem::replace(&mut r.best, alternative);
        let passed = PassedOver {
            start: std::mem::replace(&mut r.best_start, start),
            objective: cheaper.objective,
            cost: cheaper.cost,
            resolution: r.resolution.replace(check).expect("checked above"),
        };
        let best = r.best.objective;
        for run in &mut r.starts {
            run.reached_best =
                run.status == Status::Optimal && multistart::same_optimum(run.objective, best);
        }
        r.reached_best = r.starts.iter().filter(|s| s.reached_best).count();
        let last = r.best.q.last().cloned().unwrap_or_default();
        r.final_nose = nose(inst.body.semi_axes[0], &last);
        r.pitch_bound_active = rests_on_pitch_bound(&r.best);
        // The passed-over optimum's own warnings go; the resolved one's
        // trajectory signs are superseded by its check.
        let mut own = ocp::resolution_warnings(&cheaper);
        own.push(PITCH_BOUND_WARNING.to_string());
        own.extend(passed.resolution.warning());
        r.warnings.retain(|w| !own.contains(w));
        r.warnings.insert(0, passed.warning(best));
        if r.pitch_bound_active {
            r.warnings.push(PITCH_BOUND_WARNING.to_string());
        }
        r.passed_over = Some(passed);
        return Ok(());
    }
    r.warnings
        .push(resolution::none_resolved_warning(r.alternatives.len()));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fish::instance::{REFERENCE_INSTANCE, parse};

    #[test]
    fn the_rugged_kinds_hop_sixteen_times_a_round_the_others_eight() {
        let full = parse(REFERENCE_INSTANCE, "reference").unwrap();
        let head_only = parse(
            &REFERENCE_INSTANCE.replace(
                "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]",
                "nose = [1.1, 1.8, 1.2]",
            ),
            "head-only",
        )
        .unwrap();
        let free = parse(
            &REFERENCE_INSTANCE.replace(
                "nodes = 40 ",
                "nodes = 40\nfree = true\ntime_weight = 1e5\nduration_bounds = [0.2, 1.5] ",
            ),
            "time-free",
        )
        .unwrap();
        assert_eq!(free.variant, Variant::TimeFree);
        let cases = [
            (&full, 8),
            (&full.with_actuation(Actuation::RUA), 8),
            (&full.with_actuation(Actuation::EUA), WIDE_HOPS),
            (&head_only, WIDE_HOPS),
            (&free, 8),
            (&free.with_actuation(Actuation::RUA), 8),
            (&free.with_actuation(Actuation::EUA), WIDE_HOPS),
        ];
        for (inst, hops) in cases {
            assert_eq!(
                hopping(inst).hops,
                hops,
                "{:?} {:?}",
                inst.variant,
                inst.actuation
            );
        }
    }
}
