//! Monotonic basin hopping: a multistart's best optimum perturbed, the
//! perturbations solved, an improvement kept and perturbed again.
//!
//! A DMOC problem's optima come in families: the cheap strikes of a rugged
//! instance lie in neighbouring basins of the one a multistart found, which
//! a start on the straight line rarely reaches but a start a small smooth
//! bump away from that optimum often does — and such a start converges in a
//! few dozen iterations. This is monotonic basin hopping (Leary 2000; for
//! spacecraft trajectories Englander & Conway 2017): each round solves
//! [`Hopping::hops`] seeded perturbations of the best optimum so far
//! ([`multistart::random_start`] around it, with [`Hopping::amplitudes`]) in
//! parallel; a round whose best is cheaper (beyond [`SAME_OPTIMUM`]) moves
//! the centre there, and hopping stops after [`Hopping::patience`] rounds in
//! a row without that, or after [`Hopping::max_rounds`]. The result only
//! ever improves on the multistart's, and is the same on every run.
//!
//! What does not live here: the multistart itself and its starts (see
//! [`crate::multistart`]), and the amplitudes that suit a system (the
//! problem's own code, e.g. the fish's).

use crate::multistart::{self, Multistart, NamedStart, SAME_OPTIMUM};
use crate::ocp::OcpError;
use crate::sqp::Settings;
use crate::system::System;
use crate::transcription::{Dmoc, Spec};

/// Hop `j` of round `r` is [`multistart::random_start`] number
/// `HOP_SEED + r · hops + j`: seeds apart from a multistart's own random starts.
pub const HOP_SEED: usize = 1000;

/// How to hop; [`Hopping::around`] gives the defaults for a system's amplitudes.
#[derive(Clone, Debug, PartialEq)]
pub struct Hopping {
    /// Perturbed starts per round (default 8: one round is about a quarter
    /// of a multistart's cost, as hops converge fast).
    pub hops: usize,
    /// Rounds in a row without an improvement before hopping stops (default
    /// 2: on the fish, a second idle round still found cheaper optima).
    pub patience: usize,
    /// The most rounds (default 6).
    pub max_rounds: usize,
    /// The largest half-sine amplitude of a perturbation per coordinate, in
    /// units of [`Hopping::units`] (see [`multistart::random_start`]).
    pub amplitudes: Vec<f64>,
    /// The unit of every coordinate's amplitude.
    pub units: Vec<f64>,
}

impl Hopping {
    /// The default rounds around an optimum, with perturbations of at most
    /// `amplitudes[c] · units[c]` on coordinate `c`.
    pub fn around(amplitudes: Vec<f64>, units: Vec<f64>) -> Self {
        Hopping {
            hops: 8,
            patience: 2,
            max_rounds: 6,
            amplitudes,
            units,
        }
    }
}

/// One round of hopping, as reported.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Round {
    /// How many hops it solved.
    pub hops: usize,
    /// The best objective before the round.
    pub from: f64,
    /// The best objective of the round's hops (`None`: none was optimal).
    pub best: Option<f64>,
    /// Whether the round moved the centre.
    pub improved: bool,
}

/// `ms` improved by hopping around its best optimum: the hops' runs are
/// appended to its runs (named `hop-R.J`), its best moves to a cheaper hop,
/// and `reached_best` is recounted over every run. A multistart without an
/// optimum is returned unchanged.
pub fn improve(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    mut ms: Multistart,
    hopping: &Hopping,
) -> Result<(Multistart, Vec<Round>), OcpError> {
    let mut rounds = Vec::new();
    if hopping.hops == 0 || ms.best_result().is_none() {
        return Ok((ms, rounds));
    }
    let nlp = Dmoc::new(sys, spec.clone())?;
    let mut idle = 0;
    for r in 0..hopping.max_rounds {
        let Some(centre) = ms.best_result() else {
            break;
        };
        let from = centre.objective;
        let starts: Vec<NamedStart> = (0..hopping.hops)
            .map(|j| {
                let seed = HOP_SEED + r * hopping.hops + j;
                let mut s = multistart::random_start(
                    &nlp,
                    &centre.x,
                    &hopping.amplitudes,
                    &hopping.units,
                    seed,
                );
                s.name = format!("hop-{}.{}", r + 1, j + 1);
                s
            })
            .collect();
        let round = multistart::solve(sys, spec, settings, &starts)?;
        let best = round.best_result().map(|b| b.objective);
        let improved = best.is_some_and(|b| b < from - SAME_OPTIMUM * from.abs().max(1.0));
        ms.append(round, improved);
        rounds.push(Round {
            hops: hopping.hops,
            from,
            best,
            improved,
        });
        log::info!(
            "hop round {}: {} — {}",
            r + 1,
            best.map_or("none optimal".to_string(), |b| format!("best {b:.6}")),
            if improved {
                format!("cheaper than {from:.6}: the centre moves")
            } else {
                format!("nothing cheaper than {from:.6}")
            }
        );
        idle = if improved { 0 } else { idle + 1 };
        if idle >= hopping.patience {
            break;
        }
    }
    Ok((ms, rounds))
}
