#!/usr/bin/env python3
"""Two `dmoc` binaries' default strikes side by side, on the same random instances.

The check behind a solver change: draws random fish instances as
`robustness.py` draws them (`--spread paper|wide|exotic`, every kind), runs
`dmoc fish strike FILE --verbose` with the base binary and with the new one
(the order alternating per instance, so that a machine whose speed drifts
slows both alike), and reports per instance both statuses and objectives,
how many solves (starts, hops, refinements) ended other than optimal, how
many feasibility-restoration steps they took, and the wall time. A row is
flagged `cheaper` or `costlier` when the new optimum differs from the base
one by more than 1e-6 relative, `status` when the reported statuses differ.
Writes a CSV next to the table; the exit code is 1 when the new binary ends
without an optimum where the base one found one.

    cargo build --release
    git worktree add /tmp/base REV && cargo build --release --manifest-path /tmp/base/Cargo.toml
    problems/benches/compare.py --base /tmp/base/target/release/dmoc --seed 7102 --spread wide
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

import robustness


def run(binary, path, extra):
    """One default strike: status, objective, failed solves, restoration steps, wall time."""
    out = path + ".json"
    if os.path.exists(out):
        os.remove(out)
    t0 = time.time()
    p = subprocess.run([binary, "fish", "strike", path, "--out", out, "--verbose",
                        "--progress", "never"] + extra,
                       capture_output=True, text=True, timeout=1800)
    wall = time.time() - t0
    lines = p.stdout.splitlines() + p.stderr.splitlines()
    # The solver's log: one `status:` line per solve, one row per iteration
    # whose last column is the step kind (`rest` for a restoration step).
    failed = sum(1 for l in lines if l.startswith("status:") and not l.startswith("status: optimal"))
    rest = sum(1 for l in lines if l.rstrip().endswith(" rest"))
    try:
        with open(out) as f:
            r = json.load(f)
        return r["status"], float(r["objective"]), failed, rest, wall
    except (OSError, ValueError, KeyError):
        last = (p.stderr.strip().splitlines() or ["no output"])[-1]
        return f"error: {last[:60]}", float("nan"), failed, rest, wall


def flag(base, new):
    """How the new result compares with the base one."""
    if base[0] != new[0]:
        return "status"
    if base[0] != "optimal":
        return ""
    if new[1] < base[1] * (1 - 1e-6):
        return f"cheaper by {100 * (1 - new[1] / base[1]):.2f} %"
    if new[1] > base[1] * (1 + 1e-6):
        return f"costlier by {100 * (new[1] / base[1] - 1):.2f} %"
    return ""


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the dmoc binary to compare against")
    ap.add_argument("--new", default=os.path.join(here, "../../target/release/dmoc"),
                    help="the changed dmoc binary (default: this checkout's release build)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=2, help="instances per kind")
    ap.add_argument("--kinds", default=",".join(robustness.KINDS))
    ap.add_argument("--spread", choices=sorted(robustness.DRAWS), default="paper")
    ap.add_argument("--args", default="", help="more arguments for both, e.g. \"--nodes 80\"")
    ap.add_argument("--out", default="compare.csv")
    a = ap.parse_args()
    kinds = a.kinds.split(",")
    unknown = [k for k in kinds if k not in robustness.KINDS]
    if unknown:
        sys.exit(f"unknown kind(s) {unknown}; known: {robustness.KINDS}")
    for b in (a.base, a.new):
        if not os.path.exists(b):
            sys.exit(f"{b} not found")
    if a.count < 1:
        sys.exit("--count must be at least 1")
    rng = random.Random(a.seed)
    extra = a.args.split()
    rows = []
    print(f"{'instance':>14} {'base':>37} {'new':>37}  flag", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.count):
            for kind in kinds:
                text = robustness.DRAWS[a.spread](rng, kind)
                name = f"{a.seed}_{i}_{kind}"
                path = os.path.join(tmp, name + ".toml")
                with open(path, "w") as f:
                    f.write(text)
                if len(rows) % 2 == 0:
                    base = run(a.base, path, extra)
                    new = run(a.new, path, extra)
                else:
                    new = run(a.new, path, extra)
                    base = run(a.base, path, extra)
                fl = flag(base, new)
                cell = lambda r: f"{r[0]:>10} {r[1]:14.6f} {r[2]:>2}f {r[3]:>3}r {r[4]:5.2f}s"
                print(f"{name:>14} {cell(base)} {cell(new)}  {fl}", flush=True)
                rows.append(dict(instance=name, kind=kind, flag=fl,
                                 **{f"{who}_{k}": v for who, r in (("base", base), ("new", new))
                                    for k, v in zip(("status", "objective", "failed_solves",
                                                     "restoration_steps", "seconds"),
                                                    (r[0], r[1], r[2], r[3], round(r[4], 3)))},
                                 toml=text))
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    total = lambda who, k: sum(r[f"{who}_{k}"] for r in rows)
    same = sum(1 for r in rows if not r["flag"])
    print(f"{len(rows)} instances, {same} the same; failed solves {total('base', 'failed_solves')}"
          f" → {total('new', 'failed_solves')}, restoration steps"
          f" {total('base', 'restoration_steps')} → {total('new', 'restoration_steps')},"
          f" wall time {total('base', 'seconds'):.1f} → {total('new', 'seconds'):.1f} s;"
          f" table in {a.out}")
    lost = [r["instance"] for r in rows
            if r["base_status"] == "optimal" and r["new_status"] != "optimal"]
    if lost:
        print(f"the new binary found no optimum on {lost}")
    return 1 if lost else 0


if __name__ == "__main__":
    sys.exit(main())
