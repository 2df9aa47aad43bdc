#!/usr/bin/env python3
"""SciPy peer for ONE fitting-objective evaluation (MODEL.md section 6), and
for that objective inside a short SciPy differential-evolution run.

What is timed
-------------
The objective of benches/fit.rs ("fit/one_objective_evaluation"): simulate 3
laboratory trials and sum the squared differences of the head angular
velocity w = dtheta + dphi from "measured" data at the measured sample times.
  * human preset (m_H 4, m_B 100, m_N 1.2, L 0.12, h 0.06, H_zz 0.025,
    N_zz 0.003, sliding torso, g 9.81), preload -G(q0), upright start
    (MODEL.md sections 2, 3);
  * force at the head CoM, direction (-1, 0), half-sines from t = 0:
    (150 N, 60 ms), (175 N, 70 ms), (200 N, 80 ms) (MODEL.md section 5);
  * records of 0.5 s at 2 kHz: 1001 samples, t = i/2000;
  * evaluated at k_c7 20, k_oc 30, b_c7 2.8, b_oc 3.0; "measured" data = the
    same simulation (DOP853, same tolerances) at subject 2 tensed
    (20.28, 30.10, 2.854, 3.048).
Each trial is two solve_ivp calls split at the pulse end (no step crosses
the force kink; the second starts from the first's end state), rtol 1e-9,
atol 1e-11, t_eval = the 1001 sample times, on a scalar closed-form RHS of
MODEL.md section 3 (math.sin/cos, explicit adjugate solve of the symmetric
3x3 M).  The RHS is written here rather than imported: the one in
tools/peer/impact_peers.py (make_rhs) is a closure over that module's single
fixed scenario (joints, peak, duration) and importing the module loads its
fixture, so it cannot be reused for other joints or pulses.  Methods: DOP853
(the same method as the Rust DOP853, at the same tolerances) and RK45
(SciPy's Dormand-Prince 5(4), the method of the crate engine the Rust
service can swap in).

(1) best of N (--repeat, default 10) wall time per evaluation -> evaluations/s.
(2) scipy.optimize.differential_evolution on the same objective (DOP853 by
    default, --de-method), bounds k in [0, 1000], b in [0, 30], maxiter=2,
    popsize=4 (16 members -> 16 * (1 + 2) = 48 evaluations), seed 1,
    polish=False, workers=1 (one core): evaluations done, wall time,
    evaluations/s.  This shows the evaluation rate inside an optimiser; it
    does not find the optimum with this budget.
Before timing, the RHS is checked against MuJoCo's qacc through the oracle
(tools/oracle/gen_impacts.Sim) at random states (not timed), and the
objective at the subject-2 parameters is checked to be 0.

Compared with: the Rust objective of benches/fit.rs (DOP853, rtol 1e-9 /
atol 1e-11, restarted at the pulse end; 425 us per evaluation on one core =
2350 evaluations/s as measured by the project; --rust-us to change), shown
as the ratio SciPy time / Rust time.

Run:  python3 tools/peer/fit_peer.py [--repeat 10] [--de-method DOP853] [--json]
      (--json: the table goes to stderr, JSON to stdout.)  ~10-30 s.
Needs tools/oracle/requirements.txt (numpy, scipy; mujoco for the check).
"""
import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.optimize import differential_evolution

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "oracle"))

AN = dict(head_mass=4.0, body_mass=100.0, neck_mass=1.2, lower_link_length=0.12,
          upper_link_length=0.06, head_inertia=0.025, neck_inertia=0.003,
          torso="sliding", gravity=9.81)
Q0 = (0.0, 0.0, 0.0)                       # upright start (theta, phi, x)
UX, UY = -1.0, 0.0                         # backward, at the head CoM
TRIALS = [(150.0, 0.060), (175.0, 0.070), (200.0, 0.080)]   # (peak N, duration s), t0 = 0
DUR = 0.5
TS = [i / 2000 for i in range(1001)]
SUBJECT2_TENSED = (20.28, 30.10, 2.854, 3.048)
EVAL_AT = (20.0, 30.0, 2.8, 3.0)
RTOL, ATOL = 1e-9, 1e-11
BOUNDS = [(0.0, 1000.0), (0.0, 1000.0), (0.0, 30.0), (0.0, 30.0)]
RUST_US = 208.6  # benches/fit.rs one_objective_evaluation, 2026-12-14 15:50 UTC (pass --rust-us to update)

# split index per trial: TS[i] == pulse end exactly (0.06 = 120/2000 etc.)
SPLITS = []
for _peak, _T in TRIALS:
    _i = round(_T * 2000)
    assert TS[_i] == _T
    SPLITS.append(_i)


def make_rhs(k1, k2, b1, b2, peak, T, an=AN, q0=Q0, ux=UX, uy=UY):
    """Scalar closed-form RHS of MODEL.md section 3, state (th, ph, x, dth, dph, dx);
    half-sine of `peak` N over [0, T] at the head CoM; springs rest at q0; preload -G(q0)."""
    mH, mB, mN = an["head_mass"], an["body_mass"], an["neck_mass"]
    L, h, Hzz, Nzz, g = (an["lower_link_length"], an["upper_link_length"],
                         an["head_inertia"], an["neck_inertia"], an["gravity"])
    th0, ph0 = float(q0[0]), float(q0[1])
    a13 = mH * L + mN * L / 2                  # (m_H + m_N/2) L
    mh = mH * h
    mhL = mH * h * L
    P1 = g * (a13 * math.sin(th0) + mh * math.sin(th0 + ph0))    # G(q0)
    P2 = g * mh * math.sin(th0 + ph0)
    m11c = Hzz + Nzz + mH * (h * h + L * L) + mN * L * L / 4
    m11v = 2 * mhL
    m12c = Hzz + mH * h * h
    m12v = mhL
    M22 = Hzz + mH * h * h
    M33 = mH + mB + mN
    sin, cos = math.sin, math.cos
    wp = math.pi / T
    fxu, fyu = peak * ux, peak * uy

    def rhs(t, y):
        th, ph, _x, w1, w2, vx = y.tolist()
        s = th + ph
        ct, st, cp, sp, cs, ss = cos(th), sin(th), cos(ph), sin(ph), cos(s), sin(s)
        M11 = m11c + m11v * cp
        M12 = m12c + m12v * cp
        M13 = -a13 * ct - mh * cs
        M23 = -mh * cs
        ws2 = (w1 + w2) * (w1 + w2)
        w12 = w1 * w1
        r1 = -k1 * (th - th0) - b1 * w1 + g * (a13 * st + mh * ss) - P1 - mhL * sp * (w12 - ws2)
        r2 = -k2 * (ph - ph0) - b2 * w2 + g * mh * ss - P2 - mhL * sp * w12
        r3 = -(a13 * st * w12 + mh * ss * ws2)
        if 0.0 <= t <= T:                       # J_v(CoM)^T F
            f = sin(wp * t)
            fx, fy = fxu * f, fyu * f
            hc, hs = h * cs, h * ss
            r1 += (-L * ct - hc) * fx + (-L * st - hs) * fy
            r2 += -hc * fx - hs * fy
            r3 += fx
        A11 = M22 * M33 - M23 * M23
        A12 = M13 * M23 - M12 * M33
        A13 = M12 * M23 - M13 * M22
        A22 = M11 * M33 - M13 * M13
        A23 = M12 * M13 - M11 * M23
        A33 = M11 * M22 - M12 * M12
        inv = 1.0 / (M11 * A11 + M12 * A12 + M13 * A13)
        return (w1, w2, vx,
                (A11 * r1 + A12 * r2 + A13 * r3) * inv,
                (A12 * r1 + A22 * r2 + A23 * r3) * inv,
                (A13 * r1 + A23 * r2 + A33 * r3) * inv)
    return rhs


Y0 = np.array([*Q0, 0.0, 0.0, 0.0])


def simulate(p, trial, method):
    """w at the 1001 sample times of one trial; returns (w, nfev)."""
    peak, T = TRIALS[trial]
    i = SPLITS[trial]
    rhs = make_rhs(p[0], p[1], p[2], p[3], peak, T)
    s1 = solve_ivp(rhs, (0.0, T), Y0, method=method, t_eval=TS[:i + 1], rtol=RTOL, atol=ATOL)
    s2 = solve_ivp(rhs, (T, DUR), s1.y[:, -1], method=method, t_eval=TS[i:], rtol=RTOL, atol=ATOL)
    if not (s1.success and s2.success):
        return None, s1.nfev + s2.nfev
    w = np.concatenate([s1.y[3] + s1.y[4], (s2.y[3] + s2.y[4])[1:]])
    return w, s1.nfev + s2.nfev


MEASURED = [simulate(SUBJECT2_TENSED, k, "DOP853")[0] for k in range(len(TRIALS))]
for _w in MEASURED:
    assert _w is not None and len(_w) == 1001


class Objective:
    def __init__(self, method):
        self.method = method
        self.calls = 0
        self.nfev = 0

    def __call__(self, p):
        self.calls += 1
        c = 0.0
        for k, meas in enumerate(MEASURED):
            w, nfev = simulate(p, k, self.method)
            self.nfev += nfev
            if w is None:
                return math.inf
            d = w - meas
            c += float(d @ d)
        return c


def check_rhs():
    """Our RHS == MuJoCo's qacc (oracle gen_impacts.Sim), relative, at random states."""
    import gen_impacts as gi
    worst = 0.0
    rng = np.random.default_rng(1)
    for (peak, T), p in zip(TRIALS, (SUBJECT2_TENSED, EVAL_AT, (500.0, 7.0, 25.0, 0.3))):
        sc = dict(name="x", anatomy=AN, joints=dict(zip(("k_c7", "k_oc", "b_c7", "b_oc"), p)),
                  initial=(0.0, 0.0), point=(0.0, 0.0),
                  force={"type": "half_sine", "peak": peak, "duration": T, "start": 0.0},
                  direction=(UX, UY), duration=DUR, sample_rate=2000, preload=True)
        sim = gi.Sim(sc)
        rhs = make_rhs(*p, peak, T)
        for t in (0.0, 0.2 * T, 0.5 * T, 0.99 * T, T + 0.01, 0.4):
            q = np.array(Q0) + rng.uniform(-0.4, 0.4, 3)
            qd = rng.uniform(-8, 8, 3)
            ours = np.array(rhs(t, np.concatenate([q, qd]))[3:])
            ref = sim.qacc(t, q, qd)[0]
            worst = max(worst, float(np.max(np.abs(ours - ref)) / np.max(np.abs(ref))))
    assert worst < 1e-10, worst
    return worst


def best_of(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=10, help="best of N evaluations (default 10)")
    ap.add_argument("--de-method", default="DOP853", choices=["DOP853", "RK45"])
    ap.add_argument("--de-maxiter", type=int, default=2)
    ap.add_argument("--de-popsize", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rust-us", type=float, default=RUST_US,
                    help="Rust us per evaluation for the ratio column (default 425)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    out = sys.stderr if a.json else sys.stdout

    def log(s=""):
        print(s, file=out, flush=True)

    rhs_err = check_rhs()
    zero = Objective("DOP853")(SUBJECT2_TENSED)
    assert zero == 0.0, zero

    rows = []
    for method in ("DOP853", "RK45"):
        obj = Objective(method)
        obj(EVAL_AT)                                    # warm-up
        nfev1 = obj.nfev
        best, cost = best_of(lambda: obj(EVAL_AT), a.repeat)
        rows.append(dict(kind="one evaluation", method=method, evals=1, repeat=a.repeat,
                         wall_s=best, us_per_eval=best * 1e6, evals_per_s=1.0 / best,
                         rhs_calls_per_eval=nfev1, cost=cost))

    obj = Objective(a.de_method)
    t0 = time.perf_counter()
    res = differential_evolution(obj, BOUNDS, maxiter=a.de_maxiter, popsize=a.de_popsize,
                                 seed=a.seed, polish=False, workers=1, updating="immediate",
                                 tol=0.0)
    wall = time.perf_counter() - t0
    rows.append(dict(kind=f"DE maxiter={a.de_maxiter} popsize={a.de_popsize}",
                     method=a.de_method, evals=obj.calls, repeat=1, wall_s=wall,
                     us_per_eval=wall / obj.calls * 1e6, evals_per_s=obj.calls / wall,
                     rhs_calls_per_eval=obj.nfev / obj.calls, cost=float(res.fun),
                     de_nfev=int(res.nfev), best_x=[float(v) for v in res.x]))
    for r in rows:
        r["vs_rust"] = r["us_per_eval"] / a.rust_us

    log(f"fit objective peer: 3 trials x 1001 samples (0.5 s @ 2 kHz), rtol {RTOL:g} atol {ATOL:g}, "
        f"split at pulse end; eval at {EVAL_AT}, data = subject 2 tensed {SUBJECT2_TENSED}")
    log(f"python {platform.python_version()}  numpy {np.__version__}  scipy {scipy.__version__}  "
        f"{platform.machine()}  one core; RHS vs MuJoCo qacc max rel err {rhs_err:.1e}")
    log(f"Rust (benches/fit.rs one_objective_evaluation): {a.rust_us:g} us/eval = "
        f"{1e6 / a.rust_us:.0f} evals/s")
    log()
    hdr = f"{'row':<24} {'method':<7} {'evals':>5} {'wall s':>9} {'us/eval':>10} {'evals/s':>8} {'RHS/eval':>8} {'x Rust':>7}  cost"
    log(hdr)
    log("-" * len(hdr))
    for r in rows:
        log(f"{r['kind']:<24} {r['method']:<7} {r['evals']:>5} {r['wall_s']:>9.4f} "
            f"{r['us_per_eval']:>10.0f} {r['evals_per_s']:>8.1f} {r['rhs_calls_per_eval']:>8.0f} "
            f"{r['vs_rust']:>7.1f}  {r['cost']:.6g}")
    log(f"(one evaluation: best of {a.repeat}; DE: seed {a.seed}, polish=False, workers=1, "
        f"scipy nfev {rows[-1]['de_nfev']}, best x {[round(v, 3) for v in rows[-1]['best_x']]})")

    if a.json:
        print(json.dumps(dict(
            scenario=dict(anatomy=AN, initial=Q0[:2], direction=[UX, UY], point="head CoM",
                          trials=[dict(peak=p, duration=T, start=0.0) for p, T in TRIALS],
                          duration=DUR, samples=len(TS), preload="-G(q0)",
                          eval_at=EVAL_AT, measured_from=SUBJECT2_TENSED, rtol=RTOL, atol=ATOL,
                          bounds=BOUNDS),
            rust_us_per_eval=a.rust_us, rhs_check_max_rel_err=rhs_err,
            python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
            rows=rows), indent=2))


if __name__ == "__main__":
    main()
