#!/usr/bin/env python3
"""The closed forms `reach/tests/stability.rs` checks the certified numbers against,
derived with SymPy from a model written here independently of the Rust code:
SUMO's update of a Plexe car (the command U_k from the state at step k; the
lag a_{k+1} = alpha U_k + (1 - alpha) a_k, alpha = h / (tau + h); Euler speed
then position; the stored command u_{k+1} = U_k), in z:

    a = alpha / (z - (1 - alpha)) U,  v = h z / (z - 1) a,  x = h z / (z - 1) v,  u = U / z,

and Gamma = K_prec G / (1 - K_own G). Prints, for ACC (symbolic in h, tau,
lambda, T) the factorisation |N|^2 - |D|^2 = (x - 1) R(1 - x) with R's
coefficients, and for PLOEG (h 0.1, tau 0.5, kp 0.2, kd 0.7) the smallest
string-stable time gap: |N|^2 - |D|^2 = -20 T (x - 1) (T A(x) + B(x)) with
A < 0 on [-1, 1], so T* = max over [-1, 1] of B / (-A), at a root of
B' A - B A'. Needs SymPy (`pip install sympy`); takes a few seconds.
"""

import sympy as sp

z, T, x, u = sp.symbols("z T x u")


def magnitude(p):
    """|p(e^{jw})|^2 as a polynomial in x = cos w."""
    c = sp.Poly(p, z).all_coeffs()[::-1]
    return sp.expand(sum(
        (1 if m == 0 else 2) * sum(c[k] * c[k + m] for k in range(len(c) - m)) * sp.chebyshevt(m, x)
        for m in range(len(c))
    ))


def gamma(h, tau, own, prec):
    al = h / (tau + h)
    g = {"a": al / (z - (1 - al))}
    g["v"] = h * z / (z - 1) * g["a"]
    g["x"] = h * z / (z - 1) * g["v"]
    g["u"] = 1 / z
    k = lambda w: sum(c * g[q] for q, c in w.items())
    n, d = sp.fraction(sp.cancel(sp.together(k(prec) / (1 - k(own)))))
    return sp.expand(n), sp.expand(d)


def acc():
    h, tau, lam = sp.symbols("h tau lambda", positive=True)
    own = {"x": -lam / T, "v": -(1 + lam * T) / T}
    prec = {"x": lam / T, "v": 1 / T}
    n, d = gamma(h, tau, own, prec)
    p = sp.expand(magnitude(n) - magnitude(d))
    r = sp.Poly(sp.expand(sp.cancel(p / (x - 1)).subs(x, 1 - u)), u)
    print("ACC: |N|^2 - |D|^2 = (x - 1) R(1 - x), R(u) =")
    for k, c in enumerate(r.all_coeffs()[::-1]):
        print(f"  u^{k}: {sp.factor(c)}")


def ploeg():
    h, tau, kp, kd = sp.Rational(1, 10), sp.Rational(1, 2), sp.Rational(1, 5), sp.Rational(7, 10)
    c = h / T
    own = {"x": -c * kp, "v": -c * (kp * T + kd), "a": -c * kd * T, "u": 1 - c}
    prec = {"x": c * kp, "v": c * kd, "u": c}
    n, d = gamma(h, tau, own, prec)
    p = sp.expand(magnitude(n) - magnitude(d))
    cubic = sp.Poly(sp.expand(sp.cancel(p / (-20 * T * (x - 1)))), T)
    a, b = cubic.coeff_monomial(T), cubic.coeff_monomial(1)
    crit = sp.Poly(sp.expand(sp.diff(b, x) * a - b * sp.diff(a, x)), x)
    pts = [sp.re(r) for r in crit.nroots(n=40) if abs(sp.im(r)) < 1e-30 and -1 <= sp.re(r) <= 1]
    best = max(sp.N(b.subs(x, q) / -a.subs(x, q), 30) for q in pts + [sp.Integer(-1), sp.Integer(1)])
    print(f"PLOEG (h 0.1, tau 0.5, kp 0.2, kd 0.7): smallest string-stable T_h = {best}")


if __name__ == "__main__":
    acc()
    ploeg()
