//! `dmoc-core`: discrete mechanics with exact derivatives, the DMOC
//! transcription, a sparse SQP solver, and integrators.
//!
//! Reading order: [`scalar`] (the number type of problem files), [`jet`]
//! (exact derivatives in the smallest dual space), [`system`] (the trait a
//! problem file implements), [`lagrangian`] and [`discrete_lagrangian`] (the
//! mechanics), [`transcription::dmoc`] (the discrete Lagrange–d'Alembert equations).

// Index loops mirror the equations (`for i in 0..n { … q[i] … v[i] }`) and
// stage kernels take the maths' arguments one by one.
#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]

pub mod basin_hopping;
pub mod continuation;
pub mod discrete_lagrangian;
pub mod fd_check;
pub mod forces;
pub mod in_units;
pub mod instance;
pub mod integrator;
pub mod jet;
pub mod lagrangian;
pub mod multistart;
pub mod nlp;
pub mod ocp;
pub mod plot;
pub mod random;
pub mod resolution;
pub mod rotation;
pub mod scalar;
pub mod sqp;
pub mod sym_dual;
pub mod system;
pub mod transcription;

pub use nalgebra;
pub use scalar::{Dual, Real};
pub use system::{Problem, ProblemError, System, SystemInfo};

/// Declares a problem file: a mechanical system, its controls, cost and constraints.
///
/// See the crate `dmoc` for the full grammar. A pendulum:
///
/// ```
/// dmoc_core::problem! {
///     /// A pendulum swung up by a bounded torque.
///     pub Pendulum {
///         params { m = 1.0, l = 1.0, g = 9.81, tau_max = 2.0 }
///         coords { theta }
///         controls { tau }
///         lagrangian { 0.5 * m * l * l * qd.theta * qd.theta + m * g * l * q.theta.cos() }
///         forces { theta: u.tau }
///         cost { u.tau * u.tau }
///         constraints { -tau_max <= u.tau <= tau_max }
///     }
/// }
/// ```
#[macro_export]
macro_rules! problem {
    ($($tt:tt)*) => {
        $crate::__private::problem_impl! { [$crate] $($tt)* }
    };
}

#[doc(hidden)]
pub mod __private {
    pub use dmoc_macros::problem_impl;

    use crate::scalar::{Dual, Real};

    /// Conversion of a `mass_matrix` body to `[[Real<D>; N]; N]`.
    pub trait IntoSquare<D: Dual, const N: usize> {
        /// The matrix as nested arrays.
        fn into_square(self) -> [[Real<D>; N]; N];
    }

    /// Conversion of an `input_matrix` body to `[[Real<D>; M]; N]`.
    pub trait IntoMatrix<D: Dual, const N: usize, const M: usize> {
        /// The matrix as nested arrays (N rows of M).
        fn into_matrix(self) -> [[Real<D>; M]; N];
    }

    /// Already the matrix: returned as it is (a mass matrix of hyper-dual
    /// numbers is kilobytes; mapping it entry by entry copied it whole).
    impl<D: Dual, const N: usize, const M: usize> IntoMatrix<D, N, M> for [[Real<D>; M]; N] {
        #[inline(always)]
        fn into_matrix(self) -> [[Real<D>; M]; N] {
            self
        }
    }

    /// A constant matrix.
    impl<D: Dual, const N: usize, const M: usize> IntoMatrix<D, N, M> for [[f64; M]; N] {
        fn into_matrix(self) -> [[Real<D>; M]; N] {
            self.map(|row| row.map(Real::constant))
        }
    }

    impl<D: Dual, const N: usize, const M: usize> IntoMatrix<D, N, M>
        for nalgebra::SMatrix<Real<D>, N, M>
    {
        fn into_matrix(self) -> [[Real<D>; M]; N] {
            std::array::from_fn(|i| std::array::from_fn(|j| self[(i, j)]))
        }
    }

    impl<D: Dual, E: Into<Real<D>> + Copy, const N: usize> IntoSquare<D, N> for [[E; N]; N] {
        fn into_square(self) -> [[Real<D>; N]; N] {
            self.map(|row| row.map(Into::into))
        }
    }

    impl<D: Dual, const N: usize> IntoSquare<D, N> for nalgebra::SMatrix<Real<D>, N, N> {
        fn into_square(self) -> [[Real<D>; N]; N] {
            std::array::from_fn(|i| std::array::from_fn(|j| self[(i, j)]))
        }
    }
}
