//! Fish instance files: the schema of the fish strike, mapped onto the
//! generic transcription data.
//!
//! ```toml
//! [body]
//! semi_axes = [4.105, 0.399, 0.851]   # cm
//! [time]
//! duration = 0.6333        # s; with free = true only the initial guess
//! nodes = 40               # N, the number of nodes
//! # free = true
//! # time_weight = 1.0e5    # w_T
//! # duration_bounds = [0.2, 1.5]
//! [start]
//! q = [0.0, 0.0, 0.0, 0.0, 0.15, 0.0]       # x y z phi theta psi
//! qdot = [9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0]
//! [end]
//! q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]       # or: nose = [x, y, z]  (head-only terminal)
//! # qdot = [...]                              # prescribes the final velocity via (A15)
//! [actuation]
//! mode = "full"            # full | rua | eua ; or mask = [true, false, true, true, true, false]
//! ```
//!
//! The variant follows from the data: `nose` selects the head-only file,
//! `qdot` at the end the fixed-velocity file, `free = true` the time-free
//! file. Every malformed value, unknown key, wrong length, NaN, non-positive
//! semi-axis or duration, and inconsistent combination is an error naming
//! the key. A free duration's initial guess outside `duration_bounds` moves
//! to the nearer bound, with a note ([`FishInstance::notes`]).

use toml::{Table, Value};

use dmoc_core::instance::{Fields, InstanceError, TimeSection, parse_time};
use dmoc_core::system::ParamOverride;
use dmoc_core::transcription::Spec;

use super::body::Body;
use super::units::FishUnits;

/// The reference instance of spec §7, embedded as `dmoc fish strike`'s default.
pub const REFERENCE_INSTANCE: &str = include_str!("reference.toml");

/// Which problem file an instance needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Full terminal configuration, free final velocity (§3.1).
    Strike,
    /// Full terminal configuration and prescribed final velocity (§3.3).
    FixedVelocity,
    /// Only the nose prescribed (§4.1), final velocity free or prescribed.
    HeadOnly,
    /// Unknown duration with a time penalty (§4.5).
    TimeFree,
}

/// The actuation of the six controls `(F1, F2, F3, T1, T2, T3)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Actuation {
    /// The mode's name: `full`, `rua`, `eua` or `mask`.
    pub name: &'static str,
    /// Which controls are free.
    pub mask: [bool; 6],
}

impl Actuation {
    /// All six controls (`full`).
    pub const FULL: Actuation = Actuation {
        name: "full",
        mask: [true; 6],
    };
    /// Redundantly underactuated: `F2 = T3 = 0` (§3.2).
    pub const RUA: Actuation = Actuation {
        name: "rua",
        mask: [true, false, true, true, true, false],
    };
    /// Essentially underactuated: `F1 = T1 = 0` (§3.2).
    pub const EUA: Actuation = Actuation {
        name: "eua",
        mask: [false, true, true, false, true, true],
    };

    /// The mode named `name`.
    pub fn from_name(name: &str) -> Option<Actuation> {
        match name {
            "full" => Some(Self::FULL),
            "rua" => Some(Self::RUA),
            "eua" => Some(Self::EUA),
            _ => None,
        }
    }

    /// The fixed controls of the transcription: masked controls held at 0.
    pub fn fixed_controls(&self) -> Vec<Option<f64>> {
        self.mask
            .iter()
            .map(|&free| if free { None } else { Some(0.0) })
            .collect()
    }
}

/// A parsed fish instance.
#[derive(Clone, Debug, PartialEq)]
pub struct FishInstance {
    /// The body.
    pub body: Body,
    /// The transcription data (fixed controls from the actuation).
    pub spec: Spec,
    /// The actuation.
    pub actuation: Actuation,
    /// The problem file it needs.
    pub variant: Variant,
    /// What reading changed, as warnings for the user (see
    /// [`TimeSection::note`](dmoc_core::instance::TimeSection::note)).
    pub notes: Vec<String>,
}

impl FishInstance {
    /// The parameter values that build the problem file's system.
    pub fn params(&self) -> Vec<ParamOverride> {
        let l = self.body.semi_axes;
        vec![
            ("l1".into(), l[0]),
            ("l2".into(), l[1]),
            ("l3".into(), l[2]),
        ]
    }

    /// The same instance with `nodes` nodes.
    pub fn with_nodes(&self, nodes: usize) -> Self {
        let mut i = self.clone();
        i.spec.nodes = nodes;
        i
    }

    /// A time-free instance with its duration fixed at the guess's (the
    /// full-terminal strike of the same data); other instances unchanged.
    pub fn with_fixed_duration(&self) -> Self {
        let mut i = self.clone();
        if i.variant == Variant::TimeFree {
            i.variant = Variant::Strike;
            i.spec.free_time = None;
        }
        i
    }

    /// The same instance with another actuation.
    pub fn with_actuation(&self, actuation: Actuation) -> Self {
        let mut i = self.clone();
        i.actuation = actuation;
        i.spec.fixed_controls = actuation.fixed_controls();
        i
    }
}

/// An error in a fish instance, naming the file and the key (the generic instance error).
pub type FishInstanceError = InstanceError;

/// A section that must be (or may be) there.
fn table<'t>(
    cx: &Fields,
    root: &'t Table,
    name: &str,
    required: bool,
) -> Result<Option<&'t Table>, InstanceError> {
    match root.get(name) {
        Some(Value::Table(t)) => Ok(Some(t)),
        Some(other) => cx.err(
            format!("[{name}]"),
            format!("expected a table, found {}", other.type_str()),
        ),
        None if required => cx.err(format!("[{name}]"), "required section is missing"),
        None => Ok(None),
    }
}

/// Parses a fish instance; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<FishInstance, FishInstanceError> {
    let cx = Fields { origin };
    let root: Table = match text.parse() {
        Ok(t) => t,
        Err(e) => return cx.err("TOML", e.to_string().trim().to_string()),
    };
    cx.only_sections(&root, &["body", "time", "start", "end", "actuation"])?;
    // [body]
    let body_t = table(&cx, &root, "body", true)?.expect("required");
    cx.only("body", body_t, &["semi_axes"])?;
    let l: [f64; 3] = match body_t.get("semi_axes") {
        Some(v) => cx.numbers("[body] semi_axes", v)?,
        None => return cx.err("[body] semi_axes", "required"),
    };
    let body = Body::from_semi_axes(l).or_else(|e| cx.err("[body] semi_axes", e.to_string()))?;
    // [time]
    let time = table(&cx, &root, "time", true)?.expect("required");
    let TimeSection {
        nodes,
        duration,
        free_time,
        note,
    } = parse_time(&cx, time, 3)?;
    let free = free_time.is_some();
    // [start]
    let start = table(&cx, &root, "start", true)?.expect("required");
    cx.only("start", start, &["q", "qdot"])?;
    let start_q: [f64; 6] = match start.get("q") {
        Some(v) => cx.numbers("[start] q", v)?,
        None => return cx.err("[start] q", "required"),
    };
    let start_qdot: [f64; 6] = match start.get("qdot") {
        Some(v) => cx.numbers("[start] qdot", v)?,
        None => return cx.err("[start] qdot", "required"),
    };
    // [end]
    let end = table(&cx, &root, "end", true)?.expect("required");
    cx.only("end", end, &["q", "nose", "qdot"])?;
    let end_q = end
        .get("q")
        .map(|v| cx.numbers::<6>("[end] q", v))
        .transpose()?;
    let nose = end
        .get("nose")
        .map(|v| cx.numbers::<3>("[end] nose", v))
        .transpose()?;
    let end_qdot = end
        .get("qdot")
        .map(|v| cx.numbers::<6>("[end] qdot", v))
        .transpose()?;
    let variant = match (end_q.is_some(), nose.is_some(), end_qdot.is_some(), free) {
        (true, true, _, _) => {
            return cx.err(
                "[end]",
                "give either q (full terminal) or nose (head-only), not both",
            );
        }
        (false, false, _, _) => {
            return cx.err(
                "[end]",
                "the end condition needs q (full terminal) or nose (head-only)",
            );
        }
        (_, true, _, true) => {
            return cx.err(
                "[time] free",
                "a free duration with the head-only terminal is not supported",
            );
        }
        (true, false, true, true) => {
            return cx.err(
                "[time] free",
                "a free duration with a prescribed final velocity is not supported",
            );
        }
        (true, false, false, true) => Variant::TimeFree,
        (true, false, true, false) => Variant::FixedVelocity,
        (true, false, false, false) => Variant::Strike,
        (false, true, _, false) => Variant::HeadOnly,
    };
    let pitch_limit = 84f64.to_radians();
    if start_q[4].abs() > pitch_limit {
        return cx.err(
            "[start] q[4]",
            format!(
                "the pitch θ = {} rad violates |θ| ≤ 84° ({pitch_limit:.6} rad)",
                start_q[4]
            ),
        );
    }
    if let Some(q) = end_q
        && q[4].abs() > pitch_limit
    {
        return cx.err(
            "[end] q[4]",
            format!(
                "the pitch θ = {} rad violates |θ| ≤ 84° ({pitch_limit:.6} rad)",
                q[4]
            ),
        );
    }
    // [actuation]
    let actuation = match table(&cx, &root, "actuation", false)? {
        None => Actuation::FULL,
        Some(t) => {
            cx.only("actuation", t, &["mode", "mask"])?;
            match (t.get("mode"), t.get("mask")) {
                (Some(_), Some(_)) => {
                    return cx.err("[actuation]", "give either mode or mask, not both");
                }
                (Some(Value::String(s)), None) => match Actuation::from_name(s) {
                    Some(a) => a,
                    None => {
                        return cx.err(
                            "[actuation] mode",
                            format!("unknown mode \"{s}\"; modes are full, rua, eua"),
                        );
                    }
                },
                (Some(other), None) => {
                    return cx.err(
                        "[actuation] mode",
                        format!("expected a string, found {}", other.type_str()),
                    );
                }
                (None, Some(Value::Array(a))) => {
                    if a.len() != 6 {
                        return cx.err(
                            "[actuation] mask",
                            format!("expected 6 booleans (F1 F2 F3 T1 T2 T3), found {}", a.len()),
                        );
                    }
                    let mut mask = [false; 6];
                    for (i, v) in a.iter().enumerate() {
                        match v {
                            Value::Boolean(b) => mask[i] = *b,
                            other => {
                                return cx.err(
                                    format!("[actuation] mask[{i}]"),
                                    format!("expected true or false, found {}", other.type_str()),
                                );
                            }
                        }
                    }
                    if !mask.iter().any(|b| *b) {
                        return cx.err("[actuation] mask", "at least one control must be free");
                    }
                    Actuation { name: "mask", mask }
                }
                (None, Some(other)) => {
                    return cx.err(
                        "[actuation] mask",
                        format!(
                            "expected an array of 6 booleans, found {}",
                            other.type_str()
                        ),
                    );
                }
                (None, None) => Actuation::FULL,
            }
        }
    };
    let spec = Spec {
        nodes,
        duration,
        free_time,
        start_q: start_q.to_vec(),
        start_qdot: start_qdot.to_vec(),
        end_q: match end_q {
            Some(q) => q.iter().map(|v| Some(*v)).collect(),
            None => vec![None; 6],
        },
        end_qdot: match end_qdot {
            Some(v) => v.iter().map(|x| Some(*x)).collect(),
            None => vec![None; 6],
        },
        end_outputs: match nose {
            Some(s) => vec![("nose".to_string(), s.to_vec())],
            None => Vec::new(),
        },
        fixed_controls: actuation.fixed_controls(),
        units: FishUnits::of(&body, duration).spec_units(),
    };
    Ok(FishInstance {
        body,
        spec,
        actuation,
        variant,
        notes: note.into_iter().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_instance_is_spec_section_7() {
        let i = parse(REFERENCE_INSTANCE, "reference").unwrap();
        assert_eq!(i.body.semi_axes, [4.105, 0.399, 0.851]);
        assert_eq!(i.spec.nodes, 40);
        assert_eq!(i.spec.duration, 0.6333);
        assert_eq!(i.spec.start_q, vec![0.0, 0.0, 0.0, 0.0, 0.15, 0.0]);
        assert_eq!(i.spec.start_qdot[0], 9.887710779360422);
        assert_eq!(i.spec.start_qdot[2], -1.494381324735992);
        // cruising at 10 cm/s along the body axis pitched by 0.15 rad
        let speed = (i.spec.start_qdot[0].powi(2) + i.spec.start_qdot[2].powi(2)).sqrt();
        assert!((speed - 10.0).abs() < 1e-12);
        assert_eq!(
            i.spec.end_q,
            [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1].map(Some).to_vec()
        );
        assert_eq!(i.variant, Variant::Strike);
        assert_eq!(i.actuation, Actuation::FULL);
    }

    fn with(replace: &str, by: &str) -> String {
        assert!(REFERENCE_INSTANCE.contains(replace), "{replace}");
        REFERENCE_INSTANCE.replace(replace, by)
    }

    #[test]
    fn every_mistake_names_its_key() {
        let q_end = "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]";
        let cases = [
            (
                with(
                    "semi_axes = [4.105, 0.399, 0.851]",
                    "semi_axes = [4.105, -0.399, 0.851]",
                ),
                "[body] semi_axes: semi-axis l2",
            ),
            (
                with(
                    "semi_axes = [4.105, 0.399, 0.851]",
                    "semi_axes = [4.105, 0.399]",
                ),
                "expected 3 numbers",
            ),
            (
                with("nodes = 40", "nodes = 2"),
                "[time] nodes: must be at least 3",
            ),
            (with("nodes = 40", "nodes = 40.5"), "expected an integer"),
            (
                with("nodes = 40", "nodes = 100000000000"),
                "[time] nodes: must be at most 100000",
            ),
            (
                with("duration = 0.6333", "duration = -1.0"),
                "[time] duration: must be positive",
            ),
            (with("duration = 0.6333", "duration = nan"), "finite"),
            (
                with("nodes = 40", "nodes = 40\nfree = true"),
                "[time] time_weight: required",
            ),
            (
                with("nodes = 40", "nodes = 40\nfree = true\ntime_weight = 1.0"),
                "duration_bounds: required",
            ),
            (
                with("nodes = 40", "nodes = 40\ntime_weight = 1.0"),
                "only meaningful with free = true",
            ),
            (
                with(q_end, "q = [-3.0, 1.5, 1.0, 0.6, 0.0]"),
                "[end] q: expected 6 numbers",
            ),
            (
                with(q_end, "nose = [1.0, 2.0, 3.0]\nq = [0, 0, 0, 0, 0, 0]"),
                "not both",
            ),
            (
                with(q_end, "qdot_final = [0, 0, 0, 0, 0, 0]"),
                "[end] qdot_final: unknown key",
            ),
            (
                with(q_end, "q = [-3.0, 1.5, 1.0, 0.6, 1.6, 0.1]"),
                "violates |θ| ≤ 84°",
            ),
            (
                with("mode = \"full\"", "mode = \"half\""),
                "unknown mode \"half\"",
            ),
            (
                with("mode = \"full\"", "mask = [true, false]"),
                "expected 6 booleans",
            ),
            (
                with(
                    "mode = \"full\"",
                    "mask = [false, false, false, false, false, false]",
                ),
                "at least one control",
            ),
            (
                with(
                    "mode = \"full\"",
                    "mode = \"rua\"\nmask = [true, true, true, true, true, true]",
                ),
                "either mode or mask",
            ),
            (
                with("[actuation]", "[actuations]"),
                "actuations: unknown section",
            ),
            (
                format!("nodes = 40\n{REFERENCE_INSTANCE}"),
                "nodes: a key outside every section",
            ),
            (
                with(
                    "nodes = 40",
                    "nodes = 40\nfree = true\ntime_weight = 1.0\nduration_bounds = [0.2, 1.5]",
                )
                .replace(q_end, "nose = [0, 1, 2]"),
                "head-only terminal is not supported",
            ),
            ("[body\n".to_string(), "TOML"),
        ];
        for (text, expected) in cases {
            let e = parse(&text, "bad.toml").unwrap_err().to_string();
            assert!(e.contains(expected), "expected {expected:?} in {e:?}");
            assert!(e.starts_with("bad.toml: "), "{e}");
        }
    }

    #[test]
    fn the_variant_follows_from_the_data() {
        let q_end = "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]";
        let fixed = with(q_end, &format!("{q_end}\nqdot = [0, 0, 0, 0, 0, 0]"));
        assert_eq!(parse(&fixed, "x").unwrap().variant, Variant::FixedVelocity);
        let head = with(q_end, "nose = [1.0, 1.0, 1.0]");
        assert_eq!(parse(&head, "x").unwrap().variant, Variant::HeadOnly);
        let free = with(
            "nodes = 40",
            "nodes = 40\nfree = true\ntime_weight = 1.0e5\nduration_bounds = [0.2, 1.5]",
        );
        let i = parse(&free, "x").unwrap();
        assert_eq!(i.variant, Variant::TimeFree);
        assert_eq!(i.spec.free_time.unwrap().weight, 1.0e5);
        assert!(i.notes.is_empty(), "{:?}", i.notes);
        let rua = with("mode = \"full\"", "mode = \"rua\"");
        assert_eq!(
            parse(&rua, "x").unwrap().spec.fixed_controls,
            vec![None, Some(0.0), None, None, None, Some(0.0)]
        );
    }

    #[test]
    fn an_initial_duration_outside_its_bounds_moves_to_the_nearer_bound_and_says_so() {
        // The reference duration 0.6333 s against bounds above and below it.
        for (bounds, inside) in [("[0.7, 1.5]", 0.7), ("[0.2, 0.5]", 0.5)] {
            let text = with(
                "nodes = 40",
                &format!("nodes = 40\nfree = true\ntime_weight = 1.0\nduration_bounds = {bounds}"),
            );
            let i = parse(&text, "b.toml").unwrap();
            assert_eq!(i.spec.duration, inside);
            let ft = i.spec.free_time.unwrap();
            assert_eq!(ft.min_duration.max(ft.max_duration.min(0.6333)), inside);
            assert_eq!(i.notes.len(), 1, "{:?}", i.notes);
            let n = &i.notes[0];
            assert!(n.starts_with("b.toml: [time] duration: "), "{n}");
            assert!(
                n.contains("0.6333") && n.contains(&format!("uses {inside} s")),
                "{n}"
            );
        }
        // A fixed duration is data, never moved; one inside the bounds is not moved either.
        assert!(parse(REFERENCE_INSTANCE, "x").unwrap().notes.is_empty());
    }
}
