#!/usr/bin/env python3
"""Recomputes every constraint and the objective of a `dmoc fish strike` result from the spec alone.

An implementation of the fish-strike contract (`fish-strike.md`, spec §1-§5)
that shares nothing with dmoc's Rust code: standard-library Python (3.11+, for
`tomllib`), the instance read from its TOML file, the body's coefficients by a
trapezoidal rule in log(lambda) (dmoc uses Carlson's elliptic integrals), the
rotation written out entry by entry as (A1), and the derivatives of the
discrete Lagrangian by complex steps (exact to round-off; dmoc uses hyper-dual
numbers). For one result it prints the largest violation of each group of
constraints and exits non-zero when one exceeds `--tol` or the reported cost
or objective differs from the recomputed one:

    dmoc fish strike INSTANCE.toml --out result.json
    problems/benches/spec_check.py INSTANCE.toml result.json [--nodes N] [--mode M]

(pass the `--nodes`/`--mode` that the strike was solved with). `--sweep` draws
random instances of every kind with the generator of `robustness.py`, solves
each with `dmoc fish strike` and checks it (exit status non-zero if one
violates the spec or ends not optimal):

    cargo build --release
    problems/benches/spec_check.py --sweep --seed 1 --count 2 [--spread wide|exotic]

Checked, as the spec states them: the grid `t_n = t_0 + n h` with
`(N-1) h` the fixed duration or inside the time-free bounds; `q_0 = q_I`;
(A14), (A13) at every interior node, the terminal condition (`q_{N-1} = q_F`
or the nose at `s_F`), (A15) with the prescribed final velocity or with the
reported one; `|theta_n| <= 84 deg`; the masked controls zero; the body
parameters; `C_d` by the trapezoidal rule and the objective
`C_d + w_T (N-1) h`.
"""

import argparse
import cmath
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time
import tomllib

PITCH_LIMIT = math.radians(84.0)
MODES = {
    "full": [True] * 6,
    "rua": [True, False, True, True, True, False],
    "eua": [False, True, True, False, True, True],
}


# --- spec §1: body and fluid -------------------------------------------------

def lamb_coefficients(l):
    """(alpha0, beta0, gamma0): l1 l2 l3 * integral over lambda >= 0 of
    1 / ((l_i^2 + lambda) Delta(lambda)), with lambda = e^s and the trapezoidal
    rule in s (the integrand is analytic in the strip |Im s| < pi and decays
    exponentially both ways, so the rule converges geometrically)."""
    a = [li * li for li in l]
    step, lo, hi = 1.0 / 16.0, -60.0, 60.0
    sums = [0.0, 0.0, 0.0]
    k = 0
    while lo + k * step <= hi:
        lam = math.exp(lo + k * step)
        delta = math.sqrt((a[0] + lam) * (a[1] + lam) * (a[2] + lam))
        for i in range(3):
            sums[i] += lam / ((a[i] + lam) * delta)
        k += 1
    return [l[0] * l[1] * l[2] * s * step for s in sums]


def body(l):
    """m, M_i, J_i and a_i of spec §1 (rho = 1 g/cm^3)."""
    m = 4.0 / 3.0 * math.pi * l[0] * l[1] * l[2]
    coef = lamb_coefficients(l)
    added_mass = [c / (2.0 - c) * m for c in coef]
    sq = [li * li for li in l]

    def added_moment(i):  # Ja_1 of spec §1, cycled (1,2,3) -> (2,3,1)
        j, k = (i + 1) % 3, (i + 2) % 3
        d = sq[j] - sq[k]
        den = 2.0 * d + (sq[j] + sq[k]) * (coef[j] - coef[k])
        if d == 0.0:
            return 0.0  # a body of revolution about axis i: no added moment
        return m / 5.0 * d * d * (coef[k] - coef[j]) / den

    body_moment = [m * (sq[1] + sq[2]) / 5.0, m * (sq[0] + sq[2]) / 5.0, m * (sq[0] + sq[1]) / 5.0]
    M = [m + added_mass[i] for i in range(3)]
    J = [body_moment[i] + added_moment(i) for i in range(3)]
    a = [math.sqrt(m / J[i]) for i in range(3)]
    return {"m": m, "M": M, "J": J, "a": a, "coef": coef}


# --- spec §2-§3: kinematics and mechanics (complex-safe: no abs, no conj) -------

def rotation(phi, theta, psi):
    """R of (A1), entry by entry."""
    cf, sf = cmath.cos(phi), cmath.sin(phi)
    ct, st = cmath.cos(theta), cmath.sin(theta)
    cp, sp = cmath.cos(psi), cmath.sin(psi)
    return [
        [ct * cp, -ct * sp, st],
        [cf * sp + sf * st * cp, cf * cp - sf * st * sp, -sf * ct],
        [sf * sp - cf * st * cp, sf * cp + cf * st * sp, cf * ct],
    ]


def rate_map(theta, psi):
    """W(eta) of spec §2: omega = W eta_dot."""
    ct, st = cmath.cos(theta), cmath.sin(theta)
    cp, sp = cmath.cos(psi), cmath.sin(psi)
    return [[ct * cp, sp, 0.0], [-ct * sp, cp, 0.0], [st, 0.0, 1.0]]


def lagrangian(b, q, qd):
    """(A3): L = 1/2 v.M v + 1/2 w.J w with v = R^T b_dot, w = W eta_dot."""
    r = rotation(q[3], q[4], q[5])
    w = rate_map(q[4], q[5])
    v = [sum(r[k][i] * qd[k] for k in range(3)) for i in range(3)]
    om = [sum(w[i][k] * qd[3 + k] for k in range(3)) for i in range(3)]
    return 0.5 * sum(b["M"][i] * v[i] * v[i] + b["J"][i] * om[i] * om[i] for i in range(3))


def force(q, u):
    """Q(q, u) = (R F, W^T T)."""
    r = rotation(q[3], q[4], q[5])
    w = rate_map(q[4], q[5])
    f = [sum(r[i][k] * u[k] for k in range(3)) for i in range(3)]
    t = [sum(w[k][i] * u[3 + k] for k in range(3)) for i in range(3)]
    return [x.real if isinstance(x, complex) else x for x in f + t]


def running_cost(b, u):
    """K(u) of (2.7)."""
    return sum(u[i] ** 2 + (b["a"][i] * u[3 + i]) ** 2 for i in range(3))


STEP = 1e-30


def complex_gradient(f, x):
    """The gradient of a real-analytic f at real x by complex steps."""
    out = []
    for i in range(len(x)):
        y = [complex(v) for v in x]
        y[i] += 1j * STEP
        out.append(f(y).imag / STEP)
    return out


def momentum(b, q, qd):
    """p = dL/dq_dot."""
    return complex_gradient(lambda y: lagrangian(b, q, y), qd)


def discrete_lagrangian(b, q0, q1, h):
    """(A12): L_d = h L((q0 + q1)/2, (q1 - q0)/h)."""
    mid = [(x + y) / 2.0 for x, y in zip(q0, q1)]
    vel = [(y - x) / h for x, y in zip(q0, q1)]
    return h * lagrangian(b, mid, vel)


def d1(b, q0, q1, h):
    return complex_gradient(lambda y: discrete_lagrangian(b, y, q1, h), q0)


def d2(b, q0, q1, h):
    return complex_gradient(lambda y: discrete_lagrangian(b, q0, y, h), q1)


# --- the check ----------------------------------------------------------------

class Check:
    """The largest violation of each group of conditions."""

    def __init__(self):
        self.groups = {}

    def add(self, group, value):
        if isinstance(value, complex) or value != value:  # NaN
            value = float("inf")
        self.groups[group] = max(self.groups.get(group, 0.0), float(value))


def check(inst, res, nodes=None, mode=None):
    """Every condition of spec §4-§5 on a result; returns (Check, notes)."""
    c = Check()
    notes = []
    l = inst["body"]["semi_axes"]
    b = body(l)
    tm = inst["time"]
    n_nodes = nodes or tm["nodes"]
    act = inst.get("actuation", {"mode": "full"})
    mask = MODES[mode] if mode else (MODES[act["mode"]] if "mode" in act else act["mask"])
    q, u, t = res["q"], res["u"], res["t"]
    N, h = len(q), res["h"]
    c.add("grid: N", abs(N - n_nodes) + abs(len(u) - n_nodes) + abs(len(t) - n_nodes))
    duration = (N - 1) * h
    for k, tk in enumerate(t):
        c.add("grid: t_n = t_0 + n h", abs(tk - t[0] - k * h))
    c.add("grid: duration", abs(res["duration"] - duration))
    if tm.get("free", False):
        lo, hi = tm["duration_bounds"]
        c.add("time-free bounds", max(lo - duration, duration - hi, 0.0))
    else:
        c.add("grid: fixed duration", abs(duration - tm["duration"]))

    # body parameters as dmoc reports them
    p = res.get("params", {})
    for i in range(3):
        for key, val in ((f"m{i + 1}", b["M"][i]), (f"j{i + 1}", b["J"][i]), (f"a{i + 1}", b["a"][i])):
            if key in p:
                c.add("body parameters (relative)", abs(p[key] - val) / abs(val))
    notes.append(f"alpha0+beta0+gamma0 - 2 = {sum(b['coef']) - 2.0:.2e}")

    qi, vi = inst["start"]["q"], inst["start"]["qdot"]
    for i in range(6):
        c.add("q_0 = q_I", abs(q[0][i] - qi[i]))
    f = [force(q[k], u[k]) for k in range(N)]
    fpm = [[0.25 * h * (f[k][i] + f[k + 1][i]) for i in range(6)] for k in range(N - 1)]  # (A16)
    D1 = [d1(b, q[k], q[k + 1], h) for k in range(N - 1)]
    D2 = [d2(b, q[k], q[k + 1], h) for k in range(N - 1)]
    p_i = momentum(b, qi, vi)
    for i in range(6):
        c.add("(A14) start", abs(p_i[i] + D1[0][i] + fpm[0][i]))
    for k in range(1, N - 1):
        for i in range(6):
            c.add("(A13) interior", abs(D2[k - 1][i] + D1[k][i] + fpm[k - 1][i] + fpm[k][i]))

    end = inst["end"]
    last = q[N - 1]
    if "nose" in end:
        r = rotation(*last[3:])
        for i in range(3):
            nose = last[i] + (r[i][0] * l[0]).real
            c.add("nose at s_F", abs(nose - end["nose"][i]))
            if "final_nose" in res:
                c.add("reported final_nose", abs(res["final_nose"][i] - nose))
    else:
        for i in range(6):
            c.add("q_{N-1} = q_F", abs(last[i] - end["q"][i]))
    v_end = end.get("qdot", res["final_qdot"])
    if "qdot" in end:
        for i in range(6):
            c.add("final_qdot = prescribed", abs(res["final_qdot"][i] - end["qdot"][i]))
    p_f = momentum(b, last, v_end)
    for i in range(6):
        c.add("(A15) end" if "qdot" in end else "(A15) final_qdot", abs(-p_f[i] + D2[N - 2][i] + fpm[N - 2][i]))

    for k in range(N):
        c.add("pitch |theta| <= 84 deg", max(abs(q[k][4]) - PITCH_LIMIT, 0.0))
        for i in range(6):
            if not mask[i]:
                c.add("masked controls zero", abs(u[k][i]))
    cost = h * sum((0.5 if k in (0, N - 1) else 1.0) * running_cost(b, u[k]) for k in range(N))
    objective = cost + (tm["time_weight"] * duration if tm.get("free", False) else 0.0)
    c.add("cost C_d (relative)", abs(res["cost"] - cost) / max(abs(cost), 1e-300))
    c.add("objective (relative)", abs(res["objective"] - objective) / max(abs(objective), 1e-300))
    return c, notes


RELATIVE_TOL = 1e-10  # for the groups marked "(relative)": body parameters, cost, objective


def failures(c, tol):
    """The groups beyond their tolerance: (group, violation, limit)."""
    bad = []
    for g, v in c.groups.items():
        limit = RELATIVE_TOL if g.endswith("(relative)") else tol
        if not v <= limit:
            bad.append((g, v, limit))
    return bad


def check_files(toml_path, json_path, nodes, mode, tol, verbose=True):
    with open(toml_path, "rb") as fh:
        inst = tomllib.load(fh)
    with open(json_path) as fh:
        res = json.load(fh)
    c, notes = check(inst, res, nodes, mode)
    bad = failures(c, tol)
    if verbose:
        print(f"{json_path}: status {res['status']}, objective {res['objective']:.10g}, "
              f"N = {len(res['q'])}, h = {res['h']:.6g}")
        for g, v in c.groups.items():
            print(f"  {g:<30} {v:.3e}{'  FAIL' if any(x[0] == g for x in bad) else ''}")
        for note in notes:
            print(f"  {note}")
    return res, bad, c


def sweep(args):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import robustness  # the instance generator of the robustness sweep

    draw = robustness.DRAWS[args.spread]
    rng = random.Random(args.seed)
    extra = args.args.split()
    # The check needs the --nodes and --mode the strikes are solved with.
    given = dict(zip(extra, extra[1:]))
    nodes = int(given["--nodes"]) if "--nodes" in given else None
    mode = given.get("--mode")
    tmp = tempfile.mkdtemp(prefix="dmoc_spec_check_")
    worst = {}
    failed, solved, not_optimal = [], 0, []
    print(f"{'instance':<14} {'status':<22} {'objective':>16} {'s':>6}  largest violation")
    for i in range(args.count):
        for kind in robustness.KINDS:
            name = f"{args.seed}_{i}_{kind}"
            path = os.path.join(tmp, name + ".toml")
            with open(path, "w") as fh:
                fh.write(draw(rng, kind))
            out = path + ".json"
            t0 = time.time()
            p = subprocess.run([args.binary, "fish", "strike", path, "--out", out] + extra,
                               capture_output=True, text=True, timeout=900)
            wall = time.time() - t0
            if not os.path.exists(out):
                msg = (p.stderr.strip().splitlines() or ["no output"])[-1]
                print(f"{name:<14} error: {msg[:90]}")
                not_optimal.append(name)
                continue
            res, bad, c = check_files(path, out, nodes, mode, args.tol, verbose=False)
            status = res["status"]
            if status != "optimal":
                not_optimal.append(name)
            else:
                solved += 1
                for g, v in c.groups.items():
                    worst[g] = max(worst.get(g, 0.0), v)
                if bad:
                    failed.append((name, bad))
            top = max(((v, g) for g, v in c.groups.items() if not g.endswith("(relative)")),
                      default=(0.0, ""))
            print(f"{name:<14} {status:<22} {res['objective']:>16.6f} "
                  f"{wall:>6.2f}  {top[0]:.2e} {top[1]}{'  FAIL' if bad else ''}")
    print(f"\n{solved} optimal, {len(not_optimal)} not optimal {not_optimal}, "
          f"{len(failed)} optimal results violating the spec; instances in {tmp}")
    print("largest over the optimal results:")
    for g, v in sorted(worst.items()):
        print(f"  {g:<30} {v:.3e}")
    for name, bad in failed:
        print(f"FAIL {name}: " + ", ".join(f"{g} {v:.3e} > {lim:.0e}" for g, v, lim in bad))
    return 1 if failed or not_optimal else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("instance", nargs="?", help="the instance TOML file")
    ap.add_argument("result", nargs="?", help="the result JSON of `dmoc fish strike --out`")
    ap.add_argument("--nodes", type=int, help="the --nodes the strike was solved with")
    ap.add_argument("--mode", choices=sorted(MODES), help="the --mode the strike was solved with")
    ap.add_argument("--tol", type=float, default=1e-8,
                    help="largest absolute violation of an equation or bound (default 1e-8)")
    ap.add_argument("--sweep", action="store_true", help="draw, solve and check random instances")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=1, help="instances of every kind (sweep)")
    ap.add_argument("--spread", choices=["exotic", "paper", "wide"], default="paper",
                    help="the instances' distribution (robustness.py)")
    ap.add_argument("--binary",
                    default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                         "../../target/release/dmoc"),
                    help="the dmoc program (sweep; default: this checkout's release build)")
    ap.add_argument("--args", default="",
                    help="more arguments for dmoc fish strike (sweep), as robustness.py --args")
    a = ap.parse_args()
    if a.sweep:
        if not os.path.exists(a.binary):
            ap.error(f"{a.binary} not found: run `cargo build --release` first, or give --binary")
        return sweep(a)
    if not (a.instance and a.result):
        ap.error("give INSTANCE.toml and RESULT.json, or --sweep")
    res, bad, _ = check_files(a.instance, a.result, a.nodes, a.mode, a.tol)
    if res["status"] != "optimal":
        print(f"the result is not optimal ({res['status']}): its constraints need not hold")
        return 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
