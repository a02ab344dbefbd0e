//! Strikes without a body force: what the conserved linear momentum rules out.
//!
//! With `F1 = F2 = F3 = 0` (a mask that frees torques only) nothing acts on
//! the centre `b`: `Q_b = R F = 0` (spec §3), and `L` does not depend on `b`.
//! Then the lab-frame linear momentum `P = R M Rᵀ ḃ` is conserved — exactly,
//! by the discrete equations themselves. `L_d` depends on `b` only through
//! the midpoint velocity `(b_{n+1} − b_n)/h`, so the `b`-rows of `D1 L_d` and
//! `D2 L_d` are `−P_n` and `P_{n−1}`, with `P_n = R̄_n M R̄_nᵀ (b_{n+1} − b_n)/h`
//! at the midpoint angles; (A13) reads `P_{n−1} = P_n`, (A14) `P_0 = p_I` with
//! `p_I = R(q_I) M R(q_I)ᵀ ḃ_I`, and (A15), when the final velocity is
//! prescribed, `p(q_F, q̇_F)_b = P_{N−2}`. Every step therefore moves the centre by
//! `h R̄ M⁻¹ R̄ᵀ p_I`, whatever the rotation, and over the duration `T` the
//! displacement `d = b_F − b_I` obeys
//!
//! ```text
//! T |p_I|² / M_max ≤ d · p_I ≤ T |p_I|² / M_min     (Rayleigh quotients of M⁻¹)
//! |d| ≤ T |p_I| / M_min                              (the norm of M⁻¹)
//! ```
//!
//! with `M_min`, `M_max` the smallest and largest effective masses. A
//! head-only target `s_F` leaves `b_F = s_F − R_F (l1, 0, 0)ᵀ` on the sphere
//! of radius `l1` around it; a time-free strike has `T` anywhere in its
//! bounds. Boundary data that break one of these conditions cannot be met by
//! any trajectory, discrete or continuous: [`check`] says so, with the numbers,
//! before a solve that could only end `locally_infeasible` after many
//! iterations (28 starts and 17 s on a torque-only strike whose target lies
//! behind the fish).
//!
//! What does not live here: strikes with a force control (no conservation
//! law constrains them), and the solve.

use nalgebra::Vector3;

use super::instance::{FishInstance, Variant};
use super::validation::rotation;

/// Relative margin by which a condition must fail before the strike is
/// declared impossible: data within round-off of the boundary of the
/// reachable set go to the solver.
const MARGIN: f64 = 1e-6;

/// Checks the necessary conditions of the module header on a strike whose
/// actuation frees no body force; `Err` says which data break which
/// condition. Strikes with a force control always pass.
pub fn check(inst: &FishInstance) -> Result<(), String> {
    if inst.actuation.mask[..3].iter().any(|free| *free) {
        return Ok(());
    }
    let s = &inst.spec;
    let m = inst.body.effective_mass;
    let (m_min, m_max) = (
        m.iter().copied().fold(f64::INFINITY, f64::min),
        m.iter().copied().fold(0.0, f64::max),
    );
    let momentum = |q: &[f64], qdot: &[f64]| -> Vector3<f64> {
        let r = rotation([q[3], q[4], q[5]]);
        let v = r.transpose() * Vector3::new(qdot[0], qdot[1], qdot[2]);
        r * Vector3::new(m[0] * v[0], m[1] * v[1], m[2] * v[2])
    };
    let p = momentum(&s.start_q, &s.start_qdot);
    let b_i = Vector3::new(s.start_q[0], s.start_q[1], s.start_q[2]);
    let (t_lo, t_hi) = match s.free_time {
        Some(ft) => (ft.min_duration, ft.max_duration),
        None => (s.duration, s.duration),
    };
    let why = "[actuation] frees no body force (F1 = F2 = F3 = 0), so the lab-frame linear momentum \
               P = R M Rᵀ ḃ keeps its [start] value";
    let pp = p.norm_squared();
    // `d` ranges over the sphere of radius `radius` around `centre`.
    let (centre, radius, end_key) = match inst.variant {
        Variant::HeadOnly => {
            let (_, target) = s
                .end_outputs
                .first()
                .ok_or("a head-only strike needs its nose target")?;
            (
                Vector3::new(target[0], target[1], target[2]) - b_i,
                inst.body.semi_axes[0],
                "[end] nose",
            )
        }
        _ => {
            let b_f: Vec<f64> = s.end_q[..3].iter().map(|v| v.unwrap_or(f64::NAN)).collect();
            (Vector3::new(b_f[0], b_f[1], b_f[2]) - b_i, 0.0, "[end] q")
        }
    };
    let p_norm = pp.sqrt();
    let along = centre.dot(&p);
    let (lo, hi) = (along - radius * p_norm, along + radius * p_norm);
    let (need_lo, need_hi) = (t_lo * pp / m_max, t_hi * pp / m_min);
    let scale = MARGIN * (need_hi + along.abs() + radius * p_norm) + f64::MIN_POSITIVE;
    let duration = if t_lo == t_hi {
        format!("T = {t_lo} s")
    } else {
        format!("T in [{t_lo}, {t_hi}] s")
    };
    if hi < need_lo - scale || lo > need_hi + scale {
        return Err(format!(
            "{why} = ({:.6}, {:.6}, {:.6}) g cm/s; every step then moves the centre by h R M⁻¹ Rᵀ P, so over \
             {duration} its displacement d along P has d·P in [{need_lo:.6}, {need_hi:.6}] g cm²/s \
             (T |P|²/M_max to T |P|²/M_min), but {end_key} asks for d·P = {}",
            p[0],
            p[1],
            p[2],
            if radius > 0.0 {
                format!("{lo:.6} to {hi:.6} g cm²/s (nose target ± l1)")
            } else {
                format!("{along:.6} g cm²/s")
            }
        ));
    }
    let reach = t_hi * p_norm / m_min;
    let nearest = (centre.norm() - radius).max(0.0);
    if nearest > reach + MARGIN * (reach + centre.norm()) + f64::MIN_POSITIVE {
        return Err(format!(
            "{why}, |P| = {p_norm:.6} g cm/s; the centre then moves at most |P|/M_min = {:.6} cm/s, \
             {reach:.6} cm over {duration}, but {end_key} is {nearest:.6} cm away",
            p_norm / m_min
        ));
    }
    // (A15): the prescribed final velocity has the same momentum.
    if s.end_qdot.iter().all(Option::is_some) {
        let qdot_f: Vec<f64> = s.end_qdot.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        let v_f = Vector3::new(qdot_f[0], qdot_f[1], qdot_f[2]);
        match inst.variant {
            Variant::HeadOnly => {
                // The final orientation is free: only |P_F| is bounded.
                let (lo, hi) = (m_min * v_f.norm(), m_max * v_f.norm());
                if p_norm < lo - MARGIN * hi || p_norm > hi + MARGIN * hi + f64::MIN_POSITIVE {
                    return Err(format!(
                        "{why}, |P| = {p_norm:.6} g cm/s; the prescribed [end] qdot has |ḃ_F| = {:.6} cm/s, \
                         whose momentum |P_F| lies in [{lo:.6}, {hi:.6}] g cm/s for any final orientation",
                        v_f.norm()
                    ));
                }
            }
            _ => {
                let q_f: Vec<f64> = s.end_q.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
                let p_f = momentum(&q_f, &qdot_f);
                if (p_f - p).norm() > MARGIN * (p_norm + p_f.norm()) + f64::MIN_POSITIVE {
                    return Err(format!(
                        "{why} = ({:.6}, {:.6}, {:.6}) g cm/s, and (A15) asks the same of the end, but \
                         [end] q and qdot give P_F = ({:.6}, {:.6}, {:.6}) g cm/s",
                        p[0], p[1], p[2], p_f[0], p_f[1], p_f[2]
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fish::instance::{REFERENCE_INSTANCE, parse};

    fn torques_only(end: &str) -> FishInstance {
        let text = REFERENCE_INSTANCE
            .replace("q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]", end)
            .replace(
                "mode = \"full\"",
                "mask = [false, false, false, true, true, true]",
            );
        parse(&text, "test").expect("a valid instance")
    }

    #[test]
    fn a_strike_with_a_force_control_always_passes() {
        let inst = parse(REFERENCE_INSTANCE, "reference").unwrap();
        assert_eq!(check(&inst), Ok(()));
    }

    #[test]
    fn a_target_behind_a_fish_without_forces_is_impossible_and_the_error_says_why() {
        let e = check(&torques_only("q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]")).unwrap_err();
        assert!(
            e.contains("[actuation]") && e.contains("[end] q") && e.contains("d·P"),
            "{e}"
        );
    }

    #[test]
    fn a_head_only_target_behind_is_impossible_and_one_ahead_passes() {
        let nose = |s: &str| torques_only(&format!("nose = {s}"));
        let e = check(&nose("[-3.0, 1.5, 1.0]")).unwrap_err();
        assert!(e.contains("[end] nose") && e.contains("± l1"), "{e}");
        assert_eq!(check(&nose("[9.0, 0.5, -0.5]")), Ok(()));
    }

    #[test]
    fn a_fish_at_rest_without_forces_cannot_move_its_centre() {
        let mut inst = torques_only("q = [0.5, 0.0, 0.0, 0.3, 0.1, 0.4]");
        inst.spec.start_qdot = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let e = check(&inst).unwrap_err();
        assert!(e.contains("at most") && e.contains("[end] q"), "{e}");
        inst.spec.end_q = vec![
            Some(0.0),
            Some(0.0),
            Some(0.0),
            Some(0.3),
            Some(0.1),
            Some(0.4),
        ];
        assert_eq!(check(&inst), Ok(()));
    }

    #[test]
    fn a_prescribed_final_velocity_must_carry_the_start_momentum() {
        let mut inst = torques_only("q = [5.0, 0.5, -0.5, 0.0, 0.15, 0.0]");
        // The start's orientation and velocity at the end: the same momentum.
        inst.spec.end_qdot = inst.spec.start_qdot.iter().map(|v| Some(*v)).collect();
        assert_eq!(check(&inst), Ok(()));
        inst.spec.end_qdot[0] = Some(5.0);
        let e = check(&inst).unwrap_err();
        assert!(e.contains("(A15)"), "{e}");
    }

    #[test]
    fn a_target_ahead_of_a_fish_without_forces_passes() {
        assert_eq!(
            check(&torques_only("q = [5.0, 0.5, -0.5, 0.3, 0.1, 0.4]")),
            Ok(())
        );
    }
}
