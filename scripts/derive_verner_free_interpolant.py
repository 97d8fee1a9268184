#!/usr/bin/python3
"""Derives the coefficients of verner7's free interpolant (OdeInterpolant::free) and prints them
as the C++ table `free_dense` of core/src/simulation/verner7_tableau.hpp.

The pair's own 11 stage values of a step (its 10 stages and f at the new point) admit a continuous
extension y(t + x h) = y + h sum_p x^(p+1) sum_i free_dense[p][i] k_i of order 5, but none of
order 6: the elementary weights of the trees up to order 5 have rank 9 on those stages, and the
order-6 conditions are not solvable. Among the order-5 extensions of degree 6 with y and y'
continuous across steps (b(1) = b; b'(0) = the step's first stage and b'(1) = the new point's f,
so y' is f at both ends) and with the weights of stages 2 and 3 zero (as in b), this takes the
one that minimises the order-6 error coefficients (sum over the trees of order 6 of
(1/sigma)^2 * integral_0^1 (b(x).Phi - x^6/gamma)^2 dx), with a 1e-6 Tikhonov term that keeps
the coefficients near 20 in size (without it the minimiser runs off along directions the
objective hardly sees, to coefficients of 1e10). Coefficients within 1e-9 of a whole number
(zero among them: the solver's noise about the values the conditions fix) are rounded to it
before the conditions are checked.

Reads the tableau from verner7_tableau.hpp. Needs NumPy (python3-numpy). Run:
  scripts/derive_verner_free_interpolant.py [path/to/verner7_tableau.hpp]
"""
import re
import sys
from collections import Counter
from math import factorial
from pathlib import Path

import numpy as np

STAGES = 11  # the pair's 10 stages and f at the new point
DEGREE = 6
ORDER = 5
REGULARISATION = 1e-6


def table(source, name):
    match = re.search(r"static constexpr double " + name + r"(\[[0-9]+\])+ = \{(.*?)\};\n", source,
                      re.S)
    text = match.group(2).replace("{", "[").replace("}", "]")
    return eval("[" + text + "]")  # nested lists of numbers only


def trees(n, cache={}):
    """Rooted trees with n nodes, each a sorted tuple of its subtrees."""
    if n == 1:
        return [()]
    if n not in cache:
        found = set()

        def grow(left, parts):
            if left == 0:
                found.add(tuple(sorted(parts)))
                return
            for k in range(1, left + 1):
                for t in trees(k):
                    grow(left - k, parts + [t])

        grow(n - 1, [])
        cache[n] = sorted(found)
    return cache[n]


def order(t):
    return 1 + sum(order(s) for s in t)


def gamma(t):
    return order(t) * int(np.prod([gamma(s) for s in t])) if t else 1


def sigma(t):
    result = 1
    for sub, m in Counter(t).items():
        result *= factorial(m) * sigma(sub) ** m
    return result


def main():
    path = Path(sys.argv[1] if len(sys.argv) > 1 else
                Path(__file__).resolve().parent.parent / "core/src/simulation/verner7_tableau.hpp")
    source = path.read_text()
    a_rows = table(source, "a")
    A = np.zeros((16, 16))
    for i, row in enumerate(a_rows):
        A[i, :len(row)] = row

    def all_weights(t):  # the elementary weights of tree t at all 16 stages
        v = np.ones(16)
        for s in t:
            v = v * (A @ all_weights(s))
        return v

    phi = lambda t: all_weights(t)[:STAGES]

    b = A[10, :STAGES]
    unknowns = DEGREE * STAGES
    index = lambda p, i: (p - 1) * STAGES + i  # coefficient of x^p, stage i
    rows, rhs = [], []

    def constrain(entries, value):
        row = np.zeros(unknowns)
        for k, w in entries:
            row[k] = w
        rows.append(row)
        rhs.append(value)

    for n in range(1, ORDER + 1):
        for t in trees(n):
            weights = phi(t)
            for p in range(1, DEGREE + 1):
                constrain([(index(p, i), weights[i]) for i in range(STAGES)],
                          1.0 / gamma(t) if p == n else 0.0)
    for i in range(STAGES):
        constrain([(index(p, i), 1.0) for p in range(1, DEGREE + 1)], b[i])  # b(1) = b
        constrain([(index(p, i), float(p)) for p in range(1, DEGREE + 1)],
                  1.0 if i == STAGES - 1 else 0.0)  # b'(1) = the new point's f
        constrain([(index(1, i), 1.0)], 1.0 if i == 0 else 0.0)  # b'(0) = the first stage
    for p in range(1, DEGREE + 1):
        for i in (1, 2):
            constrain([(index(p, i), 1.0)], 0.0)
    E, f = np.array(rows), np.array(rhs)

    nodes, weights = np.polynomial.legendre.leggauss(12)
    nodes, weights = (nodes + 1) / 2, weights / 2
    objective_rows, objective_rhs = [], []
    for t in trees(ORDER + 1):
        tree_weights = phi(t)
        for x, w in zip(nodes, weights):
            row = np.zeros(unknowns)
            for p in range(1, DEGREE + 1):
                row[index(p, 0):index(p, 0) + STAGES] = x ** p * tree_weights
            scale = np.sqrt(w) / sigma(t)
            objective_rows.append(scale * row)
            objective_rhs.append(scale * x ** (ORDER + 1) / gamma(t))
    G, g = np.array(objective_rows), np.array(objective_rhs)

    particular = np.linalg.lstsq(E, f, rcond=None)[0]
    _, singular, vt = np.linalg.svd(E)
    null = vt[(singular > 1e-11 * singular[0]).sum():].T
    lhs = np.vstack([G @ null, REGULARISATION * np.eye(null.shape[1])])
    right = np.concatenate([g - G @ particular, -REGULARISATION * (null.T @ particular)])
    z = particular + null @ np.linalg.lstsq(lhs, right, rcond=None)[0]
    whole = np.round(z)
    z = np.where(np.abs(z - whole) < 1e-9, whole, z) + 0.0  # + 0.0: no negative zeros
    residual = np.abs(E @ z - f).max()
    if residual > 1e-11:
        sys.exit(f"derive_verner_free_interpolant: conditions not met ({residual:.3g})")
    coefficients = z.reshape(DEGREE, STAGES)
    print(f"// order-5 conditions met to {residual:.1e}; order-6 error objective "
          f"{np.linalg.norm(G @ z - g):.3e}")
    print(f"  static constexpr double free_dense[{DEGREE}][{STAGES}] = {{")
    for row in coefficients:
        print("      {" + ", ".join(repr(float(v)) for v in row) + "},")
    print("  };")


if __name__ == "__main__":
    main()
