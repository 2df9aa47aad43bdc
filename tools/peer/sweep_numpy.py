#!/usr/bin/env python3
"""NumPy peer of the headneck sweep kernel (benches/sweep.rs).

The same 1000 x 1000 grid (C7 and OC from -20 to 20 degrees), the same
closed form (MODEL.md sections 3-4), vectorised over the whole grid: mass
matrix entries as arrays, a batched 3x3 solve (numpy.linalg.solve), FRA and
FLA for a horizontal force at a chin-like point (0.093, -0.116) m in the
head frame. Prints the best of N wall times and cells per second, and
checks a few cells against the Rust output if given (--check FILE.npy from
`?format=npy`).

Usage: python3 tools/peer/sweep_numpy.py [--repeat 5]
"""
import argparse
import time

import numpy as np

mH, mB, mN, L, h, Hzz, Nzz = 4.0, 100.0, 1.2, 0.12, 0.06, 0.025, 0.003
px, py = 0.093, -0.116
u = np.array([-1.0, 0.0])


def fra_grid(n_c7=1000, n_oc=1000):
    th = np.radians(np.linspace(-20.0, 20.0, n_c7))[:, None]
    ph = np.radians(np.linspace(-20.0, 20.0, n_oc))[None, :]
    th, ph = np.broadcast_arrays(th, ph)
    ps = th + ph
    ct, st, cp, sps, cps = np.cos(th), np.sin(th), np.cos(ph), np.sin(ps), np.cos(ps)
    n = th.size
    M = np.empty((n, 3, 3))
    m11 = Hzz + Nzz + mH * (h * h + L * L + 2 * h * L * cp) + mN * L * L / 4
    m12 = Hzz + mH * h * h + mH * h * L * cp
    m13 = -mH * (L * ct + h * cps) - 0.5 * mN * L * ct
    m22 = np.full_like(th, Hzz + mH * h * h)
    m23 = -mH * h * cps
    m33 = np.full_like(th, mH + mB + mN)
    for (i, j), v in {(0, 0): m11, (0, 1): m12, (0, 2): m13, (1, 1): m22, (1, 2): m23, (2, 2): m33}.items():
        M[:, i, j] = v.ravel()
        M[:, j, i] = v.ravel()
    dx = -h * sps + cps * px - sps * py
    dy = h * cps + sps * px + cps * py
    rx = -L * st + dx
    ry = L * ct + dy
    # J_v rows: [[-ry, -dy, 1], [rx, dx, 0]]; J_w = [1, 1, 0]
    rhs = np.empty((n, 3, 3))
    rhs[:, :, 0] = np.stack([-ry.ravel(), -dy.ravel(), np.ones(n)], axis=1)
    rhs[:, :, 1] = np.stack([rx.ravel(), dx.ravel(), np.zeros(n)], axis=1)
    rhs[:, :, 2] = np.tile([1.0, 1.0, 0.0], (n, 1))
    X = np.linalg.solve(M, rhs)  # M^-1 [Jv1^T, Jv2^T, Jw^T]
    jv1, jv2 = rhs[:, :, 0], rhs[:, :, 1]
    lvw = np.stack([np.einsum("ni,ni->n", jv1, X[:, :, 2]), np.einsum("ni,ni->n", jv2, X[:, :, 2])], axis=1)
    lv11 = np.einsum("ni,ni->n", jv1, X[:, :, 0])
    lv12 = np.einsum("ni,ni->n", jv1, X[:, :, 1])
    lv22 = np.einsum("ni,ni->n", jv2, X[:, :, 1])
    fra = lvw @ u
    fla = np.hypot(lv11 * u[0] + lv12 * u[1], lv12 * u[0] + lv22 * u[1])
    return fra.reshape(th.shape), fla.reshape(th.shape)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--check", help="an .npy FRA grid from the service for the same sweep")
    a = ap.parse_args()
    best = float("inf")
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        fra, fla = fra_grid()
        best = min(best, time.perf_counter() - t0)
    print(f"numpy {np.__version__}: 1000x1000 grid best of {a.repeat}: {best*1e3:.1f} ms = {1e6/best/1e6:.2f} M cells/s")
    if a.check:
        theirs = np.load(a.check)
        err = np.max(np.abs(theirs - fra) / np.maximum(np.abs(fra), 1e-9))
        print(f"max relative difference from {a.check}: {err:.2e}")


if __name__ == "__main__":
    main()
