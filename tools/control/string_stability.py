#!/usr/bin/env python3
"""python-control's H-infinity norms of the systems `platoon stability` certifies.

For each bundled Plexe controller (and ACC with a 0.8 s time gap, which is
not string stable, and the authors' Rajamani platoon in doubles), in
discrete and continuous time:

- the transfer Gamma that `platoon stability --format json` extracted from
  the model's own code (num, den in z or s, constant term first), and
  python-control's `system_norm(sys, p='inf')` of it (float, uncertified);
- in continuous time, Gamma written from the published closed forms with
  Plexe's default parameters (an independent check of the extraction), and
  its norm:
    ACC (Rajamani eq. 6.18 with the lag):  (s + l) / (tau T s^3 + T s^2 + (1 + l T) s + l)
    CACC (Rajamani eq. 7.39, V2V u_prec):  (a1 (tau s^3 + s^2) - a3 s - a5) / (tau s^3 + s^2 - (a3 + a4) s - a5)
    PLOEG (Ploeg et al. 2011):             1 / (T s + 1)
    FLATBED (differenced):                 (kv s + kp) / (tau s^3 + (1 + ka) s^2 + (kv + kp T) s + kp)
    Rajamani (point masses, sec. 7.8):     (a1 s^2 - a3 s - a5) / (s^2 - (a3 + a4) s - a5)
  and for ACC the smallest time gap with norm <= 1 + 1e-9 by float
  bisection (the closed form says T >= 2 tau).

Writes the JSON reference tests/data/control/reference.json (or --out);
`--check` compares a fresh run with the committed file instead (the
coefficients to 1e-9, python-control's norms to 1e-6 relative) and exits 1
on a difference. The CLI: $PLATOON_BIN, else
target/release/platoon. Install python-control: bash .ci/control-setup.sh
"""

import argparse
import json
import math
import os
import subprocess
import sys

import control

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REFERENCE = os.path.join(ROOT, "tests", "data", "control", "reference.json")
TOL = 1e-10
TAU = 0.5

CASES = [
    ("acc", "plexe/acc", []),
    ("acc-0.8", "plexe/acc", ["--set", "controller.headway=0.8"]),
    ("cacc-plexe", "plexe/cacc", []),
    ("ploeg", "plexe/ploeg", []),
    ("flatbed", "plexe/flatbed", []),
    # The authors' Rajamani CACC on point masses (Jacobi master), in doubles.
    ("rajamani", "paper/nominal", ["--set", "precision=f64"]),
]


def cli():
    return os.environ.get("PLATOON_BIN") or os.path.join(ROOT, "target", "release", "platoon")


def extracted(spec, extra):
    """The reports of `platoon stability SPEC --format json`."""
    out = subprocess.run(
        [cli(), "stability", spec, "--format", "json", *extra],
        capture_output=True, text=True, check=False,
    )
    if out.returncode not in (0, 10):
        sys.exit(f"platoon stability {spec} failed ({out.returncode}): {out.stderr}")
    return json.loads(out.stdout)["reports"]


def without_z_factors(p):
    """p(z) / z^k: |z| = 1 on the unit circle, so |Gamma| is unchanged (and
    python-control refuses discrete poles at z = 0 without Slycot)."""
    k = 0
    while k < len(p) - 1 and p[k] == 0:
        k += 1
    return p[k:]


def hinf(num, den, dt=None):
    """python-control's H-infinity norm; coefficients constant term first."""
    if dt is not None:
        num, den = without_z_factors(num), without_z_factors(den)
    sys_ = control.tf(num[::-1], den[::-1]) if dt is None else control.tf(num[::-1], den[::-1], dt)
    return float(control.system_norm(sys_, p="inf", tol=TOL))


def cacc_weights(c1=0.5, xi=1.0, wn=0.2):
    root = math.sqrt(xi * xi - 1.0)
    return [1 - c1, c1, -(2 * xi - c1 * (xi + root)) * wn, -(xi + root) * wn * c1, -wn * wn]


def closed_form(name):
    """(num, den) in s, constant term first, from the literature."""
    if name.startswith("acc"):
        t, lam = (0.8 if name == "acc-0.8" else 1.5), 0.1
        return acc_closed(t, lam)
    if name == "cacc-plexe":
        a1, _, a3, a4, a5 = cacc_weights()
        return [-a5, -a3, a1, a1 * TAU], [-a5, -(a3 + a4), 1.0, TAU]
    if name == "ploeg":
        return [1.0], [1.0, 0.5]
    if name == "rajamani":
        a1, _, a3, a4, a5 = cacc_weights()
        return [-a5, -a3, a1], [-a5, -(a3 + a4), 1.0]
    ka, kv, kp, t = 2.4, 0.6, 12.0, 4.0
    return [kp, kv], [kp, kv + kp * t, 1 + ka, TAU]


def acc_closed(t, lam=0.1):
    return [lam, 1.0], [lam, 1 + lam * t, t, TAU * t]


def acc_min_gap():
    """The smallest T with python-control's norm <= 1 + 1e-9 (float bisection)."""
    lo, hi = 0.1, 1.5
    while hi - lo > 1e-4:
        mid = 0.5 * (lo + hi)
        if hinf(*acc_closed(mid)) <= 1 + 1e-9:
            hi = mid
        else:
            lo = mid
    return [lo, hi]


def normalised(num, den):
    lead = den[-1]
    return [c / lead for c in num], [c / lead for c in den]


def reference():
    rows = []
    for name, spec, extra in CASES:
        for r in extracted(spec, extra):
            dt = r["h"] if r["time"] == "discrete" else None
            row = {
                "case": name,
                "time": r["time"],
                "h": dt,
                "num": r["num"],
                "den": r["den"],
                "hinf": hinf(r["num"], r["den"], dt),
            }
            if dt is None:
                num, den = normalised(*closed_form(name))
                row["closed_form"] = {"num": num, "den": den, "hinf": hinf(num, den)}
            rows.append(row)
    return {
        "tool": f"python-control {control.__version__} system_norm(p='inf', tol={TOL})",
        "acc_continuous_min_time_gap": acc_min_gap(),
        "systems": rows,
    }


# python-control's norms are float iterations whose last digits follow the
# installed numpy/scipy (a norm of exactly 1 came out as 1 - 1.5e-8 on one
# machine and 1 + 2.8e-8 on another): they are compared to 1e-6 relative, the
# accuracy the Rust tests ask of them against the certified norms. The
# transfers' coefficients come from our CLI and are compared to 1e-9.
FLOAT_ITERATED = ("hinf", "acc_continuous_min_time_gap")


def differences(a, b, path=""):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and path.endswith(FLOAT_ITERATED):
        return [] if abs(a - b) <= 1e-6 * (1 + abs(b)) else [f"{path}: {a} vs {b}"]
    if isinstance(a, dict) and isinstance(b, dict):
        keys = (set(a) | set(b)) - {"tool"}
        return [d for k in sorted(keys) for d in differences(a.get(k), b.get(k), f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]")]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return [] if abs(a - b) <= 1e-9 else [f"{path}: {a} vs {b}"]
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=REFERENCE)
    ap.add_argument("--check", action="store_true", help="compare with the committed reference")
    a = ap.parse_args()
    ref = reference()
    if a.check:
        with open(REFERENCE) as f:
            diffs = differences(json.load(f), ref)
        for d in diffs:
            print("string_stability: differs:", d)
        print(f"string_stability: {len(ref['systems'])} systems, {len(diffs)} differences")
        sys.exit(1 if diffs else 0)
    with open(a.out, "w") as f:
        json.dump(ref, f, indent=1)
        f.write("\n")
    for r in ref["systems"]:
        cf = r.get("closed_form", {}).get("hinf")
        print(f"{r['case']:11} {r['time']:10} hinf {r['hinf']:.9f}" + (f"  closed form {cf:.9f}" if cf else ""))


if __name__ == "__main__":
    main()
