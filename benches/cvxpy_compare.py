#!/usr/bin/env python3
"""Solve the sweep problems that `cargo bench --bench sweep` exported with CVXPY + Clarabel,
the tool a Python user would pick, and compare with handsyn's optimal values.

Run (from the repository root):
    cargo bench --bench sweep
    pip install cvxpy clarabel
    python3 benches/cvxpy_compare.py [target/sweep-sample.json]

Prints per-problem times for both, the ratio of full-sweep times (CVXPY's per-problem time times
the sweep's 4 programs per subset, against the full sweep the bench measured), and the largest
relative difference in optimal values,
|a - b| / max(|a|, |b|) over problems with |value| > 1e-6 (absolute difference below that,
where force-closure margins of non-force-closure subsets are zero up to solver noise).
"""
import json
import sys
import time

import cvxpy as cp
import numpy as np


# Clarabel's defaults stop at absolute gaps of 1e-8, a relative 1e-5 on force-closure margins
# of ~1e-3; handsyn's dense solver stops at 1e-11 absolute / 1e-10 relative, so compare at
# matched accuracy.
TOLERANCES = dict(tol_gap_abs=1e-11, tol_gap_rel=1e-10, tol_feas=1e-9)


def build(p):
    E = np.array(p["basis"], dtype=float)
    c, m = E.shape
    y = cp.Variable(m)
    f = E @ y
    cons = []
    t = None
    if p["kind"] == "fc":
        t = cp.Variable()
    off = 0
    normals = []
    for cone in p["cones"]:
        model, mu = cone["model"], cone["mu"]
        if model == "PCWF":
            fn = f[off + 2]
            margin_rhs = mu * fn - (t if t is not None else 0)
            cons.append(cp.norm(f[off:off + 2]) <= margin_rhs)
            normals.append(fn)
            off += 3
        elif model == "FPC":
            fn = f[off]
            cons.append(fn >= (t if t is not None else 0))
            normals.append(fn)
            off += 1
        else:
            raise SystemExit(f"model {model} not handled by this script")
    if p["kind"] == "fc":
        cons += [fn >= t for fn in normals]
        cons.append(sum(normals) <= 1)
        return cp.Problem(cp.Maximize(t), cons)
    cons += [fn >= p["f_min"] for fn in normals]
    W = np.array(p["weight"], dtype=float)
    return cp.Problem(cp.Minimize(cp.norm(W @ f)), cons)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "target/sweep-sample.json"
    sample = json.load(open(path))
    problems = sample["problems"]
    worst_rel, worst_abs, t_py, t_rs, n = 0.0, 0.0, 0.0, 0.0, 0
    for p in problems:
        prob = build(p)
        t0 = time.perf_counter()
        prob.solve(solver=cp.CLARABEL, **TOLERANCES)
        t_py += time.perf_counter() - t0
        t_rs += p["rust_seconds"]
        a, b = p["value"], prob.value
        if a is None or prob.status not in ("optimal", "optimal_inaccurate"):
            if (a is None) != (prob.status not in ("optimal", "optimal_inaccurate")):
                print(f"status differs: {p['kind']} {p['object']} mask {p['mask']}: handsyn {p['status']}, cvxpy {prob.status}")
            continue
        n += 1
        if max(abs(a), abs(b)) > 1e-6:
            worst_rel = max(worst_rel, abs(a - b) / max(abs(a), abs(b)))
        else:
            worst_abs = max(worst_abs, abs(a - b))
    print(f"{len(problems)} problems ({n} with optimal values on both sides)")
    print(f"per problem: handsyn {1e3 * t_rs / len(problems):.3f} ms, CVXPY + Clarabel {1e3 * t_py / len(problems):.3f} ms")
    print(f"largest relative difference in optimal values: {worst_rel:.2e}; largest absolute difference near zero: {worst_abs:.2e}")
    sweep = sample.get("full_sweep")
    if sweep:
        # every subset's four programs solved one by one with CVXPY, what a Python user would
        # run, against handsyn's full sweep as measured by the bench (shortcuts and all)
        count = sweep["objects"] * sweep["subsets"] * 4
        t_cvxpy = count * t_py / len(problems)
        print(
            f"full default sweep ({sweep['objects']} objects x {sweep['subsets']} subsets x 4 programs): "
            f"handsyn {sweep['seconds']:.1f} s on {sweep['threads']} threads (measured); "
            f"CVXPY + Clarabel ~{t_cvxpy:.0f} s on one core ({t_cvxpy / 3600:.1f} h, extrapolated); "
            f"ratio {t_cvxpy / sweep['seconds']:.0f}x"
        )
    sys.exit(0 if worst_rel < 1e-6 else 1)


if __name__ == "__main__":
    main()
