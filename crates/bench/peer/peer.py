#!/usr/bin/env python3
"""A peer of dualctl's UT-DUA estimator and law, on filterpy.

The UKF parameter predictor of Algorithm III.2 in prediction mode, on
filterpy's ``UnscentedKalmanFilter`` with ``MerweScaledSigmaPoints``:

* state ``z = [w1 (L), w2 (L), s_1 (3) .. s_L (3), g1, g2]`` (N = 5L + 2);
* measurement ``y_k = h(x_{k-1}, tau_{k-1}, z) = f~(x_{k-1}, z) + G~(g) tau_{k-1}``,
  ``f~_j = sum_i phi_i w_{j,i}``, ``phi_i = 1 / (1 + exp(-s_i . x))``,
  ``G~ = [[g1, g2], [g2, g1]]``;
* per step: ``update(y_k)`` (measurement update at (z_k, P_k)), then
  ``predict()`` with identity dynamics and ``Q = Q_rho`` (time update), which
  leaves ``sigmas_f`` = the sigma points of (z_{k+1}, P_{k+1});
* the UT dual law (25)-(26) on those sigma points at ``x_k``:
  ``tau_k = (G^T Q1 G + Q2 + N_GG)^-1 (G^T Q1 (y_d - f^) - n_Gf)``,
  ``N_GG = sum W_ci D_Gi^T Q4 D_Gi``, ``n_Gf = sum W_ci D_Gi^T Q4 D_fi``.

Sigma points: filterpy's ``MerweScaledSigmaPoints`` with its default
``sqrt_method`` (``scipy.linalg.cholesky``, upper triangular U with
(n + lambda) P = U^T U). filterpy takes the *rows* of U as sigma directions:
row k of U is column k of the lower factor U^T, which is exactly dualctl's
choice (columns of the lower Cholesky factor of P, scaled by gamma). Its
ordering (x, x + U_0 .. x + U_{n-1}, x - U_0 ..) differs from nothing that
matters: the sums are order-independent up to rounding.

It replays a trace written by ``export_trace`` (inputs and dualctl's
outputs, per step), starting from dualctl's z_0 and P_0 and running freely
(its own state only), checks that its z_{k+1}, P_{k+1} and tau_k match
dualctl's to ``--tol`` (relative, max-norm) at every step, then times itself
and prints the per-step time against dualctl's (``--rust-timing``).

Two variants of the time update are checked and timed: ``predict`` (filterpy's
own ``predict()`` with ``fx`` the identity: an unscented transform of the
posterior through the identity, then the sigma points of the prior) and
``shortcut`` (``P <- P + Q_rho`` and the sigma points of the prior: the same
filter without the redundant transform, the fastest correct use of filterpy).
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter


def make_model(L):
    """h(z, x_prev, tau_prev) for one sigma point (filterpy calls it per point)
    and f~ for all sigma points at once (for the law)."""
    w1 = slice(0, L)
    w2 = slice(L, 2 * L)
    s = slice(2 * L, 5 * L)
    g1, g2 = 5 * L, 5 * L + 1

    def hx(z, x_prev, tau_prev):
        # Called by filterpy once per sigma point: plain floats beat numpy on
        # vectors this small (about 4x), so the peer is not handicapped by
        # per-call array overhead. x_prev, tau_prev are tuples of floats.
        zl = z.tolist()
        x0, x1, x2 = x_prev
        t0, t1 = tau_prev
        f0 = f1 = 0.0
        for i in range(L):
            j = 2 * L + 3 * i
            phi = 1.0 / (1.0 + math.exp(-(zl[j] * x0 + zl[j + 1] * x1 + zl[j + 2] * x2)))
            f0 += phi * zl[i]
            f1 += phi * zl[L + i]
        return np.array([f0 + zl[g1] * t0 + zl[g2] * t1, f1 + zl[g2] * t0 + zl[g1] * t1])

    def f_all(sigmas, x):
        phi = 1.0 / (1.0 + np.exp(-(sigmas[:, s].reshape(-1, L, 3) @ x)))
        return np.stack(
            [np.sum(phi * sigmas[:, w1], axis=1), np.sum(phi * sigmas[:, w2], axis=1)],
            axis=1,
        )

    return hx, f_all, g1, g2


class Peer:
    """The UKF predictor and UT dual law on filterpy."""

    def __init__(self, tr, variant):
        self.L = L = tr["L"]
        n = tr["N"]
        assert n == 5 * L + 2
        self.variant = variant
        self.hx, self.f_all, self.g1, self.g2 = make_model(L)
        points = MerweScaledSigmaPoints(n, alpha=tr["alpha"], beta=tr["beta"], kappa=tr["kappa"])
        self.ukf = UnscentedKalmanFilter(
            dim_x=n, dim_z=2, dt=tr["period"], hx=self.hx, fx=lambda z, dt: z, points=points
        )
        self.ukf.Q = np.eye(n) * tr["q_rho"]
        self.ukf.R = np.eye(2) * tr["r_eps"]
        self.q1 = np.diag(tr["q1"])
        self.q2 = np.diag(tr["q2"])
        self.z0 = np.array(tr["z0"])
        self.p0 = np.array(tr["p0_matrix"]).reshape(n, n)
        self.reset()

    def reset(self):
        u = self.ukf
        u.x = self.z0.copy()
        u.P = self.p0.copy()
        # At k = 0 there is no measurement: the law uses the sigma points of
        # (z_0, P_0), which the update at k = 1 reuses.
        u.sigmas_f = u.points_fn.sigma_points(u.x, u.P)

    def step(self, st):
        u = self.ukf
        if st["update"]:
            u.update(st["y"], x_prev=st["x_prev"], tau_prev=st["tau_prev"])
            if self.variant == "predict":
                u.predict()
            else:
                u.P = u.P + u.Q
                u.sigmas_f = u.points_fn.sigma_points(u.x, u.P)
        return self.law(st["x"], st["y_d"], st["q4"])

    def law(self, x, y_d, q4):
        u = self.ukf
        sig = u.sigmas_f
        f = self.f_all(sig, x)  # (2n+1, 2)
        f_hat = u.Wm @ f
        g_hat = np.array([[u.x[self.g1], u.x[self.g2]], [u.x[self.g2], u.x[self.g1]]])
        dg1 = sig[:, self.g1] - u.x[self.g1]
        dg2 = sig[:, self.g2] - u.x[self.g2]
        dgs = np.stack([np.stack([dg1, dg2], axis=1), np.stack([dg2, dg1], axis=1)], axis=1)
        df = f - f_hat
        q4m = np.diag(q4)
        # N_GG = sum Wc D_G^T Q4 D_G, n_Gf = sum Wc D_G^T Q4 D_f
        dgt_q4 = np.transpose(dgs, (0, 2, 1)) @ q4m
        n_gg = np.einsum("i,iab,ibc->ac", u.Wc, dgt_q4, dgs)
        n_gf = np.einsum("i,iab,ib->a", u.Wc, dgt_q4, df)
        h = g_hat.T @ self.q1 @ g_hat + self.q2 + n_gg
        b = g_hat.T @ self.q1 @ (y_d - f_hat) - n_gf
        return np.linalg.solve(h, b)


def rel(a, b):
    """max |a - b| / max |b| (the max-norm relative difference)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def prepare(tr):
    n = tr["N"]
    steps = []
    for st in tr["steps"]:
        d = {
            "update": st["update"],
            "x": np.array(st["x"]),
            "y_d": np.array(st["y_d"]),
            "q4": np.array(st["q4"]),
            "z_next": np.array(st["z_next"]),
            "p_next": np.array(st["p_next"]).reshape(n, n),
            "tau": np.array(st["tau"]),
        }
        if st["update"]:
            d["x_prev"] = tuple(st["x_prev"])
            d["tau_prev"] = tuple(st["tau_prev"])
            d["y"] = np.array(st["y"])
        steps.append(d)
    return steps


def compare(peer, st, tau):
    return {
        "z": rel(peer.ukf.x, st["z_next"]),
        "P": rel(peer.ukf.P, st["p_next"]),
        "tau": rel(tau, st["tau"]),
    }


def check_forced(tr, steps, variant):
    """Every step from dualctl's own (z_k, P_k): the largest relative
    difference of the peer's one-step outputs over the trace."""
    peer = Peer(tr, variant)
    worst = {"z": 0.0, "P": 0.0, "tau": 0.0}
    for k, st in enumerate(steps):
        if k > 0:
            u = peer.ukf
            u.x = steps[k - 1]["z_next"].copy()
            u.P = steps[k - 1]["p_next"].copy()
            u.sigmas_f = u.points_fn.sigma_points(u.x, u.P)
        tau = peer.step(st)
        for key, r in compare(peer, st, tau).items():
            worst[key] = max(worst[key], r)
    return worst


def free_run(tr, steps, variant, perturb=0.0):
    """The peer on its own from dualctl's z_0 (times 1 + perturb), P_0: the
    per-step largest relative difference against dualctl's outputs."""
    peer = Peer(tr, variant)
    peer.z0 = peer.z0 * (1.0 + perturb)
    peer.reset()
    out = []
    for st in steps:
        tau = peer.step(st)
        out.append(max(compare(peer, st, tau).values()))
    return out


def first_above(errs, tol):
    return next((k for k, e in enumerate(errs) if e > tol), None)


def timing(tr, steps, variant, seconds):
    peer = Peer(tr, variant)
    per_step = []
    started = time.perf_counter()
    while time.perf_counter() - started < seconds or len(per_step) < 3:
        peer.reset()
        t = time.perf_counter()
        for st in steps:
            peer.step(st)
        per_step.append((time.perf_counter() - t) / len(steps) * 1e6)
    per_step.sort()
    return per_step[len(per_step) // 2], per_step[0], len(per_step)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("trace", help="JSON written by `export_trace`")
    ap.add_argument("--rust-timing", help="JSON line printed by `export_trace --time`")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument(
        "--free-steps",
        type=int,
        default=150,
        help="steps over which the free run must match (beyond, rounding drifts grow; see README)",
    )
    ap.add_argument("--seconds", type=float, default=6.0, help="timing budget per variant")
    a = ap.parse_args()
    with open(a.trace) as fh:
        tr = json.load(fh)
    if tr["controller"] != "UT-DUA":
        sys.exit(f"peer: the trace is of {tr['controller']}, the peer is UT-DUA only")
    for i, st in enumerate(tr["steps"]):
        assert st["k"] == i
    steps = prepare(tr)
    print(f"trace: {tr['controller']}, L = {tr['L']}, N = {tr['N']}, {len(steps)} steps")
    failed = False
    for variant in ("predict", "shortcut"):
        worst = check_forced(tr, steps, variant)
        ok = all(w <= a.tol for w in worst.values())
        failed |= not ok
        print(
            f"check [{variant}] step by step from dualctl's (z_k, P_k), all {len(steps)} steps: "
            f"max relative difference z {worst['z']:.1e}, P {worst['P']:.1e}, tau {worst['tau']:.1e}"
            f" -> {'PASS' if ok else 'FAIL'} (tol {a.tol:g})"
        )
        errs = free_run(tr, steps, variant)
        head = max(errs[: a.free_steps])
        ok = head <= a.tol
        failed |= not ok
        above = first_above(errs, a.tol)
        print(
            f"check [{variant}] free run from dualctl's (z_0, P_0), first {a.free_steps} steps: "
            f"max relative difference {head:.1e} -> {'PASS' if ok else 'FAIL'}; "
            + (
                f"it exceeds {a.tol:g} from step {above} on (max {max(errs):.1e})"
                if above is not None
                else f"within {a.tol:g} over all {len(steps)} steps"
            )
        )
    # The free run's late drift is the filter's own sensitivity to rounding:
    # the peer against itself with z_0 perturbed by 1e-15 (relative) drifts
    # away at the same point.
    base = np.array(free_run(tr, steps, "shortcut"))
    peer_a, peer_b = Peer(tr, "shortcut"), Peer(tr, "shortcut")
    peer_b.z0 = peer_b.z0 * (1.0 + 1e-15)
    peer_b.reset()
    self_errs = []
    for st in steps:
        ta, tb = peer_a.step(st), peer_b.step(st)
        self_errs.append(max(rel(peer_a.ukf.x, peer_b.ukf.x), rel(ta, tb)))
    above = first_above(self_errs, a.tol)
    print(
        "sensitivity: the peer against itself with z_0 * (1 + 1e-15) differs by more than "
        f"{a.tol:g} from step {above} on (max {max(self_errs):.1e}); the free run against "
        f"dualctl from step {first_above(base, a.tol)} on"
    )
    if failed:
        sys.exit("peer: the estimates or torques differ from dualctl's")
    rust = None
    if a.rust_timing:
        with open(a.rust_timing) as fh:
            rust = json.loads(fh.read().strip().splitlines()[-1])
    result = {"steps": len(steps)}
    for variant in ("predict", "shortcut"):
        med, best, n = timing(tr, steps, variant, a.seconds)
        result[variant] = {"us_per_step": med, "us_per_step_min": best, "passes": n}
        line = f"peer [{variant}]: {med:.1f} us/step (median of {n} passes, best {best:.1f})"
        if rust:
            ours = rust["estimator_law_us_per_step"]
            full = rust["full_step_us_per_step"]
            result[variant]["ratio"] = med / ours
            result[variant]["ratio_full_step"] = med / full
            line += (
                f"; dualctl {ours:.2f} us/step (estimator + law), {full:.2f} us/step (full step)"
                f" -> ratio {med / ours:.0f}x ({med / full:.0f}x against the full step)"
            )
        print(line)
    if rust:
        result["dualctl"] = rust
    print("RESULT " + json.dumps(result))


if __name__ == "__main__":
    main()
