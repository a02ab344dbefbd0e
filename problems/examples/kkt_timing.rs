use dmoc_core::nlp::{Nlp, Request};
use dmoc_core::sqp::kkt::{InertiaSettings, Kkt, RowRole};
use dmoc_core::system::Problem;
use dmoc_core::transcription::{Dmoc, Guess, Spec};
use dmoc_problems::fish::FishStrike;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(40);
    let sys = FishStrike::with_params(&[]).unwrap();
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
    let x = nlp.guess(Guess::Quadratic, None);
    let st = nlp.structure();
    let (nv, nc) = (nlp.num_variables(), nlp.num_constraints());
    let mut jac = vec![0.0; st.jacobian_len()];
    let mut hess = vec![0.0; st.hessian_len()];
    let lam = vec![0.1; nc];
    let reps = if std::env::var("EVAL_ONLY").is_ok() {
        20000
    } else {
        2000
    };
    let t = std::time::Instant::now();
    for _ in 0..reps / 10 {
        nlp.eval(
            &x,
            Request {
                jacobian: Some(&mut jac),
                hessian: Some((1.0, &lam, &mut hess)),
                ..Default::default()
            },
        )
        .unwrap();
    }
    println!(
        "eval J+H: {:.1} µs",
        t.elapsed().as_secs_f64() * 1e6 / (reps / 10) as f64
    );
    if std::env::var("EVAL_ONLY").is_ok() {
        return;
    }
    let t = std::time::Instant::now();
    let mut kkt = Kkt::new(nv, nc, &st).unwrap();
    println!(
        "symbolic: {:.1} µs, dim {} nnz {}",
        t.elapsed().as_secs_f64() * 1e6,
        nv + nc,
        kkt.pattern().nnz()
    );
    let roles: Vec<RowRole> = (0..nv + nc).map(|_| RowRole::Active).collect();
    let t = std::time::Instant::now();
    let mut reg = None;
    for _ in 0..reps {
        kkt.assemble(&hess, &jac, &roles);
        reg = Some(
            kkt.factor_with_inertia_control(&InertiaSettings::default())
                .unwrap(),
        );
    }
    println!(
        "assemble+factor: {:.1} µs ({:?})",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64,
        reg.unwrap()
    );
    let mut b = vec![1.0; nv + nc];
    let t = std::time::Instant::now();
    for _ in 0..reps {
        kkt.solve(&mut b, 1);
    }
    println!(
        "solve+refine: {:.1} µs",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64
    );
}
