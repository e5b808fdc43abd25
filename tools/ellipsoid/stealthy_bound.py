#!/usr/bin/env python3
"""Ellipsoidal (LMI) bound beside platoon's certified one: the stealthy each-step attacker.

Scenario: `detectors/each-step-radar` (the authors' platoon: leader + 3
Rajamani CACC followers, Jacobi master as in Maestro, forward Euler, h = 0.1
s, 100 s; an attacker adds any offset w_k in [0, 40] m at every step from 10 s
to car1's position as cacc2 receives it; a radar cross-check on car2 with a 3
m tolerance). The question: how small can a gap get, for the unconstrained
attacker and for the stealthy one (the attacks that keep the radar silent)?

What this script computes, on the same linear model:

1. The linear model, written from ../shared/docs/model.md (the Jacobi
   master's one-step delay on every connection, two through the attack unit;
   Euler cars; the Rajamani law): z_{k+1} = A z_k + B w_k + E a(t_{k+1}) + f,
   z = (leader x, v, a; car_i x, v; cacc_i accdes; the attack unit's output).
   It ignores the scenario's float32 rounding of the controller's inputs and
   output ("f32-cacc"): that is the only difference with the simulator, and
   the script checks it is below 1e-3 m (about 1e-5 m in practice) on the
   gaps of simulated runs (`platoon simulate`, with `--sequence` for
   per-step attack values: none, constant 3, constant 40, a random sequence,
   and the witnesses below).
2. The stealthy input set, exactly: at evaluation k+1 cacc2 reads x_prec =
   x1_k + w_k (one step older than the radar's x1_{k+1}), so the radar's
   residual is w_k - h v1_k and the attack is silent iff |w_k - h v1_k| <= 3
   at every judged step. Car1 does not depend on the attack, so this is a
   known time-varying box w_k in [max(0, h v1_k - 3), min(40, h v1_k + 3)],
   about [0, 4.8] m, not [0, 3] (the script checks both edges on the
   simulator: riding the upper edge is silent, 1 mm above it fires).
3. The exact worst case of the linear model: gap_k(w) = gap_k(0) + sum_j
   g_{k-j} w_j with the impulse response g_m = C A^{m-1} B, so the smallest
   gap at step k over every sequence in the box is gap_k(0) + sum_j min(g
   lo_j, g hi_j) (an LP whose solution is a vertex of the box, in closed
   form), attained by the bang-bang witness w_j = lo_j or hi_j by the sign of
   g_{k-j}. The script replays the witness of the worst step through the
   simulator.
4. The standard invariant-ellipsoid bound (Murguia and Ruths; Huisman et al.;
   Yang, Murguia and Lv): write w_k = c_k + r delta_k with |delta_k| <= 1,
   c_k the centre of the box at step k and r the largest half-width. The run
   with the centre input, simulated on the linear model, carries the
   leader's sine profile, the initial transient and the finite horizon
   exactly; the deviation e from it obeys e_{k+1} = A_d e_k + B_d r delta_k,
   e = 0 when the attack starts, on the states the attack reaches (A_d is
   Schur). If P > 0 and a in (0, 1) satisfy the LMI (S-procedure)
       [[A_d' P A_d - a P, A_d' P B_d], [B_d' P A_d, B_d' P B_d - (1 - a)/r^2]] <= 0
   then {e : e' P e <= 1} is invariant and holds every reachable deviation
   at every step, so gap_k >= gap_k(centre) - sqrt(C P^{-1} C') for every k.
   The script minimises C P^{-1} C' (Schur complement [[t, C], [C', P]] >= 0)
   with cvxpy for fixed a, by a line search over a in (rho(A_d)^2, 1), per
   gap. This is a like-for-like lower bound on the smallest gap; it
   over-approximates twice: the ellipsoid covers the whole box
   {|delta| <= 1}^k of input histories by one quadratic constraint per step
   (it holds for every input with sum of weighted delta_k^2 bounded, of which
   the box is a corner-cutting subset), and it is an infinite-horizon
   invariant set (valid at every step and beyond 100 s, so it cannot use the
   finite horizon).
5. platoon's own numbers: `verify` (the certified lower bound: the margin,
   the robustness of the property, on the atom and at the time it names;
   `always[10, 100]` properties for each gap after the attack starts), and
   for the REFUTED unconstrained car1-car2 gap the lower end of `--tube-csv`
   beside its replayed counterexample.

Prints a table; `--json FILE` writes the numbers. Exits 1 when a check fails
(the linear model differs from the simulator, a bound is above a simulated
run, the ellipsoid's LMI does not hold), 2 when the scenario is not of the
shape this script models. The CLI: $PLATOON_BIN, else target/release/platoon.
Install the PyPI dependencies (numpy, scipy, cvxpy with its bundled solvers):
bash .ci/ellipsoid-setup.sh

References:
- C. Murguia, J. Ruths, "On reachable sets of hidden CPS sensor attacks",
  American Control Conference 2018.
- C. Murguia, I. Shames, J. Ruths, D. Nesic, "Security metrics and synthesis
  of secure control systems", Automatica 115, 2020.
- L. Huisman, M. Murguia, R. Carli et al., reachable-set bounds of stealthy
  attacks on CACC platoons (ellipsoidal outer bounds from LMIs).
- T. Yang, C. Murguia, C. Lv, "Risk assessment for connected vehicles under
  stealthy attacks on vehicle-to-vehicle networks", 2022.
- S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, "Linear Matrix
  Inequalities in System and Control Theory", SIAM 1994, sec. 6.1.3
  (reachable sets with unit-peak inputs).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import tomllib
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIO = "detectors/each-step-radar"
# The linear model ignores the float32 rounding of the controller: its gaps
# differ from the simulator's by about 1e-5 m; more than this is a wrong model.
MATCH_TOL = 1e-3
# Below the band's edge, so the f64 residual cannot round past the tolerance.
EDGE = 1e-6


class Unsupported(Exception):
    """The scenario is not of the shape this script models."""


def cli():
    return os.environ.get("PLATOON_BIN") or os.path.join(ROOT, "target", "release", "platoon")


def platoon(*args, codes=(0,)):
    out = subprocess.run([cli(), *args], capture_output=True, text=True)
    if out.returncode not in codes:
        raise RuntimeError(f"platoon {' '.join(args)}: exit {out.returncode}\n{out.stderr}")
    return out.stdout


def read_csv(path):
    """A trace or tube CSV as {column: array} (`#` comment lines skipped)."""
    with open(path) as f:
        lines = [l for l in f.read().splitlines() if l and not l.startswith("#")]
    cols = lines[0].split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    return {c: data[:, i] for i, c in enumerate(cols)}


# ---------------------------------------------------------------- the model


class LinearModel:
    """The scenario's closed loop as an affine map of the Jacobi master's outputs."""

    def __init__(self, spec):
        if spec.get("master") != "jacobi" or spec.get("integrator") != "euler":
            raise Unsupported("this script models the Jacobi master with Euler cars")
        cars = spec["car"]
        atk = spec["attack"]
        if len(atk) != 1 or "each_step" not in atk[0]["value"] or atk[0].get("kind") != "permanent":
            raise Unsupported("one permanent each-step attack expected")
        src, dst = [s.strip() for s in atk[0]["on"].split("->")]
        if not (src.startswith("car") and src.endswith(".x") and dst == f"cacc{int(src[3:-2]) + 1}.x_prec"):
            raise Unsupported("the attack must be on carI.x -> cacc(I+1).x_prec")
        det = spec.get("detector", [])
        if len(det) != 1 or det[0]["kind"] != "radar-gap" or det[0]["on"] != f"car{int(src[3:-2]) + 1}":
            raise Unsupported("one radar-gap detector on the attacked receiver expected")
        g = spec["gains"]
        c = g["C1"] * (g["xi"] + math.sqrt(g["xi"] ** 2 - 1))
        self.a = [1 - g["C1"], g["C1"], -(2 * g["xi"] - c) * g["wn"], -c * g["wn"], -g["wn"] ** 2]
        self.d = g["d"]
        self.h = spec["h"]
        self.steps = round(spec["T"] / spec["h"])
        lead = spec["leader"]
        prof = lead["profile"]
        if prof["kind"] != "sine":
            raise Unsupported("a sine leader profile expected")
        self.prof = prof
        self.n = len(cars)
        self.lens = [lead.get("length", 4.0)] + [cr.get("length", 4.0) for cr in cars]
        self.attacked = int(src[3:-2])  # car index I (1-based) whose x is altered
        self.lo, self.hi = atk[0]["value"]["each_step"]
        self.attack_name = atk[0]["name"]
        self.tolerance = float(det[0]["tolerance"])
        self.detector_name = det[0]["name"]
        self.z0 = np.array(
            [lead["x0"], lead["v0"], self.accel(0)]
            + [v for cr in cars for v in (cr["x0"], cr["v0"])]
            + [0.0] * self.n
            + [0.0]
        )
        self._build()

    # state layout: leader x, v, a | car_i x, v (i = 1..n) | cacc_i u | attack output y
    def X(self, i):
        return 0 if i == 0 else 3 + 2 * (i - 1)

    def V(self, i):
        return 1 if i == 0 else 4 + 2 * (i - 1)

    def U(self, i):
        return 3 + 2 * self.n + (i - 1)

    @property
    def Y(self):
        return 3 + 3 * self.n

    def accel(self, k):
        p = self.prof
        t = k * self.h
        return p["offset"] + p["amplitude"] * math.sin(2 * math.pi * p["frequency"] * t + p["phase"])

    def _build(self):
        n, h = self.n, self.h
        a1, a2, a3, a4, a5 = self.a
        dim = 4 + 3 * n
        A = np.zeros((dim, dim))
        f = np.zeros(dim)
        # leader: x' = x + h v, v' = v + h a(t_k), a' = a(t_{k+1}) (through E)
        A[0, 0], A[0, 1], A[1, 1], A[1, 2] = 1, h, 1, h
        for i in range(1, n + 1):
            x, v, u = self.X(i), self.V(i), self.U(i)
            A[x, x], A[x, v], A[v, v], A[v, u] = 1, h, 1, h
            # accdes_{k+1} = law(outputs at k); the "prec" of cacc1 is the leader
            acc_prec = 2 if i == 1 else self.U(i - 1)
            xp = self.Y if i == self.attacked + 1 else self.X(i - 1)
            vp = self.V(i - 1)
            A[u, acc_prec] += a1
            A[u, 2] += a2
            A[u, v] += a3 + a4
            A[u, vp] -= a3
            A[u, 1] -= a4
            A[u, x] += a5
            A[u, xp] -= a5
            f[u] = a5 * (self.lens[i - 1] + self.d)
        # the attack unit: y_{k+1} = x_I(k) + w_k
        A[self.Y, self.X(self.attacked)] = 1
        B = np.zeros(dim)
        B[self.Y] = 1
        E = np.zeros(dim)
        E[2] = 1
        self.A, self.B, self.E, self.f = A, B, E, f

    def gap_row(self, i):
        """gap.car_i = x_{i-1} - x_i - len_{i-1}: (row, constant)."""
        c = np.zeros(len(self.z0))
        c[self.X(i - 1)], c[self.X(i)] = 1, -1
        return c, -self.lens[i - 1]

    def run(self, w):
        """States at steps 0..N for the attack values w_0..w_{N-1} (0 where inactive)."""
        z = np.empty((self.steps + 1, len(self.z0)))
        z[0] = self.z0
        for k in range(self.steps):
            z[k + 1] = self.A @ z[k] + self.B * w[k] + self.E * self.accel(k + 1) + self.f
        return z

    def gap(self, z, i):
        c, c0 = self.gap_row(i)
        return z @ c + c0

    def deviation(self):
        """(A_d, B_d, indices): the states the attack reaches, where A_d is Schur."""
        reach = np.zeros(len(self.z0), bool)
        v = self.B.copy()
        for _ in range(len(self.z0)):
            reach |= np.abs(v) > 0
            v = self.A @ v
        idx = np.flatnonzero(reach)
        return self.A[np.ix_(idx, idx)], self.B[idx], idx

    def impulse(self, i):
        """g_m = C A^{m-1} B, m = 0..N (g_0 = 0): gap.car_i's response to w_j at step j + m."""
        c, _ = self.gap_row(i)
        g = np.zeros(self.steps + 1)
        v = self.B.copy()
        for m in range(1, self.steps + 1):
            g[m] = c @ v
            v = self.A @ v
        return g


# ------------------------------------------------------------ the analyses


def worst_case(model, i, nominal_gap, lo, hi):
    """Exact smallest gap.car_i at every step over the box [lo_j, hi_j]; the witness of the worst step."""
    g = model.impulse(i)
    N = model.steps
    wc = nominal_gap.copy()
    for k in range(1, N + 1):
        j = np.arange(k)
        gk = g[k - j]
        wc[k] += np.sum(np.minimum(gk * lo[j], gk * hi[j]))
    return wc


def witness(model, i, k, lo, hi):
    """The bang-bang sequence that attains the smallest gap.car_i at step k."""
    g = model.impulse(i)
    w = lo.copy()
    for j in range(k):
        if g[k - j] < 0:
            w[j] = hi[j]
    return w


def ellipsoid_support(Ad, Bd, c, grid=40):
    """min over a, P of sqrt(c P^{-1} c') for the unit-peak input (r = 1), and the best a."""
    import cvxpy as cp

    n = len(Bd)
    rho = max(abs(np.linalg.eigvals(Ad)))
    if rho >= 1:
        raise RuntimeError(f"the deviation dynamics are not Schur (spectral radius {rho})")
    Bc = Bd.reshape(n, 1)
    cc = c.reshape(1, n)

    def solve(a):
        # In Q = P^{-1} (a congruence of the LMI's Schur complement):
        # [[a Q, 0, Q A'], [0, 1 - a, B'], [A Q, B, Q]] >= 0, support^2 = c Q c'.
        Q = cp.Variable((n, n), symmetric=True)
        z = np.zeros((n, 1))
        M = cp.bmat([[a * Q, z, Q @ Ad.T], [z.T, (1 - a) * np.eye(1), Bc.T], [Ad @ Q, Bc, Q]])
        prob = cp.Problem(cp.Minimize(cc @ Q @ cc.T), [(M + M.T) / 2 >> 0])
        try:
            with warnings.catch_warnings():
                # "inaccurate" solutions are refused below, on the numbers
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return math.inf, None
        if prob.status != "optimal" or Q.value is None:
            return math.inf, None
        Qv = (Q.value + Q.value.T) / 2
        # Checked on the numbers themselves, in the P form: P = Q^{-1} > 0 and
        # [[A'PA - aP, A'PB], [B'PA, B'PB - (1 - a)]] <= 0 (relative residual).
        if min(np.linalg.eigvalsh(Qv)) <= 0:
            return math.inf, None
        Pv = np.linalg.inv(Qv)
        Pv = (Pv + Pv.T) / 2
        Mv = np.block([[Ad.T @ Pv @ Ad - a * Pv, Ad.T @ Pv @ Bc], [Bc.T @ Pv @ Ad, Bc.T @ Pv @ Bc - (1 - a)]])
        viol = max(np.linalg.eigvalsh((Mv + Mv.T) / 2)) / np.linalg.norm(Pv, 2)
        if viol > 1e-7:
            return math.inf, None
        return math.sqrt((cc @ Qv @ cc.T).item()), viol

    # log-spaced 1 - a between 1 - rho^2 and 1e-4, then golden section around the best
    lo_ = math.log(1e-4)
    hi_ = math.log(1 - rho**2)
    xs = np.linspace(lo_, hi_, grid)[:-1]
    vals = [solve(1 - math.exp(x))[0] for x in xs]
    b = int(np.argmin(vals))
    l, r = xs[max(b - 1, 0)], xs[min(b + 1, len(xs) - 1)]
    phi = (math.sqrt(5) - 1) / 2
    for _ in range(25):
        m1, m2 = r - phi * (r - l), l + phi * (r - l)
        if solve(1 - math.exp(m1))[0] < solve(1 - math.exp(m2))[0]:
            r = m2
        else:
            l = m1
    best = min([(vals[b], xs[b]), (solve(1 - math.exp((l + r) / 2))[0], (l + r) / 2)])
    s, viol = solve(1 - math.exp(best[1]))
    return s, 1 - math.exp(best[1]), viol


# -------------------------------------------------------- the simulator side


class Simulator:
    def __init__(self, model, tmp):
        self.m, self.tmp, self.count = model, tmp, 0

    def run(self, w):
        """`platoon simulate --sequence` of w (steps 0..N): its trace."""
        self.count += 1
        seq = os.path.join(self.tmp, f"seq{self.count}.txt")
        csv = os.path.join(self.tmp, f"trace{self.count}.csv")
        with open(seq, "w") as f:
            f.write("\n".join(repr(float(x)) for x in list(w) + [0.0] * (self.m.steps + 1 - len(w))) + "\n")
        platoon("simulate", SCENARIO, "--sequence", f"{self.m.attack_name}={seq}", "--csv", csv, codes=(0, 10))
        return read_csv(csv)


def verify_margin(*args):
    out = json.loads(platoon("verify", SCENARIO, *args, "--format", "json", codes=(0, 10, 5)))
    return out["results"][0]


# --------------------------------------------------------------------- main


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    args = ap.parse_args()
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print(f"CHECK FAILED: {what}", file=sys.stderr)

    try:
        model = LinearModel(tomllib.loads(platoon("specs", SCENARIO)))
    except Unsupported as e:
        print(f"{SCENARIO}: {e}", file=sys.stderr)
        return 2
    N, h, tol = model.steps, model.h, model.tolerance
    tmp = tempfile.mkdtemp(prefix="ellipsoid-")
    sim = Simulator(model, tmp)

    # The attack's active steps and car1's speed, from the simulator's nominal run.
    nom_trace = sim.run(np.zeros(N + 1))
    active = nom_trace[f"{model.attack_name}.active"][:N] > 0.5
    start = int(np.argmax(active))
    t_start = start * h
    v1 = nom_trace[f"car{model.attacked}.v"][:N]

    # 1. the linear model against the simulator
    rng = np.random.default_rng(12)
    probes = {
        "no attack": np.zeros(N),
        "constant 3": np.where(active, 3.0, 0.0),
        "constant 40": np.where(active, 40.0, 0.0),
        "random in [0, 40]": np.where(active, rng.uniform(model.lo, model.hi, N), 0.0),
    }
    gaps = range(2, model.n + 1)  # the gaps the attack can change (behind the attacked car)
    match = 0.0
    for name, w in probes.items():
        tr = sim.run(w)
        z = model.run(w)
        for i in range(1, model.n + 1):
            match = max(match, float(np.max(np.abs(model.gap(z, i) - tr[f"gap.car{i}"]))))
    check(match <= MATCH_TOL, f"linear model vs simulator: {match:.3g} m > {MATCH_TOL}")
    nominal = {i: model.gap(model.run(np.zeros(N)), i) for i in gaps}

    # 2. the input boxes
    # (lo_k, hi_k, platoon's arguments for the same attacker, the set in words)
    boxes = {
        "unconstrained": (np.zeros(N), np.where(active, model.hi, 0.0), [], f"[{model.lo:g}, {model.hi:g}]"),
        "stealthy": (
            np.where(active, np.maximum(model.lo, h * v1 - tol), 0.0),
            np.where(active, np.minimum(model.hi, h * v1 + tol - EDGE), 0.0),
            ["--stealthy"],
            f"[max({model.lo:g}, h v1_k - {tol:g}), min({model.hi:g}, h v1_k + {tol:g})]",
        ),
        # The stealthy set is often taken as [0, tolerance]; it is not (2.), but for reference:
        f"box [0, {tol:g}]": (
            np.zeros(N),
            np.where(active, tol, 0.0),
            ["--set", f"{model.attack_name}.value={{ each_step = [0, {tol:g}] }}"],
            f"[0, {tol:g}]",
        ),
    }
    lo_s, hi_s = boxes["stealthy"][:2]
    alarm = f"alarm.{model.detector_name}"
    edge = sim.run(hi_s)
    check(edge[alarm].max() < 0.5, "riding the stealthy band's upper edge raised the alarm")
    over = hi_s.copy()
    over[start + 100] += 1e-3 + EDGE
    check(sim.run(over)[alarm].max() > 0.5, "1 mm above the band's upper edge stayed silent")

    # 3-5. per attacker and gap: platoon, the exact worst case, the ellipsoid
    Ad, Bd, idx = model.deviation()
    rows = []
    for attacker, (lo, hi, stealthy, words) in boxes.items():
        tube = None
        for i in gaps:
            post = np.arange(start, N + 1)
            # exact worst case after the attack starts, its witness replayed
            wc = worst_case(model, i, nominal[i], lo, hi)
            k = int(post[np.argmin(wc[post])])
            wit = witness(model, i, k, lo, hi)
            tr = sim.run(wit)
            replay = float(tr[f"gap.car{i}"][k])
            silent = tr[alarm].max() < 0.5
            check(abs(replay - wc[k]) <= MATCH_TOL, f"{attacker} gap.car{i}: witness replays to {replay}, LP says {wc[k]}")
            check(silent or attacker != "stealthy", f"stealthy gap.car{i}: the witness raised the alarm")
            # the ellipsoid around the run with the box's centre input
            centre = (lo + hi) / 2
            r = float(np.max((hi - lo) / 2))
            gc = model.gap(model.run(centre), i)
            c, _ = model.gap_row(i)
            s1, a, viol = ellipsoid_support(Ad, Bd, c[idx])
            ell = gc[post] - r * s1
            # the symmetric form often published: the unattacked run minus the
            # ellipsoid for |w_k| <= max hi_k (no centre run)
            ell0 = float(np.min(nominal[i][post] - float(np.max(hi)) * s1))
            ke = int(post[np.argmin(ell)])
            l1 = float(np.sum(np.abs(model.impulse(i))))
            check(s1 >= l1 - 1e-6, f"gap.car{i}: ellipsoid support {s1} below the l1 norm {l1} (unsound numerics)")
            # platoon's certified lower bound
            res = verify_margin(*stealthy, "--property", f"always[{t_start:g}, {N * h:g}] (gap.car{i} > 0)")
            if res["outcome"] == "PROVED":
                cert, cert_t, how = res["margin"], res["margin_time"], "verify margin"
            else:
                if tube is None:
                    path = os.path.join(tmp, f"tube-{attacker}.csv")
                    verify_margin(*stealthy, "--tube-csv", path)
                    tube = read_csv(path)
                lo_t = tube[f"gap.car{i}.lo"]
                kk = int(post[np.argmin(lo_t[post])])
                cert, cert_t, how = float(lo_t[kk]), kk * h, "verify tube (REFUTED)"
            check(cert <= replay + MATCH_TOL, f"{attacker} gap.car{i}: platoon's bound {cert} above a simulated run {replay}")
            check(ell[ke - start] <= wc[k] + 1e-9, f"{attacker} gap.car{i}: ellipsoid bound above the exact worst case")
            rows.append(
                {
                    "attacker": attacker,
                    "input_set": f"w_k in {words}",
                    "gap": f"gap.car{i}",
                    "platoon": cert,
                    "platoon_t": cert_t,
                    "platoon_how": how,
                    "exact": float(wc[k]),
                    "exact_t": k * h,
                    "witness_replay": replay,
                    "witness_silent": bool(silent),
                    "ellipsoid": float(ell[ke - start]),
                    "ellipsoid_t": ke * h,
                    "ellipsoid_radius": r * s1,
                    "ellipsoid_symmetric": ell0,
                    "ellipsoid_a": a,
                    "lmi_residual": viol,
                    "centre_gap_min": float(gc[post].min()),
                    "half_width": r,
                    "l1_gain": l1,
                }
            )

    # the table
    print(f"{SCENARIO}: smallest gap after the attack starts ({t_start:g} s to {N * h:g} s), m at s")
    print(f"linear model vs simulator: max |gap difference| {match:.2e} m over {len(probes)} runs (float32 rounding)")
    hdr = ("attacker", "gap", "platoon certified", "exact linear (witness)", "ellipsoid (LMI)")
    print(f"{hdr[0]:<14} {hdr[1]:<9} {hdr[2]:>20} {hdr[3]:>24} {hdr[4]:>20}")
    for r in rows:
        print(
            f"{r['attacker']:<14} {r['gap']:<9} {r['platoon']:>11.4f} at {r['platoon_t']:>5.1f}"
            f" {r['exact']:>15.4f} at {r['exact_t']:>5.1f} {r['ellipsoid']:>11.4f} at {r['ellipsoid_t']:>5.1f}"
        )
    for r in rows:
        print(
            f"  {r['attacker']} {r['gap']}: ellipsoid = min(centre run {r['centre_gap_min']:.4f}) - "
            f"{r['ellipsoid_radius']:.4f} (half-width {r['half_width']:.4f} x support {r['ellipsoid_radius'] / r['half_width']:.4f}, "
            f"a = {r['ellipsoid_a']:.5f}; l1 gain {r['l1_gain']:.4f}; symmetric |w| form {r['ellipsoid_symmetric']:.4f});"
            f" witness replayed: {r['witness_replay']:.4f}"
            + (", radar silent" if r["witness_silent"] else ", radar fires")
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"scenario": SCENARIO, "linear_vs_simulator": match, "rows": rows}, f, indent=1)
            f.write("\n")
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    return 0




if __name__ == "__main__":
    sys.exit(main())
