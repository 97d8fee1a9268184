#!/usr/bin/python3
"""The SciPy peer of the suite's benchmarks (`make bench-peer`; Debian python3-scipy).

The same work as the C++ suite, written the way a researcher would in plain Python with
NumPy/SciPy: the control transform (13)-(14), the 4x4 CARE of the pitch loop, the 120 s
feedback-only run of Fig 2 with solve_ivp, and the noncausal Picard stable inversion of the NOE
command (Fig 5). The model constants and the suite's own results come from peer_inputs.json
(written by ctol_peer_values); the C++ timings from a Google Benchmark JSON of the same
`make bench-peer` run. Checks that both sides compute the same numbers, then writes
bench_peer.json with both times and their ratio per item.

Scalar code uses the math module (several times faster than NumPy on scalars: SciPy's best);
the inversion is vectorised over the grid with NumPy and scipy.signal.lfilter.
"""
import argparse
import json
import math
import os
import re
import statistics
import subprocess
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are
from scipy.signal import lfilter


class Model:
    def __init__(self, fields):
        for key in ("a_l", "a_d", "c", "b", "K1", "K2_over_m", "K3", "eps", "g"):
            setattr(self, key, float(fields[key]))


# ---- eqs (9)-(14), scalar -----------------------------------------------------------------------

def transform_controls(m, s, vx, vz):
    """Eqs (11)-(14) as derived in docs/reconstruction.md: the controls (u_x, u_m) giving (x'', z'') = (vx, vz)."""
    xd, zd, theta, theta_dot = s[1], s[3], s[4], s[5]
    v = math.hypot(xd, zd)
    cg, sg = xd / v, zd / v
    alpha = theta - math.atan2(zd, xd)
    sa, ca = math.sin(alpha), math.cos(alpha)
    normal = (vz + 1.0) * cg - vx * sg
    tangential = vx * cg + (vz + 1.0) * sg
    k = m.K3 / (v * v)
    a = k * sa * sa
    beta = ca + 2.0 * k * normal * sa
    c = k * normal * normal + m.a_d * v * v + tangential
    disc = beta * beta - 4.0 * a * c
    if disc < 0.0:
        raise ValueError("no real thrust")
    ux = 2.0 * c / (beta + math.copysign(math.sqrt(disc), beta))
    lift0 = m.a_l * v * v * (1.0 + m.c * alpha) - m.K1 * cg - m.K2_over_m * v * theta_dot
    um = (normal - lift0 - (1.0 - m.K1) * ux * sa) / m.eps
    return ux, um


def transform_controls_numpy(m, s, vx, vz):
    """The same with NumPy's functions on scalars, as much researcher code is written; timed, to
    show what the choice of math over NumPy is worth. On arrays it is the inversion's transform."""
    xd, zd, theta, theta_dot = s[1], s[3], s[4], s[5]
    v = np.hypot(xd, zd)
    cg, sg = xd / v, zd / v
    alpha = theta - np.arctan2(zd, xd)
    sa, ca = np.sin(alpha), np.cos(alpha)
    normal = (vz + 1.0) * cg - vx * sg
    tangential = vx * cg + (vz + 1.0) * sg
    k = m.K3 / (v * v)
    a = k * sa * sa
    beta = ca + 2.0 * k * normal * sa
    c = k * normal * normal + m.a_d * v * v + tangential
    ux = 2.0 * c / (beta + np.copysign(np.sqrt(beta * beta - 4.0 * a * c), beta))
    lift0 = m.a_l * v * v * (1.0 + m.c * alpha) - m.K1 * cg - m.K2_over_m * v * theta_dot
    return ux, (normal - lift0 - (1.0 - m.K1) * ux * sa) / m.eps


def state_derivative(m, s, ux, um):
    """Eqs (6)-(8)."""
    xd, zd, theta, theta_dot = s[1], s[3], s[4], s[5]
    v = math.hypot(xd, zd)
    cg, sg = xd / v, zd / v
    alpha = theta - math.atan2(zd, xd)
    lift = (m.a_l * v * v * (1.0 + m.c * alpha) - m.K1 * cg - m.K2_over_m * v * theta_dot
            + m.eps * um - m.K1 * ux * math.sin(alpha))
    drag = m.a_d * v * v + m.K3 / (v * v) * lift * lift
    return [xd, -drag * cg - lift * sg + ux * math.cos(theta), zd,
            -drag * sg + lift * cg + ux * math.sin(theta) - 1.0, theta_dot, um]


def noe_command(t, speed, speed_before, height, duration):
    """Eq (43), SI: (X, X', X'', Z, Z', Z'')."""
    v = speed_before if t < 0.0 else speed
    if 0.0 <= t < duration:
        w = 2.0 * math.pi / duration
        s, c = math.sin(w * t), math.cos(w * t)
        return v * t, v, 0.0, 0.5 * height * (1.0 - c), 0.5 * height * w * s, 0.5 * height * w * w * c
    return v * t, v, 0.0, 0.0, 0.0, 0.0


# ---- the 120 s feedback-only run (Fig 2) --------------------------------------------------------

def feedback_only_problem(m, case):
    g = m.g
    gains = case["gains"]
    rate_gain = gains["beta1"] / gains["eps1"]
    position_gain = gains["beta2"] / gains["eps1"] ** 2
    k1, k2, k3, k4 = gains["k"]
    theta_r = case["theta_reference"]
    command = (case["speed_mps"], case["speed_before_mps"], case["height_m"], case["duration_s"])

    def rhs(t, s):
        X, Xd, Xdd, Z, Zd, Zdd = noe_command(t, *command)
        vx = Xdd / g - rate_gain * (s[1] - Xd / g) - position_gain * (s[0] - X / g)
        vz = (Zdd / g - k1 * (s[2] - Z / g) - k2 * (s[3] - Zd / g) - k3 * (s[4] - theta_r)
              - k4 * s[5])
        ux, um = transform_controls(m, s, vx, vz)
        return state_derivative(m, s, ux, um)

    def total_error(t_grid, y):
        error = np.empty(len(t_grid))
        for i, t in enumerate(t_grid):
            X, _, _, Z, _, _ = noe_command(t, *command)
            error[i] = math.hypot(y[0, i] * g - X, y[2, i] * g - Z)
        return error

    return rhs, total_error


def run_feedback_only(m, case, method, rtol):
    rhs, total_error = feedback_only_problem(m, case)
    steps = int(round(case["duration_s"] / case["output_step_s"]))
    t_grid = np.arange(steps + 1) * case["output_step_s"]
    solution = solve_ivp(rhs, (0.0, case["duration_s"]), case["initial_state"], method=method,
                         t_eval=t_grid, rtol=rtol, atol=1e-12)
    if not solution.success:
        raise RuntimeError(f"solve_ivp {method} rtol {rtol}: {solution.message}")
    return total_error(t_grid, solution.y), solution.nfev


def best_scipy_setting(m, case, reference, target):
    """For each solve_ivp method the loosest rtol whose total error is within `target` of the
    reference, and of those the fastest: SciPy's best setting at the suite's accuracy."""
    candidates = {"DOP853": [1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9],
                  "LSODA": [1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11],
                  "RK45": [1e-9, 3e-10, 1e-10, 3e-11, 1e-11]}
    tried, best = [], None
    for method, rtols in candidates.items():
        for rtol in rtols:
            start = time.process_time()
            error, nfev = run_feedback_only(m, case, method, rtol)
            seconds = time.process_time() - start
            deviation = float(np.max(np.abs(error - reference)))
            tried.append({"method": method, "rtol": rtol, "cpu_s": seconds,
                          "deviation_m": deviation, "nfev": int(nfev),
                          "max_total_error_m": float(np.max(error))})
            if deviation <= target:
                if best is None or seconds < best["cpu_s"]:
                    best = tried[-1]
                break
    return best, tried


# ---- the stable inversion (Fig 5), vectorised over the grid -------------------------------------

def internal_dynamics(m, speed, height, duration, theta, theta_dot, t):
    """Eqs (41)-(42): u_m of the transform along the command, at every node (NumPy arrays)."""
    g = m.g
    inside = (t >= 0.0) & (t < duration)
    w = 2.0 * math.pi / duration
    xd = np.full_like(t, speed / g)
    zd = np.where(inside, 0.5 * height * w * np.sin(w * t), 0.0) / g
    vz = np.where(inside, 0.5 * height * w * w * np.cos(w * t), 0.0) / g
    # The transform of (13)-(14) along the whole grid at once: NumPy broadcasts it.
    state = (None, xd, None, zd, theta, theta_dot)
    return transform_controls_numpy(m, state, 0.0, vz)[1]


def inversion_grid(start, end, knots_inside, step):
    knots = [start] + [b for b in knots_inside if start < b < end] + [end]
    t, knot_index = [np.array([start])], [0]
    count = 1
    for a, b in zip(knots[:-1], knots[1:]):
        n = max(1, int(round(math.ceil((b - a) / step - 1e-9))))
        h = (b - a) / n
        t.append(a + h * np.arange(1, n))
        t.append(np.array([b]))
        count += n
        knot_index.append(count - 1)
    return np.concatenate(t), knot_index


def exponential_weights(mu, h, points, j):
    """int_0^h exp(mu (h - s)) p(s) ds for the Lagrange basis on nodes 0..points-1 (units of h)."""
    x, w = np.polynomial.legendre.leggauss(8)
    s = 0.5 * h * (x + 1.0)
    kernel = np.exp(mu * (h - s)) * 0.5 * h * w
    position = j + s / h
    weights = np.zeros(points)
    for i in range(points):
        basis = np.ones_like(s)
        for q in range(points):
            if q != i:
                basis *= (position - q) / (i - q)
        weights[i] = np.sum(kernel * basis)
    return weights


def propagate_mode(mu, t, rho, first, last, points, w):
    """w' = mu w + rho on one uniform segment: forward from `first` if mu < 0, else backward."""
    n = last - first
    h = (t[last] - t[first]) / n
    p = min(points, n + 1)
    forward = mu < 0.0
    rate = mu if forward else -mu
    r = rho[first:last + 1] if forward else rho[first:last + 1][::-1]
    weights = [exponential_weights(rate, h, p, j) for j in range(p - 1)]
    # Interval k uses the p nodes from start = k - (p/2 - 1), kept inside the segment: a
    # correlation with one weight vector inside, the edge weights near the ends.
    integral = np.empty(n)
    j0 = p // 2 - 1
    integral[j0:n - p + 2 + j0] = np.correlate(r, weights[j0], "valid")
    for k in list(range(j0)) + list(range(n - p + 2 + j0, n)):
        start = min(max(k - j0, 0), n - (p - 1))
        integral[k] = weights[k - start] @ r[start:start + p]
    sign = 1.0 if forward else -1.0
    entry = w[first] if forward else w[last]
    values, _ = lfilter([1.0], [1.0, -math.exp(rate * h)], sign * integral,
                        zi=[math.exp(rate * h) * entry])
    if forward:
        w[first + 1:last + 1] = values
    else:
        w[first:last] = values[::-1]


def invert_picard(m, case):
    a43, a44, theta0 = case["a43"], case["a44"], case["trim_theta"]
    root = math.sqrt(a44 * a44 + 4.0 * a43)
    ls, lu = 0.5 * (a44 - root), 0.5 * (a44 + root)
    e_folds = -math.log(case["truncation_tolerance"])
    duration = case["duration_s"]
    t, knots = inversion_grid(-e_folds / lu, duration + e_folds / -ls, [0.0, duration],
                              case["step_s"])
    left_t = np.nextafter(t[knots[1:-1]], -np.inf)
    F = lambda th, thd, tt: internal_dynamics(m, case["speed_mps"], case["height_m"], duration,
                                              th, thd, tt)
    theta, theta_dot = np.full(len(t), theta0), np.zeros(len(t))
    for iteration in range(1, 61):
        right = F(theta, theta_dot, t)
        left = right.copy()
        left[knots[1:-1]] = F(theta[knots[1:-1]], theta_dot[knots[1:-1]], left_t)
        w_s, w_u = np.zeros(len(t)), np.zeros(len(t))
        for a, b in zip(knots[:-1], knots[1:]):
            Fs = right.copy()
            Fs[b] = left[b]
            r = Fs - a43 * (theta - theta0) - a44 * theta_dot
            propagate_mode(ls, t, -r / (lu - ls), a, b, case["stencil_points"], w_s)
        for a, b in reversed(list(zip(knots[:-1], knots[1:]))):
            Fs = right.copy()
            Fs[b] = left[b]
            r = Fs - a43 * (theta - theta0) - a44 * theta_dot
            propagate_mode(lu, t, r / (lu - ls), a, b, case["stencil_points"], w_u)
        new_theta = theta0 + w_s + w_u
        update = float(np.max(np.abs(new_theta - theta)))
        theta, theta_dot = new_theta, ls * w_s + lu * w_u
        if update < case["tolerance_rad"]:
            break
    theta_ddot = F(theta, theta_dot, t)  # the suite's final theta'' pass
    zero = knots[1]
    return {"theta_star_0": float(theta[zero]), "theta_dot_star_0": float(theta_dot[zero]),
            "iterations": iteration, "grid_points": len(t), "theta_ddot_max": float(np.max(np.abs(theta_ddot)))}


# ---- timing and comparison ----------------------------------------------------------------------

def median_cpu_seconds(function, repetitions, number=1):
    samples = []
    for _ in range(repetitions):
        start = time.process_time()
        for _ in range(number):
            function()
        samples.append((time.process_time() - start) / number)
    return statistics.median(samples)


def cpp_median_seconds(bench_json, name):
    units = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    for entry in bench_json["benchmarks"]:
        if entry.get("run_name") == name and entry.get("aggregate_name") == "median":
            return entry["cpu_time"] * units[entry["time_unit"]]
    raise KeyError(f"{name}: no median in the C++ benchmark JSON")


def alternated_ratio(scipy_function, bench, name, pairs):
    """SciPy's run and the C++ benchmark `name` (3 repetitions, its median) one after the other,
    `pairs` times: the machine's speed changes from minute to minute, and each pair sees the same
    speed. The median of the pairs' ratios, with every pair's times."""
    rows = []
    for _ in range(pairs):
        start = time.process_time()
        scipy_function()
        scipy_s = time.process_time() - start
        run = subprocess.run([bench, f"--benchmark_filter=^{re.escape(name)}$",
                              "--benchmark_repetitions=3", "--benchmark_format=json"],
                             capture_output=True, text=True, check=True)
        cpp_s = cpp_median_seconds(json.loads(run.stdout), name)
        rows.append({"scipy_s": scipy_s, "cpp_s": cpp_s, "ratio": scipy_s / cpp_s})
    return {"pairs": rows, "ratio_median": statistics.median(row["ratio"] for row in rows)}


def same_to_digits(a, b, digits=6):
    return float(f"{a:.{digits - 1}e}") == float(f"{b:.{digits - 1}e}")


def compare_transform(m, tr, cpp, items, checks):
    """The control transform (eq 10) on one state, in plain Python and on NumPy scalars."""
    ux, um = transform_controls(m, tr["state"], *tr["demand"])
    checks["transform_controls"] = {"scipy": [ux, um], "cpp": tr["controls"],
                                    "same": all(same_to_digits(a, b, 12) for a, b in
                                                zip((ux, um), tr["controls"]))}
    items["control_transform"] = {
        "scipy_s": median_cpu_seconds(lambda: transform_controls(m, tr["state"], *tr["demand"]),
                                      7, 20000),
        "cpp_s": cpp_median_seconds(cpp, "BM_ControlTransform")}

    state_array = np.array(tr["state"])
    items["control_transform_numpy_scalars"] = {
        "scipy_s": median_cpu_seconds(
            lambda: transform_controls_numpy(m, state_array, *tr["demand"]), 7, 5000),
        "cpp_s": items["control_transform"]["cpp_s"],
        "note": "the same transform written with np.hypot, np.sin, ... on NumPy scalars"}
    ux_np, um_np = transform_controls_numpy(m, state_array, *tr["demand"])
    checks["transform_controls_numpy"] = {"scipy": [float(ux_np), float(um_np)],
                                          "cpp": tr["controls"],
                                          "same": all(same_to_digits(a, b, 12) for a, b in
                                                      zip((ux_np, um_np), tr["controls"]))}


def compare_care(care, cpp, items, checks):
    """The 4x4 CARE and its LQR gains."""
    A, B, Q = np.array(care["A"]), np.array(care["B"]), np.array(care["Q"])
    R = np.array([[care["R"]]])

    def lqr():
        P = solve_continuous_are(A, B, Q, R)
        return np.linalg.solve(R, B.T @ P)
    K = lqr()
    checks["care_gains"] = {"scipy": K.ravel().tolist(), "cpp": np.array(care["K"]).ravel().tolist(),
                            "same": all(same_to_digits(a, b) for a, b in
                                        zip(K.ravel(), np.array(care["K"]).ravel()))}
    items["care_4x4"] = {"scipy_s": median_cpu_seconds(lqr, 7, 200),
                         "cpp_s": cpp_median_seconds(cpp, "BM_CareLqr4x4")}


# The C++ benchmarks of the 120 s feedback-only run, each against SciPy's best setting.
FEEDBACK_ONLY_CPP = {
    "feedback_only_run_120s": (
        "BM_FeedbackOnlyRun120s", "CVODE Adams rtol 1e-10 (the figures' setting)"),
    "feedback_only_run_120s_dop853": (
        "BM_FeedbackOnlyRun120sMethod/dop853_equal_accuracy",
        "the suite's DOP853, rtol 1e-8 (at least as accurate as the figures' setting)"),
    "feedback_only_run_120s_verner7": (
        "BM_FeedbackOnlyRun120sMethod/verner7_equal_accuracy",
        "the suite's Verner 7(6), rtol 1e-6 (at least as accurate as the figures' setting)"),
    "feedback_only_run_120s_same_record": (
        "BM_FeedbackOnlyTrajectory120s/verner7_equal_accuracy",
        "the suite's Verner 7(6), rtol 1e-6, recording what the peer records: the states on the "
        "output grid and the total error there"),
}


def compare_feedback_only(m, case, reference, cpp, cpp_bench, items, checks):
    """SciPy's cheapest setting at the suite's accuracy against each C++ setting of the run."""
    target = case["default_deviation_m"]
    best, tried = best_scipy_setting(m, case, reference, target)
    if best is None:
        raise SystemExit("peer: no solve_ivp setting reached the suite's accuracy")

    def scipy_run():
        return run_feedback_only(m, case, best["method"], best["rtol"])
    scipy_run_s = median_cpu_seconds(scipy_run, 3)
    checks["max_total_error_m"] = {"scipy": best["max_total_error_m"],
                                   "cpp": case["max_total_error_m"],
                                   "same": same_to_digits(best["max_total_error_m"],
                                                          case["max_total_error_m"])}
    run_note = (f"solve_ivp {best['method']} rtol {best['rtol']:g}, atol 1e-12, t_eval every "
                f"{case['output_step_s']} s: deviation {best['deviation_m']:.3g} m <= the suite's "
                f"{target:.3g} m")
    for name, (benchmark, setting) in FEEDBACK_ONLY_CPP.items():
        items[name] = {"scipy_s": scipy_run_s, "cpp_s": cpp_median_seconds(cpp, benchmark),
                       "cpp_setting": setting, "scipy_setting": run_note}
    if cpp_bench:
        same_record = "feedback_only_run_120s_same_record"
        items[same_record]["alternated"] = alternated_ratio(
            scipy_run, cpp_bench, FEEDBACK_ONLY_CPP[same_record][0], 7)
    return tried


def compare_inversion(m, inversion, cpp, items, checks):
    """The noncausal stable inversion of the paper's NOE by Picard iteration."""
    result = invert_picard(m, inversion)
    checks["theta_star_0"] = {"scipy": result["theta_star_0"], "cpp": inversion["theta_star_0"],
                              "same": same_to_digits(result["theta_star_0"], inversion["theta_star_0"])}
    checks["inversion_grid_points"] = {"scipy": result["grid_points"], "cpp": inversion["grid_points"],
                                       "same": result["grid_points"] == inversion["grid_points"]}
    items["stable_inversion_noe"] = {"scipy_s": median_cpu_seconds(lambda: invert_picard(m, inversion), 3),
                                     "cpp_s": cpp_median_seconds(cpp, "BM_StableInversionNoe"),
                                     "iterations_scipy": result["iterations"],
                                     "iterations_cpp": inversion["iterations"]}


def print_items(items):
    for name, item in items.items():
        print(f"  {name:32s} SciPy {item['scipy_s']:.3g} s, C++ {item['cpp_s']:.3g} s: "
              f"{item['ratio_scipy_over_cpp']:.0f}x")
        if "alternated" in item:
            ratios = ", ".join(f"{row['ratio']:.0f}x" for row in item["alternated"]["pairs"])
            print(f"  {'':32s} in pairs, one after the other: median "
                  f"{item['alternated']['ratio_median']:.0f}x ({ratios})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inputs", required=True)
    parser.add_argument("--reference", required=True)
    parser.add_argument("--cpp", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--cpp-bench", help="the ctol_bench program: the 120 s run's same-record "
                        "ratio is then also measured in SciPy/C++ pairs, one after the other")
    args = parser.parse_args()
    inputs = json.load(open(args.inputs))
    cpp = json.load(open(args.cpp))
    m = Model(inputs["model"])
    load_start = os.getloadavg()[0]
    items, checks = {}, {}

    compare_transform(m, inputs["transform"], cpp, items, checks)
    compare_care(inputs["care"], cpp, items, checks)
    reference = np.loadtxt(args.reference, delimiter=",", skiprows=1)[:, 1]
    tried = compare_feedback_only(m, inputs["feedback_only"], reference, cpp, args.cpp_bench,
                                  items, checks)
    compare_inversion(m, inputs["inversion"], cpp, items, checks)

    for item in items.values():
        item["ratio_scipy_over_cpp"] = item["scipy_s"] / item["cpp_s"]
    document = {"scipy_version": scipy.__version__, "numpy_version": np.__version__,
                "load_average_start": load_start, "load_average_end": os.getloadavg()[0],
                "items": items, "checks": checks, "feedback_only_search": tried}
    with open(args.out + ".tmp", "w") as out:
        json.dump(document, out, indent=2)
    os.replace(args.out + ".tmp", args.out)
    print_items(items)
    failed = [name for name, check in checks.items() if not check["same"]]
    print(f"peer: checks {'all agree' if not failed else 'DIFFER: ' + ', '.join(failed)}; "
          f"wrote {args.out} (load {load_start:.2f} -> {os.getloadavg()[0]:.2f})")
    if failed:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
