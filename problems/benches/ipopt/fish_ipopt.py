"""Independent CasADi + IPOPT reference for the dmoc fish-strike problem.

This script states the fish-strike optimal control problem exactly as
``shared/spec/fish-strike.md`` does (sections 1-4 and the reference instance
of section 7), solves it with IPOPT through CasADi, and optionally runs the
``dmoc`` binary on the same instances to compare times and objectives.

Units: centimetre, gram, second, radian.

Formulation choices left to the implementation:

* Unknowns are ``q_n`` and ``u_n`` at every node, stacked node by node as
  ``(q_0, u_0, q_1, u_1, ...)``.  The boundary configurations ``q_0 = q_I``
  and ``q_{N-1} = q_F`` are imposed as *variable bounds* (``lbx == ubx``);
  IPOPT's default ``fixed_variable_treatment = make_parameter`` removes those
  twelve variables from the problem it solves.
* The pitch bound ``|theta_n| <= 84 deg`` is a variable bound at every node.
* Constraints: (A14) first, then (A13) for ``n = 1 .. N-2``: ``6 (N-1)``
  equalities.  The final velocity is free, so (A15) is not imposed; it is
  used afterwards to recover the final momentum and velocity.

With ``--instance FILE.toml`` (dmoc's instance schema) the script states the
variants of spec section 5 as well: an actuation mask fixes the unactuated
controls at zero by bounds; the head-only terminal replaces ``q_{N-1} = q_F``
by three equalities ``b_{N-1} + R_{N-1} (l1, 0, 0)^T = s_F``; a prescribed
final velocity adds (A15) as six equalities; a free duration makes ``h`` an
unknown with ``T_min <= (N-1) h <= T_max`` and adds ``w_T (N-1) h`` to the
objective.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

# ---------------------------------------------------------------------------
# Section 1: body and fluid
# ---------------------------------------------------------------------------


def carlson_rd(x: float, y: float, z: float, rtol: float = 1e-16) -> float:
    """Carlson's symmetric elliptic integral of the second kind R_D(x, y, z).

    ``R_D(x, y, z) = 3/2 * int_0^inf dt / ((t + z) sqrt((t+x)(t+y)(t+z)))``,
    computed by the duplication theorem followed by the fifth-order Taylor
    series (Carlson 1995, Numer. Algorithms 10, algorithm for R_D; DLMF
    19.36.2).  Requires ``x, y >= 0`` with at most one of them zero and
    ``z > 0``.
    """
    if min(x, y) < 0 or z <= 0 or x + y == 0:
        raise ValueError("carlson_rd needs x, y >= 0 (not both 0) and z > 0")
    x0, y0 = x, y
    a0 = (x + y + 3.0 * z) / 5.0
    a = a0
    q = (rtol / 4.0) ** (-1.0 / 6.0) * max(abs(a0 - x), abs(a0 - y), abs(a0 - z))
    total = 0.0
    fac = 1.0  # 4^-m
    while fac * q >= abs(a):
        sx, sy, sz = math.sqrt(x), math.sqrt(y), math.sqrt(z)
        lam = sx * sy + sx * sz + sy * sz
        total += fac / (sz * (z + lam))
        fac *= 0.25
        x, y, z, a = (x + lam) / 4.0, (y + lam) / 4.0, (z + lam) / 4.0, (a + lam) / 4.0
    xx = (a0 - x0) * fac / a
    yy = (a0 - y0) * fac / a
    zz = -(xx + yy) / 3.0
    e2 = xx * yy - 6.0 * zz * zz
    e3 = (3.0 * xx * yy - 8.0 * zz * zz) * zz
    e4 = 3.0 * (xx * yy - zz * zz) * zz * zz
    e5 = xx * yy * zz**3
    series = (
        1.0
        - 3.0 / 14.0 * e2
        + 1.0 / 6.0 * e3
        + 9.0 / 88.0 * e2 * e2
        - 3.0 / 22.0 * e4
        - 9.0 / 52.0 * e2 * e3
        + 3.0 / 26.0 * e5
    )
    return fac * a**-1.5 * series + 3.0 * total


@dataclass
class Body:
    """Ellipsoid body in an ideal fluid: every quantity of spec section 1."""

    l: np.ndarray  # semi-axes (l1, l2, l3), cm
    rho: float = 1.0  # g / cm^3, body and fluid
    m: float = 0.0  # body mass, g
    lamb: np.ndarray = field(default_factory=lambda: np.zeros(3))  # alpha0, beta0, gamma0
    ma: np.ndarray = field(default_factory=lambda: np.zeros(3))  # added masses
    Ja: np.ndarray = field(default_factory=lambda: np.zeros(3))  # added moments
    Jb: np.ndarray = field(default_factory=lambda: np.zeros(3))  # body moments
    M: np.ndarray = field(default_factory=lambda: np.zeros(3))  # diag of effective mass
    J: np.ndarray = field(default_factory=lambda: np.zeros(3))  # diag of effective inertia
    a: np.ndarray = field(default_factory=lambda: np.zeros(3))  # cost scalings a_i

    @classmethod
    def from_semi_axes(cls, l, rho: float = 1.0) -> "Body":
        """Compute m, Lamb's coefficients, added masses/moments, M, J and a."""
        l = np.asarray(l, dtype=float)
        l1, l2, l3 = l
        s = l * l  # squared semi-axes
        m = rho * 4.0 / 3.0 * math.pi * l1 * l2 * l3
        # alpha0 = (2/3) l1 l2 l3 R_D(l2^2, l3^2, l1^2), and cyclically.
        lamb = np.array(
            [
                2.0 / 3.0 * l1 * l2 * l3 * carlson_rd(s[(i + 1) % 3], s[(i + 2) % 3], s[i])
                for i in range(3)
            ]
        )
        ma = lamb / (2.0 - lamb) * m
        Ja = np.empty(3)
        for i in range(3):
            # Ja1 uses (l2, l3) and (beta0, gamma0); cycle (1,2,3) -> (2,3,1).
            j, k = (i + 1) % 3, (i + 2) % 3
            d = s[j] - s[k]
            Ja[i] = (
                (m / 5.0)
                * d
                * d
                * (lamb[k] - lamb[j])
                / (2.0 * d + (s[j] + s[k]) * (lamb[j] - lamb[k]))
            )
        Jb = m / 5.0 * np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
        M = m + ma
        J = Jb + Ja
        a = np.sqrt(m / J)
        return cls(l=l, rho=rho, m=m, lamb=lamb, ma=ma, Ja=Ja, Jb=Jb, M=M, J=J, a=a)

    def describe(self) -> str:
        """Human-readable summary, with the paper's reference values."""
        f = lambda v: "(" + ", ".join(f"{x:.6g}" for x in v) + ")"  # noqa: E731
        return "\n".join(
            [
                f"  semi-axes l            = {f(self.l)} cm",
                f"  m                      = {self.m:.6g} g            (paper: 5.84)",
                f"  alpha0, beta0, gamma0  = {f(self.lamb)}  (sum {self.lamb.sum():.15g}, must be 2)",
                f"  added masses ma        = {f(self.ma)} g",
                f"  added moments Ja       = {f(self.Ja)} g cm^2",
                f"  body moments Jb        = {f(self.Jb)} g cm^2",
                f"  M = diag(m + ma)       = {f(self.M)} g      (paper: 6.04, 17.31, 8.39)",
                f"  J = diag(Jb + Ja)      = {f(self.J)} g cm^2 (paper: 1.57, 27.78, 54.11)",
                f"  a = sqrt(m / J)        = {f(self.a)} 1/cm",
            ]
        )


# ---------------------------------------------------------------------------
# Section 2: configuration and kinematics;  section 3: continuous mechanics
# ---------------------------------------------------------------------------


def rotation(eta):
    """R = Rx(phi) Ry(theta) Rz(psi), exactly (A1); maps body to lab vectors."""
    phi, theta, psi = eta[0], eta[1], eta[2]
    cf, sf = ca.cos(phi), ca.sin(phi)
    ct, st = ca.cos(theta), ca.sin(theta)
    cp, sp = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(ct * cp, -ct * sp, st),
        ca.horzcat(cf * sp + sf * st * cp, cf * cp - sf * st * sp, -sf * ct),
        ca.horzcat(sf * sp - cf * st * cp, sf * cp + cf * st * sp, cf * ct),
    )


def W(eta):
    """Angular-velocity map (A2): omega = W(eta) eta_dot."""
    theta, psi = eta[1], eta[2]
    ct, st = ca.cos(theta), ca.sin(theta)
    cp, sp = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(ct * cp, sp, 0),
        ca.horzcat(-ct * sp, cp, 0),
        ca.horzcat(st, 0, 1),
    )


def body_velocities(q, qdot):
    """Body-frame velocities (2.4): v = R^T b_dot, omega = W(eta) eta_dot."""
    v = rotation(q[3:6]).T @ qdot[0:3]
    omega = W(q[3:6]) @ qdot[3:6]
    return v, omega


def L(body: Body, q, qdot):
    """Lagrangian (A3): L = 1/2 v^T M v + 1/2 omega^T J omega."""
    v, omega = body_velocities(q, qdot)
    return 0.5 * ca.dot(v, ca.DM(body.M) * v) + 0.5 * ca.dot(omega, ca.DM(body.J) * omega)


def Q(q, u):
    """Generalized force of u = (F, T): Q(q, u) = (R F, W^T T)."""
    return ca.vertcat(rotation(q[3:6]) @ u[0:3], W(q[3:6]).T @ u[3:6])


def p(body: Body, q, qdot):
    """Momentum p(q, q_dot) = dL/d(q_dot) (Legendre transform)."""
    return ca.gradient(L(body, q, qdot), qdot)


def K(body: Body, u):
    """Running cost (2.7): K(u) = sum_i F_i^2 + (a_i T_i)^2."""
    return ca.sumsqr(u[0:3]) + ca.sumsqr(ca.DM(body.a) * u[3:6])


# ---------------------------------------------------------------------------
# Section 4: discretization
# ---------------------------------------------------------------------------


class Discretization:
    """Discrete mechanics of spec section 4 as CasADi SX functions.

    ``L_d``, ``D1`` (= dL_d/dq_n), ``D2`` (= dL_d/dq_{n+1}), ``f_minus`` and
    ``f_plus`` are CasADi functions of numeric or symbolic arguments; the
    derivatives come from CasADi's symbolic ``gradient``.
    """

    def __init__(self, body: Body, h):
        # ``h``: a number, or the CasADi symbol of a free step (time-free
        # variant), then an extra argument of every function below.
        self.body, self.h = body, h
        qa, qb = ca.SX.sym("qa", 6), ca.SX.sym("qb", 6)
        ua, ub = ca.SX.sym("ua", 6), ca.SX.sym("ub", 6)
        q, qdot = ca.SX.sym("q", 6), ca.SX.sym("qdot", 6)
        free = isinstance(h, (ca.SX, ca.MX))
        hs = ca.SX.sym("h") if free else h
        extra = [hs] if free else []

        def fn(name, args, outs):
            f = ca.Function(name, args + extra, outs)
            return (lambda *a: f(*a, h)) if free else f

        # (A12) midpoint rule.
        ld = hs * L(body, (qa + qb) / 2, (qb - qa) / hs)
        self.L_d = fn("L_d", [qa, qb], [ld])
        self.D1 = fn("D1", [qa, qb], [ca.gradient(ld, qa)])
        self.D2 = fn("D2", [qa, qb], [ca.gradient(ld, qb)])
        self.DL_d = fn("DL_d", [qa, qb], [ca.gradient(ld, qa), ca.gradient(ld, qb)])
        # (A16) left and right discrete forces of the interval [t_n, t_{n+1}].
        fm = hs / 4 * (Q(qa, ua) + Q(qb, ub))
        self.f_minus = fn("f_minus", [qa, ua, qb, ub], [fm])
        self.f_plus = fn("f_plus", [qa, ua, qb, ub], [fm])
        self.p = ca.Function("p", [q, qdot], [p(body, q, qdot)])
        # p is linear in q_dot: p = A(q) q_dot with A the kinetic-energy metric.
        self.metric = ca.Function("metric", [q], [ca.jacobian(p(body, q, qdot), qdot)])


# ---------------------------------------------------------------------------
# Section 7: the reference instance
# ---------------------------------------------------------------------------


@dataclass
class Instance:
    """A fish-strike instance: by default the reference one (strike variant,
    full actuation); :func:`load_instance` reads every variant of spec §5."""

    semi_axes: tuple = (4.105, 0.399, 0.851)
    duration: float = 0.6333  # with free_time: the initial guess
    q_I: tuple = (0.0, 0.0, 0.0, 0.0, 0.15, 0.0)
    qdot_I: tuple = (9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0)
    q_F: tuple | None = (-3.0, 1.5, 1.0, 0.6, 0.0, 0.1)  # None: head-only terminal
    pitch_bound: float = math.radians(84.0)
    nodes: int = 40
    nose: tuple | None = None  # s_F of the head-only terminal
    qdot_F: tuple | None = None  # a prescribed final velocity, (A15)
    mask: tuple = (True,) * 6  # actuated controls (F1, F2, F3, T1, T2, T3)
    free_time: bool = False
    time_weight: float = 0.0  # w_T
    duration_bounds: tuple | None = None  # (T_min, T_max)
    name: str = "reference"

    def guess_end(self) -> np.ndarray:
        """The end configuration a guess aims at: q_F, or for the head-only
        terminal the start orientation placed with its nose at s_F (as dmoc)."""
        if self.q_F is not None:
            return np.array(self.q_F, dtype=float)
        eta = np.array(self.q_I[3:6], dtype=float)
        R = np.array(ca.DM(rotation(ca.DM(eta))))
        b = np.array(self.nose, dtype=float) - self.semi_axes[0] * R[:, 0]
        return np.concatenate([b, eta])

    def guess_duration(self) -> float:
        """The duration of the guess (a free one clamped into its bounds, as dmoc)."""
        if self.free_time:
            lo, hi = self.duration_bounds
            return min(max(self.duration, lo), hi)
        return self.duration


REFERENCE = Instance()

MODES = {
    "full": (True,) * 6,
    "rua": (True, False, True, True, True, False),
    "eua": (False, True, True, False, True, True),
}


def load_instance(path: Path) -> Instance:
    """An instance file in dmoc's schema (``dmoc fish strike FILE``); raises
    ValueError naming the key on anything this script does not understand."""
    d = tomllib.loads(Path(path).read_text())
    known = {
        "body": {"semi_axes"},
        "time": {"duration", "nodes", "free", "time_weight", "duration_bounds"},
        "start": {"q", "qdot"},
        "end": {"q", "nose", "qdot"},
        "actuation": {"mode", "mask"},
    }
    for sec, t in d.items():
        if sec not in known:
            raise ValueError(f"{path}: unknown section [{sec}]")
        for k in t:
            if k not in known[sec]:
                raise ValueError(f"{path}: unknown key [{sec}] {k}")

    for sec in ("body", "time", "start", "end"):
        if sec not in d:
            raise ValueError(f"{path}: section [{sec}] is required")

    def need(sec, key):
        if key not in d[sec]:
            raise ValueError(f"{path}: [{sec}] {key} is required")
        return d[sec][key]

    def vec(sec, key, n, required=False):
        v = need(sec, key) if required else d[sec].get(key)
        if v is None:
            return None
        if not isinstance(v, list) or len(v) != n:
            raise ValueError(f"{path}: [{sec}] {key} needs {n} numbers")
        return tuple(float(x) for x in v)

    t = d["time"]
    end = d["end"]
    if ("q" in end) == ("nose" in end):
        raise ValueError(f"{path}: [end] needs exactly one of q and nose")
    act = d.get("actuation", {"mode": "full"})
    free = bool(t.get("free", False))
    if "mask" not in act and act.get("mode") not in MODES:
        raise ValueError(f"{path}: [actuation] mode must be one of {', '.join(MODES)}")
    mask = tuple(bool(b) for b in act["mask"]) if "mask" in act else MODES[act["mode"]]
    if len(mask) != 6:
        raise ValueError(f"{path}: [actuation] mask needs 6 booleans")
    return Instance(
        semi_axes=vec("body", "semi_axes", 3, required=True),
        duration=float(need("time", "duration")),
        q_I=vec("start", "q", 6, required=True),
        qdot_I=vec("start", "qdot", 6, required=True),
        q_F=vec("end", "q", 6),
        nodes=int(need("time", "nodes")),
        nose=vec("end", "nose", 3),
        qdot_F=vec("end", "qdot", 6),
        mask=mask,
        free_time=free,
        time_weight=float(need("time", "time_weight")) if free else 0.0,
        duration_bounds=vec("time", "duration_bounds", 2, required=True) if free else None,
        name=Path(path).stem,
    )


# ---------------------------------------------------------------------------
# Initial guesses
# ---------------------------------------------------------------------------


def guess_linear(inst: Instance, t: np.ndarray) -> np.ndarray:
    """q linear in time from q_I to q_F (the benchmark's guess)."""
    qI, qF = np.array(inst.q_I), inst.guess_end()
    return qI + np.outer(t / inst.guess_duration(), qF - qI)


def guess_quadratic(inst: Instance, t: np.ndarray) -> np.ndarray:
    """q(t) = q_I + q_dot_I t + c t^2 with c chosen so that q(T) = q_F."""
    qI, qdI, qF = np.array(inst.q_I), np.array(inst.qdot_I), inst.guess_end()
    T = inst.guess_duration()
    c = (qF - qI - qdI * T) / T**2
    return qI + np.outer(t, qdI) + np.outer(t * t, c)


def _bump(coordinate: int, amplitude: float, base=guess_linear):
    """Guess ``base`` plus ``amplitude * sin(pi t / T)`` on one coordinate."""

    def guess(inst: Instance, t: np.ndarray) -> np.ndarray:
        q = base(inst, t)
        q[:, coordinate] += amplitude * np.sin(math.pi * t / inst.guess_duration())
        return q

    sign = "+" if amplitude > 0 else "-"
    guess.__doc__ = (
        f"{base.__name__.removeprefix('guess_')} guess, coordinate {coordinate} "
        f"{sign} {abs(amplitude)} sin(pi t / T)"
    )
    return guess


X, Y, Z, PHI, THETA, PSI = range(6)

GUESSES = {
    "linear": guess_linear,
    "quadratic": guess_quadratic,
    # Structured perturbations of the straight line.
    "roll+": _bump(PHI, +1.0),
    "roll-": _bump(PHI, -1.0),
    "yaw+": _bump(PSI, +1.0),
    "yaw-": _bump(PSI, -1.0),
    "pitch+": _bump(THETA, +0.5),
    "pitch-": _bump(THETA, -0.5),
    "surge": _bump(X, +2.0),  # keep cruising forward a while, then reverse
    "heave-": _bump(Z, -1.0),
}


# ---------------------------------------------------------------------------
# The NLP
# ---------------------------------------------------------------------------


class FishStrikeNLP:
    """A variant of spec section 5 with N nodes, as an IPOPT solver."""

    def __init__(
        self, inst: Instance, N: int, verbose: bool = False, cse: bool = True, jit: bool = False
    ):
        if N < 3:
            raise ValueError("need N >= 3 nodes")
        self.inst, self.N = inst, N
        self.body = Body.from_semi_axes(inst.semi_axes)
        T = inst.guess_duration()
        self.h = T / (N - 1)  # with a free duration: the initial guess
        self.t = np.linspace(0.0, T, N)
        w = ca.SX.sym("w", 12 * N)
        nodes = ca.reshape(w, 12, N)
        q = [nodes[0:6, n] for n in range(N)]
        u = [nodes[6:12, n] for n in range(N)]
        if inst.free_time:
            h = ca.SX.sym("h")
            x = ca.vertcat(w, h)
        else:
            h, x = self.h, w
        disc = self.disc = Discretization(self.body, h)
        qI, qdI = ca.DM(inst.q_I), ca.DM(inst.qdot_I)

        # Objective: trapezoidal rule, plus the time term of a free duration.
        weights = [0.5] + [1.0] * (N - 2) + [0.5]
        C_d = h * sum(wn * K(self.body, un) for wn, un in zip(weights, u))
        objective = C_d + inst.time_weight * (N - 1) * h if inst.free_time else C_d

        # Per interval k = [t_k, t_{k+1}]: D1 L_d, D2 L_d (one call, shared
        # subexpressions) and the discrete force f-_k = f+_k.
        d1, d2, fk = [], [], []
        for k in range(N - 1):
            a, b = disc.DL_d(q[k], q[k + 1])
            d1.append(a)
            d2.append(b)
            fk.append(disc.f_minus(q[k], u[k], q[k + 1], u[k + 1]))
        f_plus = fk  # (A16): f+_k = f-_k

        # (A14), then (A13) at every interior node.
        g = [disc.p(qI, qdI) + d1[0] + fk[0]]
        for n in range(1, N - 1):
            g.append(d2[n - 1] + d1[n] + f_plus[n - 1] + fk[n])
        # (A15) when the final velocity is prescribed.
        if inst.qdot_F is not None:
            g.append(-disc.p(q[N - 1], ca.DM(inst.qdot_F)) + d2[N - 2] + f_plus[N - 2])
        # The head-only terminal: the nose at s_F.
        if inst.q_F is None:
            R = rotation(q[N - 1][3:6])
            g.append(q[N - 1][0:3] + inst.semi_axes[0] * R[:, 0] - ca.DM(inst.nose))
        g = ca.vertcat(*g)

        # Bounds: q_0 = q_I (and q_{N-1} = q_F) as fixed variables,
        # |theta| <= 84 deg, unactuated controls fixed at zero.
        lbx = np.full((N, 12), -np.inf)
        ubx = np.full((N, 12), np.inf)
        lbx[:, THETA], ubx[:, THETA] = -inst.pitch_bound, inst.pitch_bound
        lbx[0, 0:6] = ubx[0, 0:6] = inst.q_I
        if inst.q_F is not None:
            lbx[-1, 0:6] = ubx[-1, 0:6] = inst.q_F
        for i, actuated in enumerate(inst.mask):
            if not actuated:
                lbx[:, 6 + i] = ubx[:, 6 + i] = 0.0
        self.lbx, self.ubx = lbx.ravel(), ubx.ravel()
        if inst.free_time:
            lo, hi = inst.duration_bounds
            self.lbx = np.append(self.lbx, lo / (N - 1))
            self.ubx = np.append(self.ubx, hi / (N - 1))
        self.n_con = g.shape[0]
        self.n_var = x.shape[0]

        opts = {
            "print_time": False,
            "record_time": True,
            "ipopt.tol": 1e-8,
            "ipopt.print_level": 5 if verbose else 0,
            "ipopt.sb": "yes",
        }
        if cse:
            # Common-subexpression elimination in the generated SX functions
            # (objective, constraints, Jacobian, exact Lagrangian Hessian):
            # about half the instructions, same values.
            opts["oracle_options"] = {"cse": True}
        if jit:
            # Compile the generated functions to C with the system compiler.
            # Slow to build (about a minute at N = 40), not timed.
            opts.update(
                {
                    "jit": True,
                    "compiler": "shell",
                    "jit_options": {"flags": ["-O2"], "verbose": False},
                }
            )
        self._problem, self._opts = {"x": x, "f": objective, "g": g}, opts
        self.solver = ca.nlpsol("fish_strike", "ipopt", self._problem, opts)
        self._warm = None
        # Recovered final momentum: (A15) read as a definition of p_{N-1}.
        self._final_p = ca.Function(
            "final_p",
            [x],
            [disc.D2(q[N - 2], q[N - 1]) + disc.f_plus(q[N - 2], u[N - 2], q[N - 1], u[N - 1])],
        )

    def initial_point(self, guess: str) -> np.ndarray:
        """Stack the named initial guess (q from GUESSES, u = 0, and the
        guessed step of a free duration) as a vector."""
        x0 = np.zeros((self.N, 12))
        x0[:, 0:6] = GUESSES[guess](self.inst, self.t)
        x0 = x0.ravel()
        return np.append(x0, self.h) if self.inst.free_time else x0

    def solve(self, x0: np.ndarray, warm: bool = False) -> dict:
        """One IPOPT solve from x0; returns the solution and IPOPT's statistics.

        ``warm``: IPOPT's warm-start options (the point kept where it is, even
        on a bound, and a small barrier parameter), to test whether x0 is
        already a local optimum; the solver is built on first use.
        """
        solver = self.solver
        if warm:
            if self._warm is None:
                opts = dict(self._opts)
                opts.update(
                    {
                        "ipopt.warm_start_init_point": "yes",
                        "ipopt.warm_start_bound_push": 1e-12,
                        "ipopt.warm_start_bound_frac": 1e-12,
                        "ipopt.warm_start_slack_bound_push": 1e-12,
                        "ipopt.warm_start_slack_bound_frac": 1e-12,
                        "ipopt.warm_start_mult_bound_push": 1e-12,
                        "ipopt.mu_init": 1e-9,
                    }
                )
                self._warm = ca.nlpsol("fish_strike_warm", "ipopt", self._problem, opts)
            solver = self._warm
        sol = solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=0, ubg=0)
        st = solver.stats()
        xs = np.array(sol["x"]).ravel()
        x = xs[: 12 * self.N].reshape(self.N, 12)
        return {
            "status": st["return_status"],
            "success": bool(st["success"]),
            "objective": float(sol["f"]),
            "iterations": int(st["iter_count"]),
            "t_wall": float(st["t_wall_total"]),
            "t_proc": float(st["t_proc_total"]),
            # wall time inside CasADi's evaluations of f, g, their derivatives
            # and the Lagrangian Hessian (part of t_wall)
            "t_wall_eval": float(sum(v for k, v in st.items() if k.startswith("t_wall_nlp_"))),
            "max_constraint_violation": float(np.max(np.abs(np.array(sol["g"])))),
            "q": x[:, 0:6],
            "u": x[:, 6:12],
            "h": float(xs[-1]) if self.inst.free_time else self.h,
            "x": xs,
        }

    def final_velocity(self, x: np.ndarray) -> dict:
        """Recover p_{N-1}, q_dot_F = A(q_F)^-1 p_{N-1}, and the body velocities."""
        pF = np.array(self._final_p(x)).ravel()
        qF = np.array(x[: 12 * self.N]).reshape(self.N, 12)[-1, 0:6]
        qdot = np.linalg.solve(np.array(self.disc.metric(qF)), pF)
        v, omega = body_velocities(ca.DM(qF), ca.DM(qdot))
        return {
            "p": pF,
            "qdot": qdot,
            "v": np.array(v).ravel(),
            "omega": np.array(omega).ravel(),
        }


# ---------------------------------------------------------------------------
# dmoc side-by-side
# ---------------------------------------------------------------------------

DMOC_KEYS = ("solve_seconds", "iterations", "objective", "status")


def run_dmoc(binary: Path, N: int, repeat: int, instance: Path | None = None) -> dict:
    """Run ``dmoc fish strike [INSTANCE] --repeat repeat``: the minimum time
    over ``repeat`` solves in one process (warm, like IPOPT's in-process
    repeats here), and its result.

    Returns ``{"error": message}`` instead of raising when the binary fails or
    its JSON lacks one of DMOC_KEYS.
    """
    with tempfile.TemporaryDirectory(prefix="dmoc-bench-") as tmp:
        out = Path(tmp) / "dmoc.json"
        cmd = [str(binary), "fish", "strike"] + ([str(instance)] if instance else [])
        cmd += ["--nodes", str(N), "--multistart", "1", "--guess", "linear"]
        cmd += ["--no-resolution-check", "--out", str(out), "--repeat", str(repeat)]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
        except OSError as e:
            return {"error": f"cannot run {binary}: {e}"}
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            return {"error": f"`{' '.join(cmd)}` exited {proc.returncode}: " + " | ".join(tail)}
        try:
            data = json.loads(out.read_text())
        except (OSError, ValueError) as e:
            return {"error": f"no readable JSON at {out}: {e}"}
    missing = [k for k in DMOC_KEYS if k not in data]
    if missing:
        return {
            "error": f"dmoc JSON lacks key(s) {', '.join(missing)} (has: {', '.join(sorted(data))})"
        }
    try:
        return {
            "objective": float(data["objective"]),
            "iterations": int(data["iterations"]),
            "status": str(data["status"]),
            "solve_seconds": float(data["solve_seconds"]),
            "q": np.array(data["q"], dtype=float),
            "u": np.array(data["u"], dtype=float),
            "h": float(data["h"]),
        }
    except (TypeError, ValueError) as e:
        return {"error": f"dmoc JSON has a value of the wrong type: {e}"}


def default_dmoc_path() -> Path:
    """``target/release/dmoc`` of the repository that holds this script."""
    return (Path(__file__).resolve().parent / "../../../target/release/dmoc").resolve()


# ---------------------------------------------------------------------------
# Reporting
# ---------------------------------------------------------------------------


def machine_description() -> dict:
    """CPU model, core count, and the CasADi / IPOPT versions."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    ipopt = "unknown"
    libdir = Path(ca.__file__).parent
    versions = sorted(p.name.removeprefix("libipopt.so.") for p in libdir.glob("libipopt.so.*.*.*"))
    if versions:
        ipopt = versions[-1]
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "casadi": ca.__version__,
        "ipopt": ipopt,
        "linear_solver": "mumps (IPOPT default in CasADi)",
    }


def to_jsonable(obj):
    """Convert numpy arrays and scalars inside obj into plain JSON values."""
    if isinstance(obj, dict):
        return {k: to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def fmt_vec(v) -> str:
    return "(" + ", ".join(f"{x:+.4f}" for x in v) + ")"


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--nodes",
        default=None,
        help="comma-separated node counts N (default 40, or each instance file's own)",
    )
    ap.add_argument(
        "--instance",
        type=Path,
        action="append",
        default=[],
        help="an instance file in dmoc's schema, any variant (repeatable; default: the reference instance)",
    )
    ap.add_argument(
        "--guess",
        default="linear",
        help=f"initial guess: {'|'.join(GUESSES)}|all (comma-separated list allowed; default linear)",
    )
    ap.add_argument(
        "--repeat", type=int, default=5, help="solves per problem; the minimum time is reported"
    )
    ap.add_argument(
        "--rounds",
        type=int,
        default=1,
        help="side-by-side rounds: IPOPT's repeats and dmoc's alternate this many times, "
        "each tool's minimum over all rounds is reported (a machine whose speed drifts "
        "then slows both alike; default 1)",
    )
    ap.add_argument("--json", type=Path, help="write every result (with q and u) to this file")
    ap.add_argument("--verbose", action="store_true", help="IPOPT print_level 5")
    ap.add_argument(
        "--dmoc",
        type=Path,
        default=None,
        help="dmoc binary for the side-by-side table (default: <repo>/target/release/dmoc)",
    )
    ap.add_argument("--no-dmoc", action="store_true", help="skip the side-by-side run")
    ap.add_argument(
        "--no-cse", action="store_true", help="no common-subexpression elimination in CasADi"
    )
    ap.add_argument(
        "--jit", action="store_true", help="JIT-compile CasADi's functions to C (slow build)"
    )
    ap.add_argument(
        "--summary",
        type=Path,
        help="write the side-by-side comparisons (no trajectories) to this file",
    )
    ap.add_argument(
        "--optima",
        type=Path,
        help="write the distinct local optima found (per N: guess, objective, q, u) to this file",
    )
    args = ap.parse_args(argv)
    if args.nodes is not None:
        try:
            args.nodes = [int(s) for s in args.nodes.split(",") if s.strip()]
        except ValueError:
            ap.error("--nodes takes a comma-separated list of integers")
        if not args.nodes or min(args.nodes) < 3:
            ap.error("--nodes: every N must be >= 3")
    try:
        args.instances = [(load_instance(f), f) for f in args.instance]
    except (OSError, ValueError, KeyError, TypeError, tomllib.TOMLDecodeError) as e:
        ap.error(f"--instance: {e}")
    names = list(GUESSES) if args.guess == "all" else [s.strip() for s in args.guess.split(",")]
    unknown = [s for s in names if s not in GUESSES]
    if unknown:
        ap.error(f"--guess: unknown {', '.join(unknown)}; choose from {', '.join(GUESSES)} or all")
    args.guess = names
    if args.repeat < 1:
        ap.error("--repeat must be >= 1")
    if args.rounds < 1:
        ap.error("--rounds must be >= 1")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    instances = args.instances or [(REFERENCE, None)]
    machine = machine_description()
    print(f"machine: {machine['cpu']}, {machine['cores']} cores; python {machine['python']}")
    print(
        f"casadi {machine['casadi']}, IPOPT {machine['ipopt']}, linear solver {machine['linear_solver']}"
    )
    if not args.instances:
        print("body (spec section 1):")
        print(Body.from_semi_axes(REFERENCE.semi_axes).describe())

    # dmoc binary: explicit path, default path, or skipped.
    dmoc = None
    if not args.no_dmoc:
        candidate = args.dmoc if args.dmoc is not None else default_dmoc_path()
        if candidate.is_file() and os.access(candidate, os.X_OK):
            dmoc = candidate
            print(f"dmoc: {dmoc}")
        else:
            why = "given with --dmoc" if args.dmoc is not None else "default"
            print(
                f"dmoc: NOTE: no executable at {candidate} ({why}); side-by-side comparison skipped"
            )

    results, comparisons = [], []
    cases = [
        (inst, path, N) for inst, path in instances for N in (args.nodes or [inst.nodes])
    ]
    for inst, path, N in cases:
        nlp = FishStrikeNLP(inst, N, verbose=args.verbose, cse=not args.no_cse, jit=args.jit)
        # (the whole graph, derivatives included, is built above, before any timing)
        fixed = int(np.sum(nlp.lbx == nlp.ubx))
        step = f"h = {nlp.h:.6g} s" + (" (free; guess)" if inst.free_time else "")
        print(
            f"\n{inst.name}, N = {N}: {nlp.n_var} variables ({fixed} fixed by bounds), {nlp.n_con} equality constraints, {step}"
        )
        print(
            f"  {'guess':<10} {'status':<26} {'objective':>14} {'iter':>5} {'t_wall ms':>10} {'t_proc ms':>10} {'eval ms':>8}"
        )
        linear_result = None
        for guess in args.guess:
            x0 = nlp.initial_point(guess)
            runs = [nlp.solve(x0) for _ in range(args.repeat)]
            best = runs[0]
            t_wall = min(r["t_wall"] for r in runs)
            t_proc = min(r["t_proc"] for r in runs)
            fv = nlp.final_velocity(best["x"])
            rec = {
                "instance": inst.name,
                "N": N,
                "guess": guess,
                "status": best["status"],
                "success": best["success"],
                "objective": best["objective"],
                "iterations": best["iterations"],
                "t_wall": t_wall,
                "t_proc": t_proc,
                "t_wall_all": [r["t_wall"] for r in runs],
                "t_wall_eval": min(runs, key=lambda r: r["t_wall"])["t_wall_eval"],
                "max_constraint_violation": best["max_constraint_violation"],
                "touches_pitch_bound": bool(
                    np.max(np.abs(best["q"][:, THETA])) > inst.pitch_bound - 1e-6
                ),
                "final_qdot": fv["qdot"],
                "final_v": fv["v"],
                "final_omega": fv["omega"],
                "q": best["q"],
                "u": best["u"],
            }
            results.append(rec)
            if guess == "linear":
                linear_result = rec
            print(
                f"  {guess:<10} {best['status']:<26} {best['objective']:>14.6f} {best['iterations']:>5d}"
                f" {1e3 * t_wall:>10.2f} {1e3 * t_proc:>10.2f} {1e3 * rec['t_wall_eval']:>8.2f}"
            )
            if args.verbose:
                print(f"      final v = {fmt_vec(fv['v'])}, omega = {fmt_vec(fv['omega'])}")

        if dmoc is not None:
            if linear_result is None:  # the comparison is always against the linear guess
                x0 = nlp.initial_point("linear")
                runs = [nlp.solve(x0) for _ in range(args.repeat)]
                linear_result = {
                    "objective": runs[0]["objective"],
                    "iterations": runs[0]["iterations"],
                    "t_wall": min(r["t_wall"] for r in runs),
                    "status": runs[0]["status"],
                    "success": runs[0]["success"],
                }
            d = run_dmoc(dmoc, N, args.repeat, path)
            # Further rounds alternate the two tools; each keeps its fastest.
            x0 = nlp.initial_point("linear")
            for _ in range(args.rounds - 1):
                if "error" in d:
                    break
                times = [nlp.solve(x0)["t_wall"] for _ in range(args.repeat)]
                linear_result["t_wall"] = min(linear_result["t_wall"], *times)
                if "t_wall_all" in linear_result:
                    linear_result["t_wall_all"] += times
                again = run_dmoc(dmoc, N, args.repeat, path)
                if "error" in again:
                    d = again
                    break
                d["solve_seconds"] = min(d["solve_seconds"], again["solve_seconds"])
            if "error" not in d and verdict(linear_result, d) != "equal":
                # Different optima: is dmoc's a local optimum of this
                # independent formulation too? IPOPT started there should stay.
                x0 = np.hstack([d["q"], d["u"]]).ravel()
                x0 = np.append(x0, d["h"]) if inst.free_time else x0
                check = nlp.solve(x0, warm=True)
                d["ipopt_from_dmoc"] = {
                    k: check[k] for k in ("status", "success", "objective", "iterations")
                }
            comparisons.append({"instance": inst.name, "N": N, "ipopt": linear_result, "dmoc": d})
            print_comparison(N, linear_result, d)

    if comparisons:
        print_summary(comparisons)

    if args.summary:
        root = Path(__file__).resolve().parents[3]

        def repo_path(path):
            try:
                return str(Path(path).resolve().relative_to(root))
            except ValueError:
                return str(path)

        files = {inst.name: repo_path(path) if path else None for inst, path in instances}
        rows = []
        for c in comparisons:
            d = {k: v for k, v in c["dmoc"].items() if k not in ("q", "u")}
            ip = {
                k: c["ipopt"][k] for k in ("objective", "iterations", "status", "success", "t_wall")
            }
            rows.append(
                {
                    "instance": c["instance"],
                    "file": files[c["instance"]],
                    "N": c["N"],
                    "ipopt": ip,
                    "dmoc": d,
                    "optima": verdict(c["ipopt"], c["dmoc"]) if "error" not in c["dmoc"] else None,
                }
            )
        payload = {
            "machine": machine,
            "repeat": args.repeat,
            "rounds": args.rounds,
            "comparisons": rows,
        }
        args.summary.write_text(json.dumps(to_jsonable(payload), indent=1) + "\n")
        print(f"wrote {args.summary}")

    if args.optima:
        optima = distinct_optima(results)
        args.optima.write_text(json.dumps(to_jsonable(optima), indent=1))
        print(f"wrote {len(optima)} distinct local optima to {args.optima}")

    if args.json:
        payload = {
            "machine": machine,
            "instances": [dict(inst.__dict__, file=str(path) if path else None) for inst, path in instances],
            "repeat": args.repeat,
            "options": {
                "ipopt.tol": 1e-8,
                "hessian": "exact",
                "cse": not args.no_cse,
                "jit": args.jit,
            },
            "results": results,
            "comparisons": [
                {
                    "instance": c["instance"],
                    "N": c["N"],
                    "dmoc": c["dmoc"],
                    "ipopt": {
                        k: c["ipopt"][k]
                        for k in ("objective", "iterations", "t_wall", "status", "success")
                    },
                }
                for c in comparisons
            ],
        }
        args.json.write_text(json.dumps(to_jsonable(payload), indent=1))
        print(f"\nwrote {args.json}")
    return 0


def distinct_optima(results: list, rtol: float = 1e-7) -> list:
    """Group the successful solves by (N, objective within rtol), best first.

    Each entry keeps the solution of the first guess (in run order) that
    reached it and lists every guess that did.
    """
    optima = []
    for r in (r for r in results if r["success"]):
        for o in optima:
            if o["N"] == r["N"] and abs(o["objective"] - r["objective"]) <= rtol * abs(
                r["objective"]
            ):
                o["guesses"].append(r["guess"])
                break
        else:
            optima.append(
                {
                    "N": r["N"],
                    "guess": r["guess"],
                    "guesses": [r["guess"]],
                    "objective": r["objective"],
                    "final_qdot": r["final_qdot"],
                    "final_v": r["final_v"],
                    "final_omega": r["final_omega"],
                    "q": r["q"],
                    "u": r["u"],
                }
            )
    return sorted(optima, key=lambda o: (o["N"], o["objective"]))


def print_summary(comparisons: list) -> None:
    """One table, a row per instance and N: IPOPT (linear guess) against dmoc."""
    print("\nside-by-side summary (linear guess; times are the minimum over the repeats):")
    width = max(len("instance"), *(len(c["instance"]) for c in comparisons))
    cols = (
        f"{'instance':<{width}} {'N':>5} {'IPOPT ms':>10} {'it':>4} {'IPOPT objective':>17} "
        f"{'dmoc ms':>10} {'it':>4} {'dmoc objective':>17} {'ratio':>7} {'optima':>12}"
    )
    print(cols)
    for c in comparisons:
        ip, d = c["ipopt"], c["dmoc"]
        left = (
            f"{c['instance']:<{width}} {c['N']:>5} {1e3 * ip['t_wall']:>10.2f} {ip['iterations']:>4d}"
            f" {ip['objective']:>17.6f}"
        )
        if "error" in d:
            print(f"{left}   dmoc: {d['error']}")
            continue
        ratio = ip["t_wall"] / d["solve_seconds"] if d["solve_seconds"] > 0 else float("inf")
        stays = ""
        if "ipopt_from_dmoc" in d:
            c = d["ipopt_from_dmoc"]
            ok = c["success"] and abs(c["objective"] - d["objective"]) <= 1e-6 * abs(d["objective"])
            stays = "  (IPOPT from dmoc's optimum: " + ("stays)" if ok else "MOVES)")
        print(
            f"{left} {1e3 * d['solve_seconds']:>10.2f} {d['iterations']:>4d} {d['objective']:>17.6f}"
            f" {ratio:>7.3g} {verdict(ip, d):>12}{stays}"
        )
    print(
        "ratio = IPOPT time / dmoc time (> 1: dmoc faster); optima: `equal` within 1e-6 relative,\n"
        "else the solver whose optimum is lower, or the one that did not converge"
    )
    lines = growth_lines(comparisons)
    if lines:
        print("\ngrowth in N (time ≈ c N^p, p by least squares on log t against log N; × per step in N):")
        for line in lines:
            print(line)


def growth_exponent(ns: list, ts: list) -> float:
    """The exponent `p` of `t ≈ c N^p`: the least-squares slope of log t against log N."""
    if len(ns) < 2 or len(set(ns)) < 2 or any(t <= 0 for t in ts):
        raise ValueError(f"need positive times at two or more distinct N, got N = {ns}, t = {ts}")
    x = [math.log(n) for n in ns]
    y = [math.log(t) for t in ts]
    mx, my = sum(x) / len(x), sum(y) / len(y)
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)


def growth_lines(comparisons: list) -> list:
    """For every instance solved at two or more N (both solvers without an
    error), the fitted exponent of each solver's time and its factor per step."""
    by_instance = {}
    for c in comparisons:
        if "error" not in c["dmoc"]:
            by_instance.setdefault(c["instance"], []).append(c)
    lines = []
    for name, cs in by_instance.items():
        cs = sorted(cs, key=lambda c: c["N"])
        ns = [c["N"] for c in cs]
        if len(set(ns)) < 2:
            continue
        for label, ts in (
            ("dmoc", [c["dmoc"]["solve_seconds"] for c in cs]),
            ("IPOPT", [c["ipopt"]["t_wall"] for c in cs]),
        ):
            steps = " ".join(
                f"{ns[i]}→{ns[i + 1]} ×{ts[i + 1] / ts[i]:.2f}" for i in range(len(ns) - 1)
            )
            lines.append(f"  {name:<12} {label:<6} p = {growth_exponent(ns, ts):.3f}   {steps}")
    return lines


def verdict(ip: dict, d: dict) -> str:
    """Which optimum is better: `equal` (1e-6 relative), `dmoc lower`,
    `IPOPT lower`, or which solver failed."""
    ip_ok = ip.get("success", ip["status"] == "Solve_Succeeded")
    d_ok = d["status"] == "optimal"
    if not (ip_ok and d_ok):
        return "both failed" if not (ip_ok or d_ok) else ("IPOPT failed" if d_ok else "dmoc failed")
    rel = (ip["objective"] - d["objective"]) / max(abs(ip["objective"]), 1e-300)
    if abs(rel) <= 1e-6:
        return "equal"
    return "dmoc lower" if rel > 0 else "IPOPT lower"


def print_comparison(N: int, ip: dict, d: dict) -> None:
    """Side-by-side table row for one N (linear guess on both sides)."""
    print(f"  side by side, linear guess, N = {N}:")
    if "error" in d:
        print(f"    dmoc: NOTE: {d['error']}")
        return
    rel = abs(ip["objective"] - d["objective"]) / max(abs(ip["objective"]), 1e-300)
    agree = "yes" if rel <= 1e-6 else "NO"
    ratio = ip["t_wall"] / d["solve_seconds"] if d["solve_seconds"] > 0 else float("inf")
    hdr = f"    {'':<6} {'time ms':>10} {'iter':>5} {'objective':>16} {'status':<24}"
    print(hdr)
    print(
        f"    {'IPOPT':<6} {1e3 * ip['t_wall']:>10.2f} {ip['iterations']:>5d} {ip['objective']:>16.6f} {ip['status']:<24}"
    )
    print(
        f"    {'dmoc':<6} {1e3 * d['solve_seconds']:>10.2f} {d['iterations']:>5d} {d['objective']:>16.6f} {d['status']:<24}"
    )
    print(
        f"    ratio IPOPT/dmoc time = {ratio:.3g}; objectives agree to 1e-6 rel: {agree} (rel diff {rel:.2e})"
    )
    if "ipopt_from_dmoc" in d:
        c = d["ipopt_from_dmoc"]
        moved = abs(c["objective"] - d["objective"]) / max(abs(d["objective"]), 1e-300)
        print(
            f"    IPOPT started at dmoc's optimum: {c['status']} after {c['iterations']} iterations,"
            f" objective {c['objective']:.6f} ({'stays' if moved <= 1e-6 else 'MOVES'}: rel diff {moved:.2e})"
        )


if __name__ == "__main__":
    sys.exit(main())
