#!/usr/bin/env python3
"""Hylaa 2.0.2 on the ARCH-COMP platoon (PLAD01, PLAA01), beside `platoon verify`.

The same instances as specs/arch/*.toml: states x1..x9 = e1 de1 a1 e2 de2 a2
e3 de3 a3, the leader's acceleration u in [-9, 1] (B = e_2), x(0) = 0,
horizon 20 s, specifications x1, x4, x7 >= -d. Hylaa runs in discrete time
(APPROX_NONE: the input held over each step), at steps 0.1 and 0.02, with a
clock t (t' = 1 through an affine variable) for the switching:

- PLAD01: connected <-> disconnected every 5 s (guards t >= 5, invariants
  t <= 5, t := 0), must-semantics (time-triggered);
- PLAA01: either mode may switch at any time (guards true): Hylaa's
  aggregation (convex hull per step) covers every switching.

Prints one line per instance and step: instance, step, verdict (safe /
unsafe / timeout / error), seconds. Usage:
    python3 tools/hylaa/platoon_arch.py [--steps 0.1,0.02] [--instances PLAD01-BND42,...] [--timeout S]
Install Hylaa first: bash .ci/hylaa-setup.sh
"""

import argparse
import math
import multiprocessing as mp
import sys
import time

import numpy as np

CONNECTED = [
    [0, 1.0, 0, 0, 0, 0, 0, 0, 0],
    [0, 0, -1.0, 0, 0, 0, 0, 0, 0],
    [1.6050, 4.8680, -3.5754, -0.8198, 0.4270, -0.0450, -0.1942, 0.3626, -0.0946],
    [0, 0, 0, 0, 1.0, 0, 0, 0, 0],
    [0, 0, 1.0, 0, 0, -1.0, 0, 0, 0],
    [0.8718, 3.8140, -0.0754, 1.1936, 3.6258, -3.2396, -0.5950, 0.1294, -0.0796],
    [0, 0, 0, 0, 0, 0, 0, 1.0, 0],
    [0, 0, 0, 0, 0, 1.0, 0, 0, -1.0],
    [0.7132, 3.5730, -0.0964, 0.8472, 3.2568, -0.0876, 1.2726, 3.0720, -3.1356],
]
DISCONNECTED = [row[:] for row in CONNECTED]
DISCONNECTED[2] = [1.6050, 4.8680, -3.5754, 0, 0, 0, 0, 0, 0]
DISCONNECTED[5] = [0, 0, 0, 1.1936, 3.6258, -3.2396, 0, 0, 0]

N = 11  # x1..x9, t (clock), a (affine, a' = 0, a = 1)
T, AFF = 9, 10

INSTANCES = {
    "PLAD01-BND42": ("fixed", 42.0),
    "PLAD01-BND30": ("fixed", 30.0),
    "PLAA01-BND42": ("any", 42.0),
    "PLAA01-BND50": ("any", 50.0),
}


def dynamics(rows):
    a = np.zeros((N, N))
    a[:9, :9] = rows
    a[T, AFF] = 1.0  # t' = 1
    return a


def row(i, c):
    r = np.zeros(N)
    r[i] = c
    return r


def make_automaton(switching, dmin):
    from hylaa.hybrid_automaton import HybridAutomaton

    ha = HybridAutomaton()
    modes = {}
    for name, rows in (("connected", CONNECTED), ("disconnected", DISCONNECTED)):
        m = ha.new_mode(name)
        m.set_dynamics(dynamics(rows))
        b = np.zeros((N, 1))
        b[1, 0] = 1.0
        m.set_inputs(b, [[1.0], [-1.0]], [1.0, 9.0])
        if switching == "fixed":
            m.set_invariant([row(T, 1.0)], [5.0])  # t <= 5
        modes[name] = m
    reset = np.identity(N)
    reset[T, T] = 0.0  # t := 0
    for a, b in (("connected", "disconnected"), ("disconnected", "connected")):
        tr = ha.new_transition(modes[a], modes[b])
        if switching == "fixed":
            tr.set_guard([row(T, -1.0)], [-5.0])  # t >= 5
        else:
            tr.set_guard_true()
        tr.set_reset(reset)
    error = ha.new_mode("error")
    for m in modes.values():
        for i in (0, 3, 6):  # x1, x4, x7 <= -d
            tr = ha.new_transition(m, error)
            tr.set_guard([row(i, 1.0)], [-dmin])
    return ha, modes


def run_hylaa(instance, step):
    from hylaa import lputil
    from hylaa.core import Core
    from hylaa.settings import HylaaSettings, PlotSettings
    from hylaa.stateset import StateSet

    switching, dmin = INSTANCES[instance]
    ha, modes = make_automaton(switching, dmin)
    box = [(0.0, 0.0)] * 9 + [(0.0, 0.0), (1.0, 1.0)]
    init = [StateSet(lputil.from_box(box, modes["connected"]), modes["connected"])]
    if switching == "any":  # no communication at all from the start is allowed too
        init.append(StateSet(lputil.from_box(box, modes["disconnected"]), modes["disconnected"]))
    settings = HylaaSettings(step, 20.0)
    settings.stdout = HylaaSettings.STDOUT_NONE
    settings.plot.plot_mode = PlotSettings.PLOT_NONE
    settings.approx_model = HylaaSettings.APPROX_NONE
    settings.stop_on_aggregated_error = False
    settings.make_counterexample = False
    start = time.perf_counter()
    result = Core(ha, settings).run(init)
    secs = time.perf_counter() - start
    verdict = "unsafe" if result.has_concrete_error else ("unknown" if result.has_aggregated_error else "safe")
    return verdict, secs


def worker(instance, step, q):
    import os
    # GLPK prints to the C stdout: keep this script's stdout a clean CSV.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        q.put(run_hylaa(instance, step))
    except Exception as e:  # report, do not hide: the table says "error"
        q.put(("error: " + type(e).__name__ + ": " + str(e)[:120], float("nan")))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", default="0.1,0.02")
    ap.add_argument("--instances", default=",".join(INSTANCES))
    ap.add_argument("--timeout", type=float, default=600.0)
    args = ap.parse_args()
    print("instance,step,tool,verdict,seconds")
    for step in (float(s) for s in args.steps.split(",")):
        for inst in args.instances.split(","):
            q = mp.Queue()
            p = mp.Process(target=worker, args=(inst, step, q))
            p.start()
            p.join(args.timeout)
            if p.is_alive():
                p.terminate()
                p.join()
                verdict, secs = "timeout", args.timeout
            else:
                verdict, secs = q.get()
            secs = "" if math.isnan(secs) else f"{secs:.3f}"
            print(f"{inst},{step},hylaa-2.0.2,{verdict},{secs}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
