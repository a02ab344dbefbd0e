//! What the subcommands share: problem lookup, `--param` parsing, output files.

use std::path::Path;

use dmoc::instance::{self, Instance};
use dmoc::problems::registry::{self, Entry};

/// An error the program reports as one sentence.
#[derive(Debug)]
pub struct CliError(pub String);

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError(e.to_string())
    }
}

/// The registry entry named `problem`, or an error listing the known names.
pub fn find(problem: &str) -> Result<&'static Entry, CliError> {
    registry::find(problem).ok_or_else(|| {
        let known: Vec<&str> = registry::registry().iter().map(|e| e.key).collect();
        CliError(format!(
            "unknown problem `{problem}`; the problems are: {}",
            known.join(", ")
        ))
    })
}

/// Parses `name=value`.
pub fn parse_param(s: &str) -> Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not of the form name=value"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{v}` in `{s}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{s}`: the value must be finite"));
    }
    Ok((k.trim().to_string(), v))
}

/// The instance from a file, or the problem's default instance.
pub fn load_instance(entry: &Entry, path: Option<&Path>) -> Result<Instance, CliError> {
    match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| CliError(format!("cannot read {}: {e}", p.display())))?;
            Ok(instance::parse(
                &text,
                entry.info,
                &p.display().to_string(),
            )?)
        }
        None => Ok(instance::parse(
            entry.default_instance,
            entry.info,
            &format!("default instance of {}", entry.key),
        )?),
    }
}

/// Writes `text` to `path`, naming the path on failure.
pub fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text)
        .map_err(|e| CliError(format!("cannot write {}: {e}", path.display())))
}

/// One round of basin hopping, as a line under the starts.
pub fn round_line(i: usize, grid: &str, h: &dmoc::basin_hopping::Round) -> String {
    format!(
        "    hop round {}{grid}: {} hops around {:.6}: best {}{}",
        i + 1,
        h.hops,
        h.from,
        h.best
            .map_or("none optimal".to_string(), |b| format!("{b:.6}")),
        if h.improved { "  (improved)" } else { "" }
    )
}

/// One start of a multistart as a report line: name, status, objective,
/// iterations, time, and `*` when it reached the best optimum.
pub fn start_line(s: &dmoc::multistart::StartRun) -> String {
    format!(
        "    {:<24} {:<18} {:>14.6} {:>4} it {:>8.2} ms{}",
        s.name,
        s.status.as_str(),
        s.objective,
        s.iterations,
        1e3 * s.solve_seconds,
        if s.reached_best { "  *" } else { "" }
    )
}
