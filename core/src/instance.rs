//! Instance files: the run-time data of a problem file, in TOML.
//!
//! ```toml
//! [params]                      # any declared parameter of the problem file
//! l = 0.5
//!
//! [time]
//! duration = 5.0                # s; with free = true only the initial guess
//! nodes = 50                    # N, the number of nodes
//! # free = true                 # h becomes an unknown
//! # time_weight = 1.0           # w_T of the objective term w_T (N−1) h
//! # duration_bounds = [1.0, 8.0]
//!
//! [start]                       # every coordinate and velocity
//! q = { theta = 0.0 }           # by name, or an array in declaration order
//! qdot = { theta = 0.0 }
//!
//! [end]                         # any left out are free
//! q = { theta = 3.51592653589793 }
//! qdot = { theta = 0.0 }        # prescribes the final velocity via (A15)
//! # tip = [0.0, 1.0]            # an output of the problem file
//!
//! [controls]
//! # fixed = { tau = 0.0 }       # controls held at a value at every node
//!
//! [guess]
//! # kind = "linear"             # or "quadratic"
//!
//! [units]                       # the units the solver works in (`transcription::Units`),
//! # time = 1.0                  # each 1 unless given; for a system far from
//! # energy = 1.0                # ordinary size, so that in these units it is of it
//!                               # (without [units] `dmoc solve` measures them:
//!                               # `transcription::characteristic_units`)
//! # objective = 1.0
//! # coordinates = { theta = 1.0 }   # by name, or an array in declaration order
//! # controls = { tau = 1.0 }
//! # outputs = { tip = 1.0 }     # by name: every row of the output
//! # node_constraints = [1.0]    # in declaration order
//! # midpoint_constraints = [1.0]
//!
//! [solver]                      # see `sqp::Settings`
//! # tol = 1e-8
//! # constraint_tol = 1e-8
//! # polish_tol = 1e-10
//! # max_iterations = 500
//! # max_seconds = 60.0
//! # verbose = false
//! ```
//!
//! Every unknown key, wrong type, wrong length or non-finite number is an
//! error naming the file, the key and the reason. A free horizon's initial
//! duration outside `duration_bounds` is moved to the nearer bound, with a
//! note the command line prints as a warning. What does not live here:
//! the checks that need the system built (bounds, the problem file's terminal
//! declarations): see [`crate::transcription::Spec::validate`].

use toml::{Table, Value};

use crate::sqp::Settings;
use crate::system::{ParamOverride, SystemInfo};
use crate::transcription::{FreeTime, Guess, MAX_NODES, Spec, Units};

/// A parsed instance.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Parameter values, in file order.
    pub params: Vec<ParamOverride>,
    /// Horizon and boundary data.
    pub spec: Spec,
    /// Solver settings.
    pub settings: Settings,
    /// The initial guess shape.
    pub guess: Guess,
    /// What reading changed, as warnings for the user (see [`TimeSection::note`]).
    pub notes: Vec<String>,
}

/// An error in an instance file, with where it is.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{origin}: {key}: {message}")]
pub struct InstanceError {
    /// The file (or `default instance of <problem>`).
    pub origin: String,
    /// The key, e.g. `[start] q.theta`.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// Reads typed values out of TOML tables, with errors naming the file and the key.
pub struct Fields<'a> {
    /// The file, for error messages.
    pub origin: &'a str,
}

impl Fields<'_> {
    /// See the module header.
    pub fn err<T>(
        &self,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Result<T, InstanceError> {
        Err(InstanceError {
            origin: self.origin.to_string(),
            key: key.into(),
            message: message.into(),
        })
    }

    /// See the module header.
    pub fn number(&self, key: &str, v: &Value) -> Result<f64, InstanceError> {
        let x = match v {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return self.err(
                    key,
                    format!("expected a number, found {}", other.type_str()),
                );
            }
        };
        if !x.is_finite() {
            return self.err(key, format!("must be a finite number, got {x}"));
        }
        Ok(x)
    }

    /// See the module header.
    pub fn table<'t>(&self, key: &str, v: &'t Value) -> Result<&'t Table, InstanceError> {
        match v {
            Value::Table(t) => Ok(t),
            other => self.err(key, format!("expected a table, found {}", other.type_str())),
        }
    }

    /// See the module header.
    pub fn only(&self, section: &str, t: &Table, allowed: &[&str]) -> Result<(), InstanceError> {
        for k in t.keys() {
            if !allowed.contains(&k.as_str()) {
                return self.err(
                    format!("[{section}] {k}"),
                    format!("unknown key; allowed keys are: {}", allowed.join(", ")),
                );
            }
        }
        Ok(())
    }

    /// Errs on a top-level entry of `root` that is not one of the `allowed`
    /// sections (an unknown table, or a key written outside every section).
    pub fn only_sections(&self, root: &Table, allowed: &[&str]) -> Result<(), InstanceError> {
        for (k, v) in root {
            if !allowed.contains(&k.as_str()) {
                let what = if v.is_table() {
                    "unknown section"
                } else {
                    "a key outside every section"
                };
                return self.err(k, format!("{what}; sections are: {}", allowed.join(", ")));
            }
        }
        Ok(())
    }

    /// A vector by name (`{ theta = 1.0 }`) or in order (`[1.0]`), entries optional.
    fn named_vector(
        &self,
        key: &str,
        v: &Value,
        names: &[&str],
        what: &str,
    ) -> Result<Vec<Option<f64>>, InstanceError> {
        match v {
            Value::Array(a) => {
                if a.len() != names.len() {
                    return self.err(
                        key,
                        format!(
                            "expected {} value{} ({}), found {}",
                            names.len(),
                            if names.len() == 1 { "" } else { "s" },
                            names.join(", "),
                            a.len()
                        ),
                    );
                }
                a.iter()
                    .enumerate()
                    .map(|(i, x)| self.number(&format!("{key}[{i}]"), x).map(Some))
                    .collect()
            }
            Value::Table(t) => {
                let mut out = vec![None; names.len()];
                for (name, x) in t {
                    let Some(i) = names.iter().position(|n| n == name) else {
                        return self.err(
                            format!("{key}.{name}"),
                            format!("unknown {what}; the {what}s are: {}", names.join(", ")),
                        );
                    };
                    out[i] = Some(self.number(&format!("{key}.{name}"), x)?);
                }
                Ok(out)
            }
            other => self.err(
                key,
                format!(
                    "expected an array or a table of {what}s, found {}",
                    other.type_str()
                ),
            ),
        }
    }

    fn complete(
        &self,
        key: &str,
        v: Vec<Option<f64>>,
        names: &[&str],
    ) -> Result<Vec<f64>, InstanceError> {
        let missing: Vec<&str> = v
            .iter()
            .zip(names)
            .filter(|(x, _)| x.is_none())
            .map(|(_, n)| *n)
            .collect();
        if !missing.is_empty() {
            return self.err(
                key,
                format!("every entry is required; missing: {}", missing.join(", ")),
            );
        }
        Ok(v.into_iter().map(|x| x.expect("checked")).collect())
    }
}

impl Fields<'_> {
    /// An array of exactly `K` finite numbers.
    pub fn numbers<const K: usize>(&self, key: &str, v: &Value) -> Result<[f64; K], InstanceError> {
        let Value::Array(a) = v else {
            return self.err(
                key,
                format!("expected an array of {K} numbers, found {}", v.type_str()),
            );
        };
        if a.len() != K {
            return self.err(key, format!("expected {K} numbers, found {}", a.len()));
        }
        let mut out = [0.0; K];
        for (i, x) in a.iter().enumerate() {
            out[i] = self.number(&format!("{key}[{i}]"), x)?;
        }
        Ok(out)
    }
}

/// The `[time]` section of an instance file, read by [`parse_time`].
#[derive(Clone, Debug, PartialEq)]
pub struct TimeSection {
    /// `N`, the number of nodes.
    pub nodes: usize,
    /// The duration; with a free horizon the initial guess's, inside the bounds.
    pub duration: f64,
    /// The free horizon, if `free = true`.
    pub free_time: Option<FreeTime>,
    /// What reading changed, for the user: an initial duration outside
    /// `duration_bounds` is moved to the nearer bound (a guess, not data).
    pub note: Option<String>,
}

/// The `[time]` section, with at least `min_nodes` nodes.
pub fn parse_time(
    cx: &Fields,
    time: &Table,
    min_nodes: usize,
) -> Result<TimeSection, InstanceError> {
    cx.only(
        "time",
        time,
        &[
            "duration",
            "nodes",
            "free",
            "time_weight",
            "duration_bounds",
        ],
    )?;
    let duration = match time.get("duration") {
        Some(v) => cx.number("[time] duration", v)?,
        None => return cx.err("[time] duration", "required"),
    };
    if duration <= 0.0 {
        return cx.err(
            "[time] duration",
            format!("must be positive, got {duration}"),
        );
    }
    let nodes = match time.get("nodes") {
        Some(Value::Integer(i)) if *i >= min_nodes as i64 && *i <= MAX_NODES as i64 => *i as usize,
        Some(Value::Integer(i)) if *i > MAX_NODES as i64 => {
            return cx.err(
                "[time] nodes",
                format!("must be at most {MAX_NODES}, got {i}"),
            );
        }
        Some(Value::Integer(i)) => {
            return cx.err(
                "[time] nodes",
                format!("must be at least {min_nodes}, got {i}"),
            );
        }
        Some(other) => {
            return cx.err(
                "[time] nodes",
                format!("expected an integer, found {}", other.type_str()),
            );
        }
        None => return cx.err("[time] nodes", "required"),
    };
    let free = match time.get("free") {
        None => false,
        Some(Value::Boolean(b)) => *b,
        Some(other) => {
            return cx.err(
                "[time] free",
                format!("expected true or false, found {}", other.type_str()),
            );
        }
    };
    if !free {
        for k in ["time_weight", "duration_bounds"] {
            if time.contains_key(k) {
                return cx.err(format!("[time] {k}"), "only meaningful with free = true");
            }
        }
        return Ok(TimeSection {
            nodes,
            duration,
            free_time: None,
            note: None,
        });
    }
    let weight = match time.get("time_weight") {
        Some(v) => cx.number("[time] time_weight", v)?,
        None => {
            return cx.err(
                "[time] time_weight",
                "required when free = true (w_T has no default)",
            );
        }
    };
    if weight < 0.0 {
        return cx.err(
            "[time] time_weight",
            format!("must not be negative, got {weight}"),
        );
    }
    let [lo, hi] = match time.get("duration_bounds") {
        Some(v) => cx.numbers::<2>("[time] duration_bounds", v)?,
        None => {
            return cx.err(
                "[time] duration_bounds",
                "required when free = true (there is no default)",
            );
        }
    };
    if !(lo > 0.0 && lo <= hi) {
        return cx.err(
            "[time] duration_bounds",
            format!("must satisfy 0 < T_min ≤ T_max, got [{lo}, {hi}]"),
        );
    }
    // With `free = true` the duration is only the initial guess's: one
    // outside the bounds is moved to the nearer bound, and said so.
    let inside = duration.clamp(lo, hi);
    let note = (inside != duration).then(|| {
        format!(
            "{}: [time] duration: the initial duration {duration} s lies outside \
             duration_bounds [{lo}, {hi}]; the initial guess uses {inside} s",
            cx.origin
        )
    });
    Ok(TimeSection {
        nodes,
        duration: inside,
        free_time: Some(FreeTime {
            min_duration: lo,
            max_duration: hi,
            weight,
        }),
        note,
    })
}

/// Parses an instance for a problem file described by `info`.
///
/// `origin` names the source in error messages (a path, or
/// `default instance of pendulum`).
pub fn parse(text: &str, info: &SystemInfo, origin: &str) -> Result<Instance, InstanceError> {
    let cx = Fields { origin };
    let root: Table = match text.parse::<Table>() {
        Ok(t) => t,
        Err(e) => return cx.err("TOML", e.to_string().trim().to_string()),
    };
    cx.only_sections(
        &root,
        &[
            "params", "time", "start", "end", "controls", "guess", "units", "solver",
        ],
    )?;
    let empty = Table::new();
    let section = |name: &str| -> Result<&Table, InstanceError> {
        match root.get(name) {
            Some(v) => cx.table(&format!("[{name}]"), v),
            None => Ok(&empty),
        }
    };
    let (n, m) = (info.nq(), info.nu());
    // [params]
    let mut params = Vec::new();
    for (k, v) in section("params")? {
        let all: Vec<&str> = info.params.to_vec();
        if !all.contains(&k.as_str()) {
            let hint = if info.derived.contains(&k.as_str()) {
                " (it is derived from the others and cannot be set)".to_string()
            } else {
                String::new()
            };
            return cx.err(
                format!("[params] {k}"),
                format!(
                    "unknown parameter{hint}; the parameters of {} are: {}",
                    info.name,
                    all.join(", ")
                ),
            );
        }
        params.push((k.clone(), cx.number(&format!("[params] {k}"), v)?));
    }
    // [time]
    let TimeSection {
        nodes,
        duration,
        free_time,
        note,
    } = parse_time(&cx, section("time")?, 2)?;
    // [start]
    let start = section("start")?;
    cx.only("start", start, &["q", "qdot"])?;
    let start_q = match start.get("q") {
        Some(v) => cx.complete(
            "[start] q",
            cx.named_vector("[start] q", v, info.coords, "coordinate")?,
            info.coords,
        )?,
        None => return cx.err("[start] q", "required"),
    };
    let start_qdot = match start.get("qdot") {
        Some(v) => cx.complete(
            "[start] qdot",
            cx.named_vector("[start] qdot", v, info.coords, "coordinate")?,
            info.coords,
        )?,
        None => return cx.err("[start] qdot", "required"),
    };
    // [end]
    let end = section("end")?;
    let mut end_q = vec![None; n];
    let mut end_qdot = vec![None; n];
    let mut end_outputs = Vec::new();
    for (k, v) in end {
        match k.as_str() {
            "q" => end_q = cx.named_vector("[end] q", v, info.coords, "coordinate")?,
            "qdot" => end_qdot = cx.named_vector("[end] qdot", v, info.coords, "coordinate")?,
            name => {
                let Some(o) = info.outputs.iter().find(|o| o.name == name) else {
                    let outs: Vec<&str> = info.outputs.iter().map(|o| o.name).collect();
                    return cx.err(
                        format!("[end] {name}"),
                        format!(
                            "unknown key; use q, qdot{}",
                            if outs.is_empty() {
                                String::new()
                            } else {
                                format!(" or an output ({})", outs.join(", "))
                            }
                        ),
                    );
                };
                let key = format!("[end] {name}");
                let vals = match v {
                    Value::Array(a) if a.len() == o.dim => a
                        .iter()
                        .enumerate()
                        .map(|(i, x)| cx.number(&format!("{key}[{i}]"), x))
                        .collect::<Result<Vec<f64>, _>>()?,
                    Value::Array(a) => {
                        return cx.err(
                            key,
                            format!("the output has {} entries, found {}", o.dim, a.len()),
                        );
                    }
                    x if o.dim == 1 => vec![cx.number(&key, x)?],
                    other => {
                        return cx.err(
                            key,
                            format!("expected an array, found {}", other.type_str()),
                        );
                    }
                };
                end_outputs.push((name.to_string(), vals));
            }
        }
    }
    // [controls]
    let controls = section("controls")?;
    cx.only("controls", controls, &["fixed"])?;
    let fixed_controls = match controls.get("fixed") {
        Some(v) => cx.named_vector("[controls] fixed", v, info.controls, "control")?,
        None => vec![None; m],
    };
    // [guess]
    let guess_t = section("guess")?;
    cx.only("guess", guess_t, &["kind"])?;
    let guess = match guess_t.get("kind") {
        None => Guess::Linear,
        Some(Value::String(s)) if s == "linear" => Guess::Linear,
        Some(Value::String(s)) if s == "quadratic" => Guess::Quadratic,
        Some(other) => {
            return cx.err(
                "[guess] kind",
                format!("expected \"linear\" or \"quadratic\", found {other}"),
            );
        }
    };
    let units = match root.get("units") {
        Some(v) => Some(parse_units(&cx, cx.table("[units]", v)?, info)?),
        None => None,
    };
    let settings = parse_settings(&cx, section("solver")?)?;
    Ok(Instance {
        params,
        spec: Spec {
            nodes,
            duration,
            free_time,
            start_q,
            start_qdot,
            end_q,
            end_qdot,
            end_outputs,
            fixed_controls,
            units,
        },
        settings,
        guess,
        notes: note.into_iter().collect(),
    })
}

/// The `[units]` section: every unit positive, 1 where not given.
fn parse_units(cx: &Fields, t: &Table, info: &SystemInfo) -> Result<Units, InstanceError> {
    cx.only(
        "units",
        t,
        &[
            "time",
            "energy",
            "objective",
            "coordinates",
            "controls",
            "outputs",
            "node_constraints",
            "midpoint_constraints",
        ],
    )?;
    let positive = |key: String, v: f64| {
        if v > 0.0 {
            Ok(v)
        } else {
            cx.err(key, format!("a unit must be positive, found {v}"))
        }
    };
    let scalar = |name: &str| match t.get(name) {
        Some(v) => {
            let key = format!("[units] {name}");
            positive(key.clone(), cx.number(&key, v)?)
        }
        None => Ok(1.0),
    };
    let named = |name: &str, names: &[&str], what: &str| -> Result<Vec<f64>, InstanceError> {
        let key = format!("[units] {name}");
        match t.get(name) {
            Some(v) => cx
                .named_vector(&key, v, names, what)?
                .into_iter()
                .zip(names)
                .map(|(u, n)| positive(format!("{key}.{n}"), u.unwrap_or(1.0)))
                .collect(),
            None => Ok(vec![1.0; names.len()]),
        }
    };
    let constraint_names = |n: usize| (0..n).map(|i| i.to_string()).collect::<Vec<_>>();
    let node_names = constraint_names(info.node_constraints.len());
    let midpoint_names = constraint_names(info.midpoint_constraints.len());
    let output_names: Vec<&str> = info.outputs.iter().map(|o| o.name).collect();
    let outputs: Vec<(String, f64)> = match t.get("outputs") {
        Some(v) => cx
            .named_vector("[units] outputs", v, &output_names, "output")?
            .into_iter()
            .zip(&output_names)
            .filter_map(|(u, n)| u.map(|u| (n, u)))
            .map(|(n, u)| Ok((n.to_string(), positive(format!("[units] outputs.{n}"), u)?)))
            .collect::<Result<_, InstanceError>>()?,
        None => Vec::new(),
    };
    Ok(Units {
        time: scalar("time")?,
        coordinates: named("coordinates", info.coords, "coordinate")?,
        controls: named("controls", info.controls, "control")?,
        energy: scalar("energy")?,
        objective: scalar("objective")?,
        outputs,
        node_constraints: named(
            "node_constraints",
            &node_names.iter().map(String::as_str).collect::<Vec<_>>(),
            "node constraint",
        )?,
        midpoint_constraints: named(
            "midpoint_constraints",
            &midpoint_names
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            "midpoint constraint",
        )?,
    })
}

fn parse_settings(cx: &Fields, t: &Table) -> Result<Settings, InstanceError> {
    cx.only(
        "solver",
        t,
        &[
            "tol",
            "constraint_tol",
            "polish_tol",
            "max_iterations",
            "max_seconds",
            "verbose",
        ],
    )?;
    let mut s = Settings::default();
    let positive = |key: &str, v: &Value| -> Result<f64, InstanceError> {
        let x = cx.number(key, v)?;
        if x <= 0.0 {
            return cx.err(key, format!("must be positive, got {x}"));
        }
        Ok(x)
    };
    if let Some(v) = t.get("tol") {
        s.tol = positive("[solver] tol", v)?;
    }
    if let Some(v) = t.get("constraint_tol") {
        s.constraint_tol = positive("[solver] constraint_tol", v)?;
    }
    if let Some(v) = t.get("polish_tol") {
        s.polish_tol = positive("[solver] polish_tol", v)?;
    }
    if let Some(v) = t.get("max_seconds") {
        s.max_seconds = positive("[solver] max_seconds", v)?;
    }
    match t.get("max_iterations") {
        None => {}
        Some(Value::Integer(i)) if *i >= 0 => s.max_iterations = *i as usize,
        Some(other) => {
            return cx.err(
                "[solver] max_iterations",
                format!("expected a non-negative integer, found {other}"),
            );
        }
    }
    match t.get("verbose") {
        None => {}
        Some(Value::Boolean(b)) => s.verbose = *b,
        Some(other) => {
            return cx.err(
                "[solver] verbose",
                format!("expected true or false, found {other}"),
            );
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::{OutputInfo, TerminalConfiguration, TerminalVelocity, TimeMode};

    const INFO: SystemInfo = SystemInfo {
        name: "Cart",
        doc: "",
        coords: &["x", "theta"],
        controls: &["f"],
        params: &["m"],
        derived: &["inertia"],
        node_constraints: &[],
        midpoint_constraints: &[],
        outputs: &[OutputInfo {
            name: "tip",
            dim: 2,
        }],
        has_node_cost: true,
        has_midpoint_cost: false,
        mass_matrix_form: false,
        input_matrix_form: false,
        terminal: TerminalConfiguration::Any,
        terminal_velocity: TerminalVelocity::Any,
        time: TimeMode::Any,
    };

    const GOOD: &str = r#"
        [params]
        m = 2
        [time]
        duration = 2.0
        nodes = 30
        [start]
        q = [0.0, 0.0]
        qdot = { x = 0.0, theta = 0.5 }
        [end]
        q = { theta = 3.5 }
        tip = [1.0, 0.5]
        [controls]
        fixed = { f = 0.0 }
        [guess]
        kind = "quadratic"
        [solver]
        max_iterations = 50
        polish_tol = 1e-8
    "#;

    #[test]
    fn a_complete_instance_parses() {
        let i = parse(GOOD, &INFO, "good.toml").unwrap();
        assert_eq!(i.params, vec![("m".to_string(), 2.0)]);
        assert_eq!(i.spec.nodes, 30);
        assert_eq!(i.spec.start_qdot, vec![0.0, 0.5]);
        assert_eq!(i.spec.end_q, vec![None, Some(3.5)]);
        assert_eq!(
            i.spec.end_outputs,
            vec![("tip".to_string(), vec![1.0, 0.5])]
        );
        assert_eq!(i.spec.fixed_controls, vec![Some(0.0)]);
        assert_eq!(i.guess, Guess::Quadratic);
        assert_eq!(i.settings.max_iterations, 50);
        assert_eq!(i.settings.polish_tol, 1e-8);
    }

    #[test]
    fn units_are_one_unless_given_and_outputs_have_theirs_by_name() {
        assert_eq!(parse(GOOD, &INFO, "good.toml").unwrap().spec.units, None);
        let text = format!(
            "{GOOD}\n[units]\ntime = 0.5\nobjective = 8.0\ncoordinates = {{ x = 2.0 }}\noutputs = {{ tip = 4.0 }}\n"
        );
        let u = parse(&text, &INFO, "units.toml")
            .unwrap()
            .spec
            .units
            .unwrap();
        assert_eq!(
            u,
            Units {
                time: 0.5,
                coordinates: vec![2.0, 1.0],
                controls: vec![1.0],
                energy: 1.0,
                objective: 8.0,
                outputs: vec![("tip".to_string(), 4.0)],
                node_constraints: Vec::new(),
                midpoint_constraints: Vec::new(),
            }
        );
    }

    fn error_of(text: &str) -> String {
        parse(text, &INFO, "bad.toml").unwrap_err().to_string()
    }

    #[test]
    fn every_mistake_names_its_key() {
        let base = "[time]\nduration = 1.0\nnodes = 10\n[start]\nq = [0, 0]\nqdot = [0, 0]\n";
        let cases = [
            (
                format!("{base}[end]\nq = {{ thta = 1.0 }}"),
                "[end] q.thta: unknown coordinate",
            ),
            (format!("{base}[end]\nq = [1.0]"), "expected 2 values"),
            (
                format!("{base}[params]\ninertia = 1"),
                "derived from the others",
            ),
            (
                format!("{base}[params]\nmass = 1"),
                "[params] mass: unknown parameter",
            ),
            (
                format!("{base}[end]\nnose = [1, 2, 3]"),
                "[end] nose: unknown key",
            ),
            (
                format!("{base}[end]\ntip = [1, 2, 3]"),
                "the output has 2 entries",
            ),
            (
                format!("{base}[solver]\ntol = -1"),
                "[solver] tol: must be positive",
            ),
            (format!("{base}[bodies]\nx = 1"), "bodies: unknown section"),
            (
                format!("nodes = 3\n{base}"),
                "nodes: a key outside every section",
            ),
            (format!("{base}[guess]\nkind = \"cubic\""), "[guess] kind"),
            (
                "[time]\nduration = 0\nnodes = 10".to_string(),
                "[time] duration: must be positive",
            ),
            (
                "[time]\nduration = 1\nnodes = 1".to_string(),
                "[time] nodes: must be at least 2",
            ),
            ("[time]\nduration = nan\nnodes = 5".to_string(), "finite"),
            (
                "[time]\nduration = 1\nnodes = 5\nfree = true\ntime_weight = 1".to_string(),
                "duration_bounds",
            ),
            (
                "[time]\nduration = 1\nnodes = 5\n[start]\nq = [0, 0]".to_string(),
                "[start] qdot: required",
            ),
            (
                "[time]\nduration = 1\nnodes = 5\n[start]\nq = { x = 0 }\nqdot = [0, 0]"
                    .to_string(),
                "missing: theta",
            ),
            (
                "[time]\nduration = 1\nnodes = \"five\"".to_string(),
                "expected an integer",
            ),
            ("[time\nduration = 1".to_string(), "TOML"),
            (
                format!("{base}[units]\ncoordinates = {{ theta = -2.0 }}"),
                "[units] coordinates.theta: a unit must be positive",
            ),
            (
                format!("{base}[units]\ntime = 0"),
                "[units] time: a unit must be positive",
            ),
            (format!("{base}[units]\nlength = 2"), "units"),
            (
                format!("{base}[units]\ncontrols = [1, 2]"),
                "[units] controls: expected 1 value",
            ),
        ];
        for (text, expected) in cases {
            let e = error_of(&text);
            assert!(
                e.contains(expected),
                "{text:?} gave {e:?}, expected {expected:?}"
            );
            assert!(e.starts_with("bad.toml: "), "{e}");
        }
    }
}
