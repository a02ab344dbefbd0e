//! The `dmoc` program as a user runs it: listing, simulation, solves with
//! their JSON and CSV files, the fish strike, and the exit codes and messages
//! of bad input (2) and of solves that do not end optimal (1).
//!
//! Every command runs in the system's temporary directory; every file it
//! writes has a name unique to this test process.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

/// What one run of the program gave.
struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

impl Run {
    fn describe(&self) -> String {
        format!(
            "exit {}\n--- stdout\n{}\n--- stderr\n{}",
            self.code, self.stdout, self.stderr
        )
    }
}

fn dmoc(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_dmoc"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .output()
        .expect("the dmoc program runs");
    Run {
        code: out
            .status
            .code()
            .expect("dmoc exited, not killed by a signal"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A file in the temporary directory, removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let k = COUNT.fetch_add(1, Ordering::Relaxed);
        TempFile(
            std::env::temp_dir().join(format!("dmoc-cli-test-{}-{k}-{name}", std::process::id())),
        )
    }
    fn with_text(name: &str, text: &str) -> Self {
        let f = TempFile::new(name);
        std::fs::write(&f.0, text).expect("write a temporary file");
        f
    }
    fn arg(&self) -> &str {
        self.0.to_str().expect("a UTF-8 temporary path")
    }
    fn read(&self) -> String {
        std::fs::read_to_string(&self.0)
            .unwrap_or_else(|e| panic!("{} was not written: {e}", self.0.display()))
    }
    fn json(&self) -> Value {
        serde_json::from_str(&self.read())
            .unwrap_or_else(|e| panic!("{} is not JSON: {e}", self.0.display()))
    }
    fn exists(&self) -> bool {
        Path::new(&self.0).exists()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number: {}", v[key]))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// A matrix `rows × cols` of numbers.
fn matrix(v: &Value, key: &str, rows: usize, cols: usize) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("`{key}` is not an array"))
        .iter()
        .map(numbers)
        .collect();
    assert_eq!(m.len(), rows, "`{key}` rows");
    assert!(
        m.iter().all(|r| r.len() == cols),
        "`{key}` is not {rows} × {cols}"
    );
    m
}

fn has_keys(v: &Value, keys: &[&str]) {
    for k in keys {
        assert!(v.get(k).is_some(), "the JSON has no `{k}`: {v}");
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------------------

#[test]
fn list_shows_every_problem_file() {
    let r = dmoc(&["list"]);
    assert_eq!(r.code, 0, "{}", r.describe());
    println!("{}", r.stdout);
    for key in ["pendulum", "double_pendulum", "cartpole", "rigid_body"] {
        assert!(
            r.stdout
                .lines()
                .any(|l| l.split_whitespace().next() == Some(key)),
            "`{key}` missing from\n{}",
            r.stdout
        );
    }
}

/// The rows of a CSV file: header and numbers.
fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or_else(|_| panic!("`{x}` in `{l}`")))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn simulate_writes_the_trajectory_with_its_nearly_constant_energy() {
    // The exact command of the README: the default start hangs at rest, so
    // nothing moves; from θ = 2 the pendulum swings through ±2 rad.
    for extra in [&[][..], &["--q0", "2.0"][..]] {
        let out = TempFile::new("simulate.csv");
        let mut args = vec![
            "simulate",
            "pendulum",
            "--steps",
            "1000",
            "--dt",
            "0.01",
            "--out",
            out.arg(),
        ];
        args.extend_from_slice(extra);
        let r = dmoc(&args);
        assert_eq!(r.code, 0, "{}", r.describe());
        let (header, rows) = read_csv(&out.read());
        assert_eq!(header, ["t", "theta", "theta_dot", "energy"]);
        assert_eq!(rows.len(), 1001);
        assert!(rows.iter().all(|r| r.len() == 4));
        assert!((rows[1000][0] - 10.0).abs() < 1e-9, "t ends at 10 s");
        let e: Vec<f64> = rows.iter().map(|r| r[3]).collect();
        let (lo, hi) = e
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let variation = (hi - lo) / e[0].abs();
        let swing = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
        println!(
            "simulate {extra:?}: energy {:.6} varies by {variation:.3e} relative; max |theta| {swing:.4}",
            e[0]
        );
        assert!(variation < 1e-3, "energy varies by {variation:e}");
        if !extra.is_empty() {
            assert!(
                swing > 1.99 && rows.iter().any(|r| r[1] < -1.9),
                "it swings"
            );
        }
    }
}

#[test]
fn solve_writes_the_result_as_json_and_the_trajectory_as_csv() {
    let (json, csv) = (TempFile::new("R.json"), TempFile::new("T.csv"));
    let r = dmoc(&["solve", "pendulum", "--out", json.arg(), "--csv", csv.arg()]);
    assert_eq!(r.code, 0, "{}", r.describe());
    println!("{}", r.stdout.trim());
    let v = json.json();
    has_keys(
        &v,
        &[
            "status",
            "objective",
            "iterations",
            "h",
            "t",
            "q",
            "u",
            "primal_infeasibility",
            "dual_infeasibility",
            "solve_seconds",
            "coordinates",
            "controls",
        ],
    );
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["coordinates"], serde_json::json!(["theta"]));
    assert_eq!(v["controls"], serde_json::json!(["tau"]));
    let n = 50; // the default instance
    let q = matrix(&v, "q", n, 1);
    let u = matrix(&v, "u", n, 1);
    let t = numbers(&v["t"]);
    let h = num(&v, "h");
    assert_eq!(t.len(), n);
    assert!(rel(h, 5.0 / 49.0) < 1e-14);
    assert!(num(&v, "objective") > 0.0 && num(&v, "iterations") >= 1.0);
    assert!(num(&v, "primal_infeasibility") <= 1e-8);
    assert!(num(&v, "solve_seconds") >= 0.0);
    assert_eq!(q[0][0], 0.0);
    assert!((q[n - 1][0] - std::f64::consts::PI).abs() < 1e-12);
    let (header, rows) = read_csv(&csv.read());
    assert_eq!(header, ["t", "theta", "tau"]);
    assert_eq!(rows.len(), n);
    for k in 0..n {
        assert_eq!(
            rows[k],
            [t[k], q[k][0], u[k][0]],
            "CSV row {k} is the JSON's node {k}"
        );
    }
}

#[test]
fn progress_lines_report_each_batch_and_round_on_standard_error() {
    // Forced on: a line before and after every batch of starts, one per
    // round of basin hopping, timed; the summary on standard output as always.
    let r = dmoc(&["fish", "strike", "--progress", "always"]);
    assert_eq!(r.code, 0, "{}", r.describe());
    eprintln!("{}", r.stderr);
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert!(
        lines
            .iter()
            .all(|l| l.starts_with('[') && l.contains(" s] ")),
        "{}",
        r.stderr
    );
    assert_eq!(
        lines[0].split("] ").nth(1),
        Some("solving 8 starts at N = 40 …")
    );
    assert!(
        lines[1].contains(
            "8 starts at N = 40: 8 optimal, best 43745.181048 (pitch-over-, reached by 4)"
        ),
        "{}",
        lines[1]
    );
    assert!(
        r.stderr.contains("hop round 1: best 43745.181048"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("hop round 2: "), "{}", r.stderr);
    assert!(!r.stdout.contains("] solving"), "{}", r.stdout);
    assert!(r.stdout.contains("cost C_d = 43745.181048"), "{}", r.stdout);
    // `dmoc solve` reports its batches too; off by default when standard
    // error is not a terminal (as here), and with `never`.
    let s = dmoc(&[
        "solve",
        "double_pendulum",
        "--multistart",
        "4",
        "--progress",
        "always",
    ]);
    assert_eq!(s.code, 0, "{}", s.describe());
    assert!(s.stderr.contains("] 4 starts at N = "), "{}", s.stderr);
    for args in [
        &["fish", "strike"][..],
        &["fish", "strike", "--progress", "never"],
    ] {
        let q = dmoc(args);
        assert_eq!(q.code, 0, "{}", q.describe());
        assert!(
            !q.stderr.contains("starts at N ="),
            "{args:?}: {}",
            q.stderr
        );
    }
}

#[test]
fn solve_with_a_multistart_lists_its_starts_and_keeps_the_best() {
    let json = TempFile::new("M.json");
    let r = dmoc(&[
        "solve",
        "double_pendulum",
        "--multistart",
        "4",
        "--out",
        json.arg(),
    ]);
    assert_eq!(r.code, 0, "{}", r.describe());
    println!("{}", r.stdout.trim());
    for name in ["linear", "quadratic", "random-1", "random-2"] {
        assert!(r.stdout.contains(name), "no line for {name}: {}", r.stdout);
    }
    assert!(r.stdout.contains("best of 4 starts"), "{}", r.stdout);
    let v = json.json();
    assert_eq!(v["status"], "optimal");
    // The quadratic guess's optimum (64.06) is cheaper than the linear one's (73.77).
    assert!(num(&v, "objective") < 64.1, "{}", v["objective"]);
    // Basin hopping around that optimum finds a cheaper one (63.55, cheaper
    // than the best of twelve plain starts, 63.90), and lists its rounds.
    let hopped = TempFile::new("H.json");
    let h = dmoc(&[
        "solve",
        "double_pendulum",
        "--multistart",
        "4",
        "--hops",
        "8",
        "--out",
        hopped.arg(),
    ]);
    assert_eq!(h.code, 0, "{}", h.describe());
    println!("{}", h.stdout.trim());
    assert!(h.stdout.contains("best of 4 starts and "), "{}", h.stdout);
    assert!(
        h.stdout.contains("hop round 1: 8 hops around 64.06"),
        "{}",
        h.stdout
    );
    assert!(h.stdout.contains("(improved)"), "{}", h.stdout);
    let hv = hopped.json();
    assert_eq!(hv["status"], "optimal");
    assert!(
        num(&hv, "objective") < num(&v, "objective") - 0.1,
        "{} vs {}",
        hv["objective"],
        v["objective"]
    );
    let bad = dmoc(&["solve", "pendulum", "--multistart", "0"]);
    assert_eq!(bad.code, 2, "{}", bad.describe());
    assert!(bad.stderr.contains("--multistart"), "{}", bad.stderr);
}

#[test]
fn solve_warns_of_an_under_resolved_optimum_and_continues_in_n() {
    // At N = 12 the double pendulum's best optimum (29.07) zigzags from
    // node to node — an artefact of the grid; at N ≥ 40 the optima are ≈ 62–64.
    let coarse = TempFile::new("W.json");
    let r = dmoc(&[
        "solve",
        "double_pendulum",
        "--nodes",
        "12",
        "--multistart",
        "12",
        "--out",
        coarse.arg(),
    ]);
    assert_eq!(r.code, 0, "{}", r.describe());
    println!("{}", r.stdout.trim());
    assert!(
        r.stdout.contains("warning: coordinate `theta1` zigzags"),
        "{}",
        r.stdout
    );
    let v = coarse.json();
    let warnings = v["warnings"].as_array().expect("a warnings list");
    assert_eq!(warnings.len(), 3, "{warnings:?}");
    assert!(num(&v, "objective") < 40.0, "{}", v["objective"]);
    // The resolution check measures it: refined on 23 nodes the optimum
    // costs far more (the zigzag does not survive a finer grid) — whether
    // the refinement converges there or runs out of iterations far from it
    // (which of the two depends on the solver's path).
    assert!(
        r.stdout
            .contains("warning: the optimum is under-resolved at N = 12: refined at N = 23")
            || r.stdout.contains(
                "warning: the optimum at N = 12 does not carry to a finer grid: its refinement at N = 23"
            ),
        "{}",
        r.stdout
    );
    let check = &v["resolution"];
    assert_eq!(check["resolved"], false, "{check}");
    assert_eq!(check["fine_nodes"], 23, "{check}");
    assert!(num(check, "relative_change") > 0.3, "{check}");
    assert_eq!(num(check, "objective"), num(&v, "objective"), "{check}");
    // Continuation: four starts at N = 40, the two optima refined at 80 and 160.
    let fine = TempFile::new("C.json");
    let r = dmoc(&[
        "solve",
        "pendulum",
        "--nodes",
        "160",
        "--coarse-nodes",
        "40",
        "--multistart",
        "4",
        "--out",
        fine.arg(),
    ]);
    assert_eq!(r.code, 0, "{}", r.describe());
    println!("{}", r.stdout.trim());
    for line in [
        "N = 40: 4 starts",
        "N = 80: 2 refinements",
        "N = 160: 2 refinements",
        "quadratic (N = 40)",
        "best of 2 refinements at N = 160",
    ] {
        assert!(r.stdout.contains(line), "no `{line}`: {}", r.stdout);
    }
    assert!(!r.stdout.contains("warning"), "{}", r.stdout);
    let v = fine.json();
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["t"].as_array().map(Vec::len), Some(160));
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(0));
    assert_eq!(v["resolution"]["resolved"], true, "{}", v["resolution"]);
    assert_eq!(v["resolution"]["fine_nodes"], 319, "{}", v["resolution"]);
    // The quadratic branch at N = 160 (a single solve from the quadratic
    // guess reaches it too: 19.473119).
    assert!(
        (num(&v, "objective") - 19.473119).abs() < 1e-5,
        "{}",
        v["objective"]
    );
    for n0 in ["2", "160", "200"] {
        let bad = dmoc(&["solve", "pendulum", "--nodes", "160", "--coarse-nodes", n0]);
        assert_eq!(bad.code, 2, "{}", bad.describe());
        assert!(bad.stderr.contains("--coarse-nodes"), "{}", bad.stderr);
    }
}

#[test]
fn solve_prefer_resolved_passes_over_a_cheaper_artefact() {
    // The double pendulum at N = 22, twelve starts: the cheapest optimum
    // (68.69, from random-10) moves by +7.4 % on 43 nodes; the next distinct
    // one (77.95) moves by 1.2 %, and --prefer-resolved reports it.
    let json = TempFile::new("P.json");
    let args = |prefer: bool| {
        let mut a = vec![
            "solve",
            "double_pendulum",
            "--nodes",
            "22",
            "--multistart",
            "12",
            "--out",
            json.arg(),
        ];
        if prefer {
            a.push("--prefer-resolved");
        }
        a
    };
    let r = dmoc(&args(false));
    assert_eq!(r.code, 0, "{}", r.describe());
    let plain = json.json();
    assert_eq!(
        plain["resolution"]["resolved"], false,
        "{}",
        plain["resolution"]
    );
    assert!(plain["passed_over"].is_null());
    let r = dmoc(&args(true));
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    let v = json.json();
    assert_eq!(v["status"], "optimal");
    let check = &v["resolution"];
    assert_eq!(check["resolved"], true, "{check}");
    assert!(num(check, "relative_change").abs() <= 0.02, "{check}");
    let passed = &v["passed_over"];
    assert_eq!(
        num(passed, "objective"),
        num(&plain, "objective"),
        "{passed}"
    );
    for key in [
        "status",
        "fine_objective",
        "relative_change",
        "iterations",
        "resolved",
    ] {
        assert_eq!(
            passed["resolution"][key], plain["resolution"][key],
            "{key}: {passed}"
        );
    }
    assert!(num(&v, "objective") > num(passed, "objective"));
    let warnings = v["warnings"].as_array().unwrap();
    assert!(
        warnings.iter().any(|w| w
            .as_str()
            .is_some_and(|w| w.contains("is under-resolved") && w.contains("cheapest resolved"))),
        "{warnings:?}"
    );
    // The reported optimum's check supersedes the trajectory signs, and the
    // passed-over one's warnings are not repeated.
    assert!(
        !warnings.iter().any(|w| w
            .as_str()
            .is_some_and(|w| w.contains("zigzags") || w.contains("moves by +"))),
        "{warnings:?}"
    );
}

#[test]
fn solve_honours_nodes_duration_and_parameters() {
    let json = TempFile::new("R.json");
    let r = dmoc(&[
        "solve",
        "pendulum",
        "--nodes",
        "30",
        "--duration",
        "4",
        "--param",
        "tau_max=3",
        "--out",
        json.arg(),
    ]);
    println!("{}", r.stdout.trim());
    let v = json.json();
    // Whether this ends optimal depends on the local solve; the exit code must say which.
    assert_eq!(r.code == 0, v["status"] == "optimal", "{}", r.describe());
    assert!(r.code == 0 || r.code == 1, "{}", r.describe());
    matrix(&v, "q", 30, 1);
    matrix(&v, "u", 30, 1);
    assert!(rel(num(&v, "h"), 4.0 / 29.0) < 1e-14);
    assert!(rel(num(&v, "duration"), 4.0) < 1e-14);
    assert_eq!(num(&v["params"], "tau_max"), 3.0);
    let peak = matrix(&v, "u", 30, 1)
        .iter()
        .map(|u| u[0].abs())
        .fold(0.0, f64::max);
    assert!(peak <= 3.0 + 1e-9, "|tau| = {peak} > 3");

    // A parameter reaches the system: with --param l=0.5 the result records it.
    let json = TempFile::new("R.json");
    let r = dmoc(&["solve", "pendulum", "--param", "l=0.5", "--out", json.arg()]);
    assert!(r.code == 0 || r.code == 1, "{}", r.describe());
    assert_eq!(num(&json.json()["params"], "l"), 0.5);
}

/// A pendulum swung up in milliseconds (the duration × 1/1000, gravity and
/// the torque bound × 10⁶) is solved in characteristic units, said on
/// standard output and in the JSON, to the optimum of the shipped one × 10⁹
/// (`∫τ² dt`); `--stated-units` solves as stated, and a pendulum a hundred
/// times faster reaches the same optimum both ways.
#[test]
fn solve_states_the_characteristic_units_of_a_problem_far_from_ordinary_size() {
    let ms = [
        "--duration",
        "0.005",
        "--param",
        "g=9.81e6",
        "--param",
        "tau_max=3e6",
    ];
    let (plain, fast) = (TempFile::new("R.json"), TempFile::new("R.json"));
    let r = dmoc(&[
        "solve",
        "pendulum",
        "--no-resolution-check",
        "--out",
        plain.arg(),
    ]);
    assert_eq!(r.code, 0, "{}", r.describe());
    let plain = plain.json();
    assert!(plain["units"].is_null() && plain["units_from"].is_null());
    assert!(!r.stdout.contains("units"), "{}", r.describe());
    let r = dmoc(
        &[
            &[
                "solve",
                "pendulum",
                "--no-resolution-check",
                "--out",
                fast.arg(),
            ],
            &ms[..],
        ]
        .concat(),
    );
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    assert!(
        r.stdout.contains(
            "solved in characteristic units (time 2^-8, energy 2^16, objective 2^24, tau 2^16)"
        ),
        "{}",
        r.describe()
    );
    let v = fast.json();
    assert_eq!(v["units_from"], "characteristic");
    assert_eq!(num(&v["units"], "time"), 2f64.powi(-8));
    assert_eq!(numbers(&v["units"]["controls"]), [2f64.powi(16)]);
    assert!(rel(num(&v, "objective"), 1e9 * num(&plain, "objective")) < 1e-8);
    assert!(rel(num(&v, "duration"), 0.005) < 1e-14);

    let hundredfold = [
        "--duration",
        "0.05",
        "--param",
        "g=98100",
        "--param",
        "tau_max=3e4",
    ];
    let (a, b) = (TempFile::new("R.json"), TempFile::new("R.json"));
    let base = ["solve", "pendulum", "--no-resolution-check", "--out"];
    let ra = dmoc(&[&base[..], &[a.arg()], &hundredfold[..]].concat());
    let rb = dmoc(&[&base[..], &[b.arg(), "--stated-units"], &hundredfold[..]].concat());
    assert_eq!(
        (ra.code, rb.code),
        (0, 0),
        "{}\n{}",
        ra.describe(),
        rb.describe()
    );
    let (a, b) = (a.json(), b.json());
    assert_eq!(a["units_from"], "characteristic");
    assert!(b["units"].is_null() && b["units_from"].is_null());
    assert!(rel(num(&a, "objective"), num(&b, "objective")) < 1e-8);
    assert!(rel(num(&a, "objective"), 1e6 * num(&plain, "objective")) < 1e-8);
}

#[test]
fn verbose_prints_the_iteration_log_to_stderr() {
    let r = dmoc(&["solve", "cartpole", "--verbose"]);
    assert_eq!(r.code, 0, "{}", r.describe());
    assert!(r.stderr.contains("dmoc SQP:"), "{}", r.describe());
    assert!(r.stderr.lines().any(|l| l.trim_start().starts_with("iter")));
    assert!(r.stderr.contains("status: optimal"), "{}", r.describe());
    let lines = r
        .stderr
        .lines()
        .filter(|l| {
            l.split_whitespace()
                .next()
                .is_some_and(|w| w.parse::<usize>().is_ok())
        })
        .count();
    assert!(lines >= 2, "iteration lines: {lines}\n{}", r.stderr);
    assert!(!r.stdout.contains("dmoc SQP:"), "the log is not on stdout");
    let quiet = dmoc(&["solve", "cartpole"]);
    assert!(!quiet.stderr.contains("dmoc SQP:"), "{}", quiet.describe());
}

#[test]
fn bad_command_lines_exit_2_with_a_message() {
    let r = dmoc(&["solve", "pendulm"]);
    println!("unknown problem: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("pendulm"));
    for key in ["pendulum", "double_pendulum", "cartpole", "rigid_body"] {
        assert!(r.stderr.contains(key), "{}", r.describe());
    }

    let r = dmoc(&["solve", "pendulum", "--param", "nosuch=1"]);
    println!("unknown parameter: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(
        r.stderr.contains("nosuch") && r.stderr.contains("tau_max"),
        "{}",
        r.describe()
    );

    let r = dmoc(&["solve", "pendulum", "--param", "l=abc"]);
    println!("non-numeric parameter: {}", r.stderr.trim());
    assert_ne!(r.code, 0, "{}", r.describe());
    assert!(r.stderr.contains("abc"), "{}", r.describe());

    let r = dmoc(&["solve", "pendulum", "--nodes", "1"]);
    println!("one node: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("--nodes"), "{}", r.describe());

    // Sizes beyond `MAX_NODES` and `MAX_STARTS` are refused before anything
    // is allocated.
    let too_big: [(&[&str], &[&str]); 5] = [
        (
            &["solve", "pendulum", "--nodes", "100000000000"],
            &["--nodes", "at most 100000"],
        ),
        (
            &["fish", "strike", "--nodes", "100000000000"],
            &["--nodes", "at most 100000"],
        ),
        (
            &["fish", "validate", "--nodes", "10,100000000000"],
            &["--nodes", "at most 100000"],
        ),
        (
            &["solve", "pendulum", "--multistart", "100000000"],
            &["--multistart takes at most 10000"],
        ),
        (
            &["fish", "strike", "--multistart", "100000000"],
            &["--multistart takes at most 10000"],
        ),
    ];
    for (cmd, says) in too_big {
        let r = dmoc(cmd);
        println!("too big: {}", r.stderr.trim());
        assert_eq!(r.code, 2, "{}", r.describe());
        assert!(
            says.iter().all(|w| r.stderr.contains(w)),
            "{}",
            r.describe()
        );
    }

    let r = dmoc(&["solve", "pendulum", "--duration", "-1"]);
    assert_ne!(r.code, 0, "{}", r.describe());

    let r = dmoc(&["fish", "strike", "--repeat", "0"]);
    println!("no repeat: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("--repeat"), "{}", r.describe());

    // Turning alone cannot bring the fish to a target behind it (its linear
    // momentum is conserved): an error naming the file, the keys and the
    // numbers, at once, from `strike` and `validate` — and `--mode full`
    // makes the same file solvable.
    let torques_only = TempFile::with_text(
        "torques-only.toml",
        "[body]\nsemi_axes = [4.105, 0.399, 0.851]\n[time]\nduration = 0.6333\nnodes = 40\n\
         [start]\nq = [0.0, 0.0, 0.0, 0.0, 0.15, 0.0]\n\
         qdot = [9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0]\n\
         [end]\nq = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]\n\
         [actuation]\nmask = [false, false, false, true, true, true]\n",
    );
    for cmd in ["strike", "validate"] {
        let r = dmoc(&["fish", cmd, torques_only.arg()]);
        println!("torques only: {}", r.stderr.trim());
        assert_eq!(r.code, 2, "{}", r.describe());
        for says in [
            torques_only.arg(),
            "impossible",
            "[actuation]",
            "[end] q",
            "d·P",
        ] {
            assert!(r.stderr.contains(says), "{says}: {}", r.describe());
        }
    }
    let r = dmoc(&["fish", "strike", torques_only.arg(), "--mode", "full"]);
    assert_eq!(r.code, 0, "{}", r.describe());
}

/// Runs the program with its standard output and standard error closed
/// before it writes a line (as `dmoc … 2>&1 | head -0` does): its exit code.
fn dmoc_with_outputs_closed(args: &[&str]) -> i32 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dmoc"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the dmoc program starts");
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().expect("dmoc runs");
    status.code().expect("dmoc exited, not killed by a signal")
}

#[test]
fn closed_outputs_lose_neither_the_files_nor_the_exit_code() {
    // The summary is printed before the files are written, the progress
    // lines and the iteration log while solving: a reader that went away
    // (`| head`) must end neither the program nor the solve there.
    let json = TempFile::new("closed.json");
    let csv = TempFile::new("closed.csv");
    let code = dmoc_with_outputs_closed(&[
        "fish",
        "strike",
        "--multistart",
        "1",
        "--guess",
        "linear",
        "--out",
        json.arg(),
        "--csv",
        csv.arg(),
        "--verbose",
        "--progress",
        "always",
    ]);
    assert_eq!(code, 0);
    assert_eq!(json.json()["status"], "optimal");
    assert!(csv.read().lines().count() > 40, "the CSV is written");

    // A solve that ends at its iteration limit still exits 1.
    let inst = TempFile::with_text("closed-limit.toml", PENDULUM_TWO_ITERATIONS);
    let out = TempFile::new("closed-limit.json");
    let code = dmoc_with_outputs_closed(&["solve", "pendulum", inst.arg(), "--out", out.arg()]);
    assert_eq!(code, 1);
    assert_eq!(out.json()["status"], "iteration_limit");
}

/// The number after `label ` in `line`, or a panic naming what is missing.
fn order_after(line: &str, label: &str) -> f64 {
    let rest = line
        .split(&format!("{label} "))
        .nth(1)
        .unwrap_or_else(|| panic!("no `{label}` in {line:?}"));
    let number: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-')
        .collect();
    number
        .parse()
        .unwrap_or_else(|_| panic!("`{label}` is not followed by a number in {line:?}"))
}

#[test]
fn fish_validate_shows_second_order_convergence_on_the_finest_grids() {
    // Spec §6: positions, angles, interior controls and the cost converge
    // like h², the controls at the two end nodes at least like h. The fit
    // over every grid also weighs the pre-asymptotic N = 5 and 10; the
    // finest grids show the rates themselves.
    let csv = TempFile::new("validation.csv");
    let svg = TempFile::new("validation.svg");
    let r = dmoc(&["fish", "validate", "--csv", csv.arg(), "--plot", svg.arg()]);
    assert_eq!(r.code, 0, "{}", r.describe());
    let line = r
        .stdout
        .lines()
        .find(|l| l.starts_with("order on the finest grids:"))
        .unwrap_or_else(|| panic!("no finest-grid orders: {}", r.describe()));
    for label in [
        "forward position",
        "forward angle",
        "forward attitude",
        "inverse interior",
    ] {
        let o = order_after(line, label);
        assert!((1.9..2.1).contains(&o), "{label}: order {o} in {line:?}");
    }
    let ends = order_after(line, "inverse ends");
    assert!(
        (0.9..2.1).contains(&ends),
        "inverse ends: order {ends} in {line:?}"
    );
    let cost = order_after(line, "cost (three finest)");
    assert!((1.8..2.2).contains(&cost), "cost: order {cost} in {line:?}");
    let table = std::fs::read_to_string(&csv.0).expect("the CSV is written");
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 5, "{table}");
    assert!(rows.iter().all(|r| r.contains(",optimal,")), "{table}");
    let plot = std::fs::read_to_string(&svg.0).expect("the SVG is written");
    assert!(
        plot.starts_with("<svg") || plot.starts_with("<?xml"),
        "{}",
        &plot[..80.min(plot.len())]
    );
}

#[test]
fn malformed_instance_files_exit_2_naming_the_file_and_the_key() {
    let good = "[params]\ntau_max = 3.0\n[time]\nduration = 5.0\nnodes = 50\n[start]\nq = [0.0]\nqdot = [0.0]\n\
                [end]\nq = [3.141592653589793]\nqdot = [0.0]\n";
    let cases = [
        (
            good.replace("nodes = 50\n", "nodes = 50\nspeed = 3\n"),
            "[time] speed",
        ),
        (
            good.replace("q = [0.0]\nqdot", "q = [0.0, 1.0]\nqdot"),
            "[start] q",
        ),
        (
            good.replace("duration = 5.0", "duration = nan"),
            "[time] duration",
        ),
        (
            good.replace("tau_max = 3.0", "length = 2"),
            "[params] length",
        ),
        (
            good.replace("[end]\nq = [3.141592653589793]", "[end]\nnose = [0, 1]"),
            "[end] nose",
        ),
    ];
    // The unmodified file solves.
    let f = TempFile::with_text("good.toml", good);
    let r = dmoc(&["solve", "pendulum", f.arg()]);
    assert_eq!(r.code, 0, "{}", r.describe());
    for (text, key) in cases {
        assert_ne!(text, good);
        let f = TempFile::with_text("bad.toml", &text);
        let r = dmoc(&["solve", "pendulum", f.arg()]);
        println!("{key}: {}", r.stderr.trim());
        assert_eq!(r.code, 2, "{}", r.describe());
        assert!(
            r.stderr.contains(f.arg()),
            "the file is named: {}",
            r.describe()
        );
        assert!(r.stderr.contains(key), "`{key}` is named: {}", r.describe());
    }
    // Well-formed, but the cart starts off its track (|x| ≤ 2).
    let f = TempFile::with_text(
        "off_track.toml",
        "[time]\nduration = 2.0\nnodes = 50\n[start]\nq = { x = 3.0, theta = 0.0 }\n\
         qdot = { x = 0.0, theta = 0.0 }\n[end]\nq = { x = 1.0, theta = 3.141592653589793 }\n",
    );
    let r = dmoc(&["solve", "cartpole", f.arg()]);
    println!("off the track: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("start `x`"), "{}", r.describe());

    let r = dmoc(&["solve", "pendulum", "/nonexistent/dmoc-instance.toml"]);
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("/nonexistent/dmoc-instance.toml"));
}

/// The pendulum swing-up with two iterations allowed: not enough, it ends at the iteration limit.
const PENDULUM_TWO_ITERATIONS: &str = "[time]\nduration = 5.0\nnodes = 50\n[start]\nq = [0.0]\nqdot = [0.0]\n\
     [end]\nq = [3.141592653589793]\nqdot = [0.0]\n[solver]\nmax_iterations = 2\n";

#[test]
fn a_solve_that_does_not_end_optimal_exits_1_and_still_writes_its_result() {
    let inst = TempFile::with_text("limit.toml", PENDULUM_TWO_ITERATIONS);
    let json = TempFile::new("R.json");
    let r = dmoc(&["solve", "pendulum", inst.arg(), "--out", json.arg()]);
    println!("max_iterations = 2: {}", r.stdout.trim());
    assert_eq!(r.code, 1, "{}", r.describe());
    let v = json.json();
    assert_eq!(v["status"], "iteration_limit");
    assert_eq!(num(&v, "iterations"), 2.0);
    matrix(&v, "q", 50, 1);

    // |tau| ≤ 0.01 N m cannot swing the pendulum up in 5 s: the work
    // ∫ τ θ̇ dt ≤ τ_max ∫ |θ̇| dt is far below the 2 m g l = 19.6 J needed.
    let json = TempFile::new("R.json");
    let r = dmoc(&[
        "solve",
        "pendulum",
        "--param",
        "tau_max=0.01",
        "--out",
        json.arg(),
    ]);
    println!("tau_max = 0.01: {}", r.stdout.trim());
    assert_eq!(r.code, 1, "{}", r.describe());
    let v = json.json();
    assert_ne!(v["status"], "optimal");
    assert!(num(&v, "primal_infeasibility") > 1.0);
}

#[test]
fn check_confirms_the_exact_derivatives() {
    let r = dmoc(&["check", "pendulum"]);
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    assert!(r.stdout.contains("pendulum"));
}

#[test]
fn fish_body_prints_the_constants_of_an_ellipsoid() {
    let r = dmoc(&["fish", "body", "--semi-axes", "4.105,0.399,0.851", "--json"]);
    assert_eq!(r.code, 0, "{}", r.describe());
    let v: Value = serde_json::from_str(&r.stdout).expect("JSON on stdout");
    let mass = num(&v, "mass");
    let m = numbers(&v["effective_mass"]);
    println!("mass {mass}, effective mass {m:?}");
    assert!((mass - 5.84).abs() < 0.005, "mass {mass}");
    assert_eq!(m.len(), 3);
    for (got, paper) in m.iter().zip([6.04, 17.3, 8.39]) {
        assert!(rel(*got, paper) < 0.005, "effective mass {got} vs {paper}");
    }
    let table = dmoc(&["fish", "body", "--semi-axes", "4.105,0.399,0.851"]);
    assert_eq!(table.code, 0, "{}", table.describe());
    assert!(!table.stdout.trim().is_empty());

    let r = dmoc(&["fish", "body", "--semi-axes", "1,2"]);
    println!("two semi-axes: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("semi-axes"), "{}", r.describe());
}

const FISH_KEYS: &[&str] = &[
    "status",
    "objective",
    "cost",
    "iterations",
    "h",
    "duration",
    "t",
    "q",
    "u",
    "final_qdot",
    "primal_infeasibility",
    "dual_infeasibility",
    "solve_seconds",
    "resolution",
    "passed_over",
];

#[test]
fn fish_strike_from_the_straight_line_guess_reaches_its_optimum() {
    let (json, svg) = (TempFile::new("R.json"), TempFile::new("P.svg"));
    let r = dmoc(&[
        "fish",
        "strike",
        "--multistart",
        "1",
        "--guess",
        "linear",
        "--repeat",
        "3",
        "--out",
        json.arg(),
        "--plot",
        svg.arg(),
    ]);
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    let v = json.json();
    has_keys(&v, FISH_KEYS);
    assert_eq!(v["status"], "optimal");
    matrix(&v, "q", 40, 6);
    matrix(&v, "u", 40, 6);
    assert_eq!(numbers(&v["t"]).len(), 40);
    assert_eq!(numbers(&v["final_qdot"]).len(), 6);
    assert!(rel(num(&v, "duration"), 0.6333) < 1e-12);
    assert!(rel(num(&v, "h"), 0.6333 / 39.0) < 1e-12);
    let objective = num(&v, "objective");
    println!("straight-line guess: objective {objective:.6}");
    assert!(rel(objective, 45055.7234) < 1e-6, "objective {objective}");
    assert!(rel(num(&v, "cost"), objective) < 1e-12);
    let plot = svg.read();
    assert!(
        plot.contains("<svg") && plot.contains("Euler angles"),
        "the plot"
    );
}

#[test]
fn fish_strike_by_default_reaches_the_best_known_optimum() {
    let json = TempFile::new("R.json");
    let r = dmoc(&["fish", "strike", "--out", json.arg()]);
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    let v = json.json();
    has_keys(&v, FISH_KEYS);
    assert_eq!(v["status"], "optimal");
    let cost = num(&v, "cost");
    println!("default multistart: cost {cost:.6}");
    assert!((cost - 43745.18).abs() < 0.01, "cost {cost}");
    // The resolution check refined it on 79 nodes: the same branch, 0.08 %
    // cheaper (second order: `dmoc fish validate` has 43708.91 at N = 80).
    let check = &v["resolution"];
    assert_eq!(check["resolved"], true, "{check}");
    assert_eq!(check["status"], "optimal", "{check}");
    assert_eq!(check["fine_nodes"], 79, "{check}");
    let change = num(check, "relative_change");
    assert!((-0.0009..-0.0007).contains(&change), "{check}");
    assert_eq!(numbers(&check["largest_change"]).len(), 6, "{check}");
    assert!(
        r.stdout
            .contains("resolution check: refined at N = 79, optimal after"),
        "{}",
        r.stdout
    );
    assert!(!r.stdout.contains("warning"), "{}", r.stdout);
    // Skipped on request.
    let r = dmoc(&[
        "fish",
        "strike",
        "--no-resolution-check",
        "--out",
        json.arg(),
    ]);
    assert_eq!(r.code, 0, "{}", r.describe());
    assert!(json.json()["resolution"].is_null());
    assert!(!r.stdout.contains("resolution check"), "{}", r.stdout);
}

#[test]
fn a_slow_refinement_that_keeps_its_objective_is_followed_to_its_verdict() {
    // A head-only strike of the wide spread (`wide_instance`, seed 37,
    // `4_nose`) whose optimum's refinement at 59 nodes has not converged
    // after the check's 25 iterations, with its objective within 2 %. It goes
    // on from there and converges two iterations later to an optimum 0.69 %
    // away: resolved, not a false alarm.
    let inst = TempFile::with_text(
        "slow.toml",
        "[body]\nsemi_axes = [4.673632456385525, 0.45471613974821, 0.9872117373763222]\n\
         [time]\nduration = 0.3794102673069475\nnodes = 30\n\
         [start]\nq = [0, 0, 0, -0.24497298004876147, -0.10240124492553598, 0.054289971311766105]\n\
         qdot = [3.777743749119582, -0.26976473363622855, -0.21807775757725745, \
         0.21450371697383808, 0, -0.2526937669287571]\n\
         [end]\nnose = [-0.6346428921146234, -0.3479965806771297, 2.9363532680975952]\n\
         [actuation]\nmode = \"full\"\n",
    );
    let json = TempFile::new("R.json");
    let r = dmoc(&[
        "fish",
        "strike",
        inst.arg(),
        "--multistart",
        "3",
        "--hops",
        "0",
        "--out",
        json.arg(),
    ]);
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    let v = json.json();
    assert_eq!(v["best_start"], "roll-", "{}", r.stdout);
    let check = &v["resolution"];
    assert_eq!(check["status"], "optimal", "{check}");
    assert_eq!(check["resolved"], true, "{check}");
    let iterations = num(check, "iterations");
    assert!(
        iterations > dmoc::resolution::CHECK_ITERATIONS as f64,
        "{check}"
    );
    let change = num(check, "relative_change");
    assert!(change.abs() < dmoc::resolution::RESOLVED_CHANGE, "{check}");
    assert!(!r.stdout.contains("does not carry"), "{}", r.stdout);
}

#[test]
fn prefer_resolved_reports_the_cheapest_resolved_optimum_and_what_it_passed_over() {
    // A head-only strike of the paper's spread (`spec_check.py --sweep
    // --seed 5101`, `5101_2_nose`): its cheapest optimum at N = 40 swings
    // roll and yaw by 2.2 rad in one step and does not carry to 79 nodes.
    let inst = TempFile::with_text(
        "nose.toml",
        "[body]\nsemi_axes = [4.967728659851029, 0.34731720592306814, 0.707336566013988]\n\
         [time]\nduration = 0.8950091965691076\nnodes = 40\n\
         [start]\nq = [0, 0, 0, -0.05397632127857252, 0.11701818522100021, -0.15194506017603127]\n\
         qdot = [7.004830050717402, -0.6844562709205328, -1.2920827994882111, 0, 0, 0]\n\
         [end]\nnose = [1.8506319503605484, -0.5771821290295454, 1.3215177256406383]\n",
    );
    let json = TempFile::new("R.json");
    let args = |prefer: bool| {
        let mut a = vec![
            "fish",
            "strike",
            inst.arg(),
            "--multistart",
            "1",
            "--hops",
            "0",
            "--out",
            json.arg(),
        ];
        if prefer {
            a.push("--prefer-resolved");
        }
        a
    };
    // By default the cheapest optimum is reported, with the check's warning.
    let r = dmoc(&args(false));
    assert_eq!(r.code, 0, "{}", r.describe());
    let plain = json.json();
    assert_eq!(plain["resolution"]["resolved"], false, "{}", r.stdout);
    assert!(plain["passed_over"].is_null());
    let cheapest = num(&plain, "objective");
    // With --prefer-resolved the next-cheapest distinct optimum, resolved.
    let r = dmoc(&args(true));
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    let v = json.json();
    has_keys(&v, FISH_KEYS);
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["resolution"]["resolved"], true, "{}", v["resolution"]);
    let passed = &v["passed_over"];
    assert_eq!(num(passed, "objective"), cheapest, "{passed}");
    assert_eq!(passed["start"], plain["best_start"], "{passed}");
    assert_eq!(passed["resolution"]["resolved"], false, "{passed}");
    assert_ne!(v["best_start"], passed["start"]);
    let objective = num(&v, "objective");
    assert!(objective > cheapest, "{objective} vs {cheapest}");
    // The reported optimum is one the starts reached, and the flags follow it.
    let starts = v["starts"].as_array().unwrap();
    let reached: Vec<&Value> = starts
        .iter()
        .filter(|s| s["reached_best"] == true)
        .collect();
    assert_eq!(reached.len() as f64, num(&v, "reached_best"));
    assert!(
        reached
            .iter()
            .all(|s| rel(num(s, "objective"), objective) < 1e-6)
    );
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings[0].contains("is under-resolved") && warnings[0].contains("cheapest resolved"),
        "{warnings:?}"
    );
    // The passed-over optimum's own warnings went with it.
    assert!(
        !warnings
            .iter()
            .any(|w| w.contains("single step") || w.contains("does not carry")),
        "{warnings:?}"
    );
    assert!(r.stdout.contains("passed over: "), "{}", r.stdout);
    // It needs the check.
    let r = dmoc(&[
        "fish",
        "strike",
        "--prefer-resolved",
        "--no-resolution-check",
    ]);
    assert_eq!(r.code, 2, "{}", r.describe());
}

#[test]
fn fish_strike_rejects_a_body_with_a_negative_semi_axis() {
    let inst = TempFile::with_text(
        "fish.toml",
        "[body]\nsemi_axes = [1, -1, 1]\n[time]\nduration = 0.6333\nnodes = 40\n\
         [start]\nq = [0.0, 0.0, 0.0, 0.0, 0.15, 0.0]\n\
         qdot = [9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0]\n\
         [end]\nq = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]\n",
    );
    let json = TempFile::new("R.json");
    let r = dmoc(&["fish", "strike", inst.arg(), "--out", json.arg()]);
    println!("negative semi-axis: {}", r.stderr.trim());
    assert_eq!(r.code, 2, "{}", r.describe());
    assert!(r.stderr.contains("[body] semi_axes"), "{}", r.describe());
    assert!(r.stderr.contains(inst.arg()), "{}", r.describe());
    assert!(!json.exists(), "no result for bad input");
    // The same file with a valid body solves.
    let ok = TempFile::with_text(
        "fish.toml",
        &inst.read().replace("[1, -1, 1]", "[4.105, 0.399, 0.851]"),
    );
    let r = dmoc(&[
        "fish",
        "strike",
        ok.arg(),
        "--multistart",
        "1",
        "--guess",
        "linear",
    ]);
    assert_eq!(r.code, 0, "{}", r.describe());
}

#[test]
fn fish_strike_moves_a_free_duration_guess_into_its_bounds_and_warns() {
    // The reference data, time-free, with the guess 0.6333 s above T_max = 0.5 s.
    let inst = TempFile::with_text(
        "fish.toml",
        "[body]\nsemi_axes = [4.105, 0.399, 0.851]\n\
         [time]\nduration = 0.6333\nnodes = 20\nfree = true\ntime_weight = 1.0e5\n\
         duration_bounds = [0.2, 0.5]\n\
         [start]\nq = [0.0, 0.0, 0.0, 0.0, 0.15, 0.0]\n\
         qdot = [9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0]\n\
         [end]\nq = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]\n",
    );
    let json = TempFile::new("R.json");
    let r = dmoc(&[
        "fish",
        "strike",
        inst.arg(),
        "--multistart",
        "1",
        "--guess",
        "linear",
        "--out",
        json.arg(),
    ]);
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    let said = format!(
        "{}: [time] duration: the initial duration 0.6333 s",
        inst.arg()
    );
    assert!(
        r.stdout.contains(&format!("warning: {said}")),
        "{}",
        r.describe()
    );
    let v = json.json();
    assert_eq!(v["status"], "optimal");
    let warnings = v["warnings"].as_array().expect("warnings in the JSON");
    assert!(
        warnings[0].as_str().is_some_and(|w| w.starts_with(&said)),
        "{warnings:?}"
    );
    let duration = num(&v, "duration");
    assert!(
        (0.2..=0.5 + 1e-12).contains(&duration),
        "duration {duration}"
    );
}

#[test]
fn fish_strike_on_a_fine_grid_continues_from_the_coarse_multistart() {
    let r = dmoc(&["fish", "strike", "--nodes", "80"]);
    println!("{}", r.stdout.trim());
    assert_eq!(r.code, 0, "{}", r.describe());
    assert!(r.stdout.contains("N = 80"), "{}", r.describe());
    // The refinements carry the names of their coarse starts: of the first
    // start that reached the coarse optimum (the quadratic guess), not of a
    // basin hop that only repeated it.
    assert!(
        r.stdout.contains("quadratic (N = 40)") && r.stdout.contains("hop round 2 (coarse grid)"),
        "{}",
        r.describe()
    );
    assert!(!r.stdout.contains("hop-"), "{}", r.describe());
    let plain = dmoc(&["fish", "strike", "--nodes", "80", "--no-continuation"]);
    assert_eq!(plain.code, 0, "{}", plain.describe());
    assert!(!plain.stdout.contains("(N = 40)"), "{}", plain.describe());
    // Both reach the same optimum.
    let cost = |s: &str| -> f64 {
        let rest = s.split("C_d = ").nth(1).expect("a cost line");
        rest.split_whitespace()
            .next()
            .expect("a cost")
            .parse()
            .expect("a number")
    };
    let (a, b) = (cost(&r.stdout), cost(&plain.stdout));
    assert!(rel(a, b) < 1e-6, "continued {a}, plain {b}");
}
