#!/usr/bin/env python3
"""How often the default multistart of `dmoc fish strike` misses the best optimum.

Draws random fish instances of every kind (full terminal with each actuation
mode, fixed end velocity, head-only terminal, time-free), solves each with the
default multistart and with a wider one (`--multistart K`, default 40: the twelve
shaped starts and K - 10 seeded random ones), and reports per instance both
statuses, both costs, how many starts reached the best, and the time. An
instance is flagged `MISSED` when the wide multistart found a cheaper optimum
than the default, `NOT-OPTIMAL` when the default ended without an optimum;
`cheaper ... but under-resolved` when the wide optimum is cheaper but fails the
resolution check of `dmoc fish strike` (an artefact of the grid, not counted
as a miss), `default under-resolved` when the default's own optimum fails it.
Writes a CSV next to the table.

    cargo build --release
    problems/benches/robustness.py --seed 1 --count 4 --out robustness.csv
    problems/benches/robustness.py --seed 2 --count 1 --args "--nodes 80"

Instances are drawn inside the paper's ranges: semi-axes L1 in [3.5, 5],
L2 in [0.3, 0.5], L3 in [0.7, 1] cm; cruising at 6-12 cm/s with small start
angles; targets within a few centimetres; durations 0.4-0.9 s; N = 40.
`--spread wide` draws harder ones: final yaw up to 2.5 rad and roll up to
1.2 rad (targets behind the fish), start angles up to 0.4 rad with roll and
yaw rates, targets up to 6 cm away, durations 0.35-1.1 s, N in {20, 30, 40}
(the free duration's weight 1e4, 1e5 or 3e5); there the cheapest strikes
often pitch over towards the 84 degree bound. `--spread exotic` draws the
combinations neither draws: any actuation (`full`, `rua`, `eua` or one of
seven masks) with every kind, a head-only terminal with a prescribed final
velocity half the time, free durations with random bounds (the initial
duration may lie outside them), N from 3 to 60, bodies of 2.5-7 cm, starts
off the origin turning in all three angles.
"""

import argparse
import csv
import json
import os
import random
import subprocess
import sys
import tempfile
import time

KINDS = ["full", "rua", "eua", "nose", "free", "qdot"]


def instance(rng, kind):
    axes = [rng.uniform(3.5, 5.0), rng.uniform(0.3, 0.5), rng.uniform(0.7, 1.0)]
    q0 = [0, 0, 0] + [rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2)]
    qd0 = [rng.uniform(6, 12), rng.uniform(-1, 1), rng.uniform(-2, 1), 0, 0, 0]
    qf = [rng.uniform(-4, 2), rng.uniform(-2, 2), rng.uniform(-0.5, 2),
          rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5), rng.uniform(-0.8, 0.8)]
    duration = rng.uniform(0.4, 0.9)
    return render(rng, kind, axes, duration, 40, ("1.0e5", 0.2, 1.5), q0, qd0, qf)


def wide_instance(rng, kind):
    axes = [rng.uniform(3.8, 5.2), rng.uniform(0.35, 0.5), rng.uniform(0.75, 1.1)]
    q0 = [0, 0, 0] + [rng.uniform(-0.3, 0.3), rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.3)]
    speed = rng.uniform(4, 14)
    qd0 = [speed * rng.uniform(0.8, 1), rng.uniform(-2, 2), rng.uniform(-3, 2),
           rng.uniform(-0.5, 0.5), 0, rng.uniform(-0.5, 0.5)]
    qf = [rng.uniform(-6, 4), rng.uniform(-4, 4), rng.uniform(-1.5, 3),
          rng.uniform(-1.2, 1.2), rng.uniform(-0.8, 0.8), rng.uniform(-2.5, 2.5)]
    duration = rng.uniform(0.35, 1.1)
    nodes = rng.choice([20, 30, 40])
    weight = rng.choice([1e4, 1e5, 3e5]) if kind == "free" else None
    return render(rng, kind, axes, duration, nodes, (weight, 0.2, 1.5), q0, qd0, qf)


MASKS = [[True, False, True, True, True, False], [False, True, True, False, True, True],
         [True, True, True, False, True, True], [True, False, True, False, True, True],
         [True, True, True, True, False, True], [True, True, False, True, True, True],
         [True, True, True, True, True, False]]


def exotic_instance(rng, kind):
    """A draw of `--spread exotic`: the kind's terminal, any actuation."""
    axes = [rng.uniform(2.5, 7.0), rng.uniform(0.25, 0.8), rng.uniform(0.5, 1.5)]
    q0 = [rng.uniform(-1, 1) for _ in range(3)] + [rng.uniform(-0.4, 0.4),
                                                   rng.uniform(-0.6, 0.6), rng.uniform(-0.4, 0.4)]
    qd0 = [rng.uniform(-2, 14), rng.uniform(-2, 2), rng.uniform(-3, 2)] + [
        rng.uniform(-1, 1) for _ in range(3)]
    qf = [q0[0] + rng.uniform(-6, 4), q0[1] + rng.uniform(-4, 4), q0[2] + rng.uniform(-2, 3),
          rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(-2.5, 2.5)]
    duration = rng.uniform(0.3, 1.2)
    nodes = rng.choice([3, 4, 5, 8, 12, 25, 40, 60])
    free_time = None
    if kind == "free":
        lo = rng.uniform(0.1, 0.6)
        hi = lo + rng.uniform(0.05, 1.0)
        free_time = (rng.choice([1e3, 1e4, 1e5, 1e6]), lo, hi)
    return render(rng, kind, axes, duration, nodes, free_time, q0, qd0, qf,
                  nose_qdot=0.5, actuation=exotic_actuation)


def exotic_actuation(rng, kind):
    """The `[actuation]` line of an exotic draw: the kind's, else any mode or mask."""
    act = kind if kind in ("rua", "eua") else rng.choice(["full", "rua", "eua", "mask"])
    if act == "mask":
        return f"mask = {str(rng.choice(MASKS)).lower()}"
    return f'mode = "{act}"'


DRAWS = {"paper": instance, "wide": wide_instance, "exotic": exotic_instance}


def render(rng, kind, axes, duration, nodes, free_time, q0, qd0, qf, nose_qdot=0.0,
           actuation=None):
    """The instance file of one draw.

    `free_time` is `(w_T, lower, upper)` of a `free` kind. A `qdot` kind, and a
    `nose` kind with probability `nose_qdot`, draws its final velocity here;
    `actuation(rng, kind)` gives the `[actuation]` line (default: the kind's
    mode, else full), drawn last.
    """
    text = f"[body]\nsemi_axes = {axes}\n[time]\nduration = {duration}\nnodes = {nodes}\n"
    if kind == "free":
        weight, lo, hi = free_time
        text += f"free = true\ntime_weight = {weight}\nduration_bounds = [{lo}, {hi}]\n"
    text += f"[start]\nq = {q0}\nqdot = {qd0}\n[end]\n"
    if kind == "nose":
        text += f"nose = [{qf[0] + axes[0]}, {qf[1]}, {qf[2]}]\n"
    else:
        text += f"q = {qf}\n"
    if kind == "qdot" or (kind == "nose" and nose_qdot > 0 and rng.random() < nose_qdot):
        qdf = [rng.uniform(-8, 8)] + [rng.uniform(-3, 3) for _ in range(5)]
        text += f"qdot = {qdf}\n"
    if actuation is None:
        line = f'mode = "{kind if kind in ("rua", "eua") else "full"}"'
    else:
        line = actuation(rng, kind)
    text += f"[actuation]\n{line}\n"
    return text


def solve(binary, path, extra):
    out = path + ".json"
    t0 = time.time()
    p = subprocess.run([binary, "fish", "strike", path, "--out", out] + extra,
                       capture_output=True, text=True, timeout=900)
    wall = time.time() - t0
    try:
        with open(out) as f:
            r = json.load(f)
        check = r.get("resolution") or {}
        return (r["status"], r["objective"], r["reached_best"], len(r["starts"]), wall,
                check.get("resolved"))
    except (OSError, ValueError, KeyError):
        last = (p.stderr.strip().splitlines() or ["no output"])[-1]
        return f"error: {last[:80]}", float("nan"), 0, 0, wall, None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=4, help="instances per kind")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--binary", default=os.path.join(os.path.dirname(__file__),
                                                     "../../target/release/dmoc"))
    ap.add_argument("--wide", type=int, default=40,
                    help="starts of the wide multistart (12 shaped, the rest random)")
    ap.add_argument("--spread", choices=sorted(DRAWS), default="paper",
                    help="the instances' distribution (see above)")
    ap.add_argument("--args", default="",
                    help="more arguments for both solves, e.g. \"--nodes 80\"")
    ap.add_argument("--out", default="robustness.csv")
    a = ap.parse_args()
    kinds = a.kinds.split(",")
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        sys.exit(f"unknown kind(s) {bad}; known: {KINDS}")
    if not os.path.exists(a.binary):
        sys.exit(f"{a.binary} not found: run `cargo build --release` first")
    rng = random.Random(a.seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        wide = f"{a.wide} starts"
        print(f"{'instance':>12} {'default':>34} {wide:>34}  flag", flush=True)
        for i in range(a.count):
            for kind in kinds:
                text = DRAWS[a.spread](rng, kind)
                path = os.path.join(tmp, f"{a.seed}_{i}_{kind}.toml")
                with open(path, "w") as f:
                    f.write(text)
                extra = a.args.split()
                d = solve(a.binary, path, extra)
                t = solve(a.binary, path, extra + ["--multistart", str(a.wide)])
                flag = ""
                if d[0] != "optimal":
                    flag = "NOT-OPTIMAL"
                elif t[0] == "optimal" and t[1] < d[1] * (1 - 1e-6):
                    flag = f"MISSED by {100 * (d[1] / t[1] - 1):.1f} %"
                    if t[5] is False:
                        # The cheaper optimum fails the resolution check: an
                        # artefact of the grid, not a miss of the default.
                        flag = f"cheaper by {100 * (d[1] / t[1] - 1):.1f} % but under-resolved"
                if d[5] is False:
                    flag = "; ".join(f for f in [flag, "default under-resolved"] if f)
                name = f"{a.seed}_{i}_{kind}"
                print(f"{name:>12} {d[0]:>10} {d[1]:14.4f} {d[2]:>2}/{d[3]:<2} {d[4]:5.2f}s"
                      f" {t[0]:>10} {t[1]:14.4f} {t[2]:>2}/{t[3]:<2} {t[4]:5.2f}s  {flag}", flush=True)
                rows.append(dict(instance=name, kind=kind, default_status=d[0],
                                 default_objective=d[1], default_reached=d[2],
                                 default_starts=d[3], default_seconds=round(d[4], 3),
                                 wide_status=t[0], wide_objective=t[1], wide_reached=t[2],
                                 wide_starts=t[3], wide_seconds=round(t[4], 3),
                                 default_resolved=d[5], wide_resolved=t[5], flag=flag,
                                 toml=text))
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    missed = sum(1 for r in rows if r["flag"].startswith("MISSED"))
    flagged = sum(1 for r in rows if r["flag"])
    print(f"{len(rows)} instances, {missed} missed, {flagged} flagged; table in {a.out}")
    return 1 if any(r["flag"] == "NOT-OPTIMAL" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
