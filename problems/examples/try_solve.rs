use dmoc_core::sqp::{Settings, Start, solve};
use dmoc_core::system::Problem;
use dmoc_core::transcription::{Dmoc, Guess, Spec};
use dmoc_problems::fish::FishStrike;
use dmoc_problems::{CartPole, Pendulum};

fn main() {
    let which = std::env::args().nth(1).unwrap_or("pendulum".into());
    let verbose = true;
    match which.as_str() {
        "pendulum" => {
            let tm: f64 = std::env::args()
                .nth(2)
                .map(|s| s.parse().unwrap())
                .unwrap_or(2.0);
            let sys = Pendulum::with_params(&[("tau_max".into(), tm)]).unwrap();
            let spec = Spec {
                nodes: 50,
                duration: 5.0,
                free_time: None,
                start_q: vec![0.0],
                start_qdot: vec![0.0],
                end_q: vec![Some(std::f64::consts::PI)],
                end_qdot: vec![Some(0.0)],
                end_outputs: vec![],
                fixed_controls: vec![None],
            };
            let mut nlp = Dmoc::new(&sys, spec).unwrap();
            let x0 = nlp.guess(Guess::Linear, None);
            let r = solve(
                &mut nlp,
                &Start::cold(x0),
                &Settings {
                    verbose,
                    ..Default::default()
                },
            )
            .unwrap();
            println!("{} {} {}", r.status, r.objective, r.iterations);
        }
        "cartpole" => {
            let sys = CartPole::with_params(&[]).unwrap();
            let spec = Spec {
                nodes: 50,
                duration: 2.0,
                free_time: None,
                start_q: vec![0.0, 0.0],
                start_qdot: vec![0.0, 0.0],
                end_q: vec![Some(1.0), Some(std::f64::consts::PI)],
                end_qdot: vec![Some(0.0), Some(0.0)],
                end_outputs: vec![],
                fixed_controls: vec![None],
            };
            let mut nlp = Dmoc::new(&sys, spec).unwrap();
            let x0 = nlp.guess(Guess::Linear, None);
            let r = solve(
                &mut nlp,
                &Start::cold(x0),
                &Settings {
                    verbose,
                    ..Default::default()
                },
            )
            .unwrap();
            println!("{} {} {}", r.status, r.objective, r.iterations);
        }
        _ => {
            let sys = FishStrike::with_params(&[]).unwrap();
            let n: usize = std::env::args()
                .nth(2)
                .map(|s| s.parse().unwrap())
                .unwrap_or(40);
            let spec = Spec {
                nodes: n,
                duration: 0.6333,
                free_time: None,
                start_q: vec![0.0, 0.0, 0.0, 0.0, 0.15, 0.0],
                start_qdot: vec![9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0],
                end_q: [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]
                    .iter()
                    .map(|v| Some(*v))
                    .collect(),
                end_qdot: vec![None; 6],
                end_outputs: vec![],
                fixed_controls: vec![None; 6],
            };
            let mut nlp = Dmoc::new(&sys, spec).unwrap();
            let x0 = nlp.guess(
                if which == "fishq" {
                    Guess::Quadratic
                } else {
                    Guess::Linear
                },
                None,
            );
            let r = solve(
                &mut nlp,
                &Start::cold(x0.clone()),
                &Settings {
                    verbose,
                    ..Default::default()
                },
            )
            .unwrap();
            println!(
                "{} {:.6} {} {:.3} ms",
                r.status,
                r.objective,
                r.iterations,
                r.solve_seconds * 1e3
            );
            let t = std::time::Instant::now();
            let reps = 20;
            for _ in 0..reps {
                let _ = solve(&mut nlp, &Start::cold(x0.clone()), &Settings::default()).unwrap();
            }
            println!(
                "mean {:.3} ms",
                t.elapsed().as_secs_f64() * 1e3 / reps as f64
            );
        }
    }
}
