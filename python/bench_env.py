"""relplan's Python environments against pyRDDLGym's, side by side in one run.

    python python/bench_env.py [--shared ../shared] [--seconds 0.5] [--num-envs 256] [--json out.json]

For each instance: the time `make` takes, single-environment `step`
throughput (noop actions, reset at the end of each episode), and the
aggregate throughput of `relplan.make_vec` stepping `--num-envs` copies
(`step_matrix`), each the median of five runs with their range. Ratios are
relplan's figure over pyRDDLGym's (for the vector environment: its
aggregate steps/s over pyRDDLGym's single-environment rate). Run it with
nothing else on the machine; the interpreter is the one with both packages
installed (`target/python/venv/bin/python` after `cargo test`).
"""

import argparse
import json
import pathlib
import statistics
import sys
import time
import warnings

import numpy as np

warnings.filterwarnings("ignore")

INSTANCES = [
    ("sysadmin 10", "rddl/ippc2011/sysadmin/mdp", "instance10.rddl"),
    ("game of life 10", "rddl/ippc2011/gameoflife/mdp", "instance10.rddl"),
    ("reservoir 1", "rddl-newer/ippc2023/reservoir", "instance1.rddl"),
    ("hvac 1", "rddl-newer/ippc2023/hvac", "instance1.rddl"),
]
RUNS = 5


def median_range(xs):
    return statistics.median(xs), min(xs), max(xs)


def time_make(make, domain, instance):
    out = []
    for _ in range(RUNS):
        t = time.perf_counter()
        make(domain, instance)
        out.append(time.perf_counter() - t)
    return median_range(out)


def steps_per_second(env, steps):
    env.reset(seed=1)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step({})
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t)


def rate(env, seconds):
    # Size the run once, then time it RUNS times.
    steps = 100
    while True:
        t = time.perf_counter()
        steps_per_second(env, steps)
        if time.perf_counter() - t >= seconds / RUNS or steps >= 1 << 24:
            break
        steps *= 4
    return median_range([steps_per_second(env, steps) for _ in range(RUNS)])


def vec_rate(vec, seconds):
    noop = np.tile(
        np.array([float(a["default_value"]) for a in vec.task.action_fluents()]),
        (vec.num_envs, 1),
    )

    def once(steps):
        vec.reset(seed=1)
        t = time.perf_counter()
        for _ in range(steps):
            vec.step_matrix(noop)
        return steps * vec.num_envs / (time.perf_counter() - t)

    steps = 4
    while True:
        t = time.perf_counter()
        once(steps)
        if time.perf_counter() - t >= seconds / RUNS or steps >= 1 << 20:
            break
        steps *= 4
    return median_range([once(steps) for _ in range(RUNS)])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", default=str(pathlib.Path(__file__).resolve().parents[2] / "shared"))
    ap.add_argument("--seconds", type=float, default=0.5, help="roughly how long each line's five runs take")
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--json", help="also write the figures to this file")
    args = ap.parse_args()

    import pyRDDLGym
    import relplan

    corpus = pathlib.Path(args.shared) / "corpus"
    rows = []
    fmt = "{:<16} {:>26} {:>26} {:>8}"
    print(f"medians of {RUNS} runs (range); ratio = relplan / pyRDDLGym 2.7; vector env: {args.num_envs} copies")
    for label, folder, inst in INSTANCES:
        d = corpus / folder
        dom, ins = str(d / "domain.rddl"), str(d / inst)
        m_py = time_make(pyRDDLGym.make, dom, ins)
        m_rp = time_make(relplan.make, dom, ins)
        s_py = rate(pyRDDLGym.make(dom, ins), args.seconds)
        s_rp = rate(relplan.make(dom, ins), args.seconds)
        v_rp = vec_rate(relplan.make_vec(dom, ins, num_envs=args.num_envs), args.seconds)
        row = {
            "instance": label,
            "make_s": {"pyrddlgym": m_py, "relplan": m_rp, "ratio": m_py[0] / m_rp[0]},
            "step_per_s": {"pyrddlgym": s_py, "relplan": s_rp, "ratio": s_rp[0] / s_py[0]},
            "vec_step_per_s": {"relplan": v_rp, "num_envs": args.num_envs, "ratio": v_rp[0] / s_py[0]},
        }
        rows.append(row)
        print(f"\n{label}")
        print(fmt.format("", "pyRDDLGym", "relplan", "ratio"))
        r = lambda x, f: f"{f(x[0])} ({f(x[1])}-{f(x[2])})"
        print(fmt.format("make (s)", r(m_py, lambda v: f"{v:.4f}"), r(m_rp, lambda v: f"{v:.4f}"), f"{row['make_s']['ratio']:.0f}x"))
        print(fmt.format("step/s", r(s_py, lambda v: f"{v:.0f}"), r(s_rp, lambda v: f"{v:.0f}"), f"{row['step_per_s']['ratio']:.0f}x"))
        print(fmt.format("vector step/s", "–", r(v_rp, lambda v: f"{v:.0f}"), f"{row['vec_step_per_s']['ratio']:.0f}x"))
    goals = [
        ("single env step, at least 30x", min(r["step_per_s"]["ratio"] for r in rows), 30),
        ("vector env aggregate, at least 1000x", min(r["vec_step_per_s"]["ratio"] for r in rows), 1000),
        ("make, at least 20x", min(r["make_s"]["ratio"] for r in rows), 20),
    ]
    print()
    for what, worst, goal in goals:
        print(f"{what}: smallest {worst:.0f}x ({'met' if worst >= goal else 'not met'})")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"python": sys.version.split()[0], "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
