#!/usr/bin/env python3
"""Python peers for ONE 300 ms laboratory impact: how long does it take, and how
accurate is it?

The scenario is "lab_tensed" of tests/fixtures/impacts.json, taken from
tools/oracle/gen_impacts.py (SCENARIOS) and checked against the fixture: human
preset, joints k_c7 20.28, k_oc 30.10, b_c7 2.854, b_oc 3.048, upright start,
half-sine 180 N over 70 ms from t = 0 at the head CoM, direction (-1, 0),
gravity 9.81 with preload -G(q0) (MODEL.md sections 3 and 5), 0.3 s.

Accuracy is always the same number: the head angular velocity w = dtheta +
dphi at the fixture's 601 sample times (2 kHz, 0..0.3 s) against the
fixture's reference trace (MuJoCo qacc + DOP853 at rtol 1e-12), as
max |w - w_ref| / max |w_ref|.  The target is 1e-6.

Peers
-----
scipy   solve_ivp(method="DOP853") on the closed-form right-hand side of
        MODEL.md section 3 in scalar Python (math.sin/cos, explicit adjugate
        solve of the symmetric 3x3 M), two calls split at the pulse end
        (0.07 s) so no step crosses the kink, t_eval at 10 kHz (3001 points,
        every 5th is a fixture time).  Rows: the loosest rtol (atol = rtol/100,
        half-decade scan) that meets 1e-6, and rtol 1e-9 / atol 1e-11.
mujoco  mujoco.mj_step with opt.integrator = mjINT_RK4 on the model of
        tools/oracle/headneck_mj.py.  Springs, dampers, preload and the
        external force (J_com^T F, mj_jacBodyCom) go into qfrc_applied:
          per-step  : written once before each mj_step, as the brief says.
                      MuJoCo's RK4 holds qfrc_applied constant over its four
                      stages, so these forces are zero-order-held over the
                      step and the scheme is only FIRST order in dt.
          per-stage : written by an mjcb_control callback, which MuJoCo calls
                      inside every RK4 stage (after position/velocity stages,
                      d.time = stage time): genuine 4th-order RK4.
        For each, the largest step 0.5 ms / 2^k meeting 1e-6 is found by
        halving (every such step divides 0.5 ms and lands on 70 ms), and it
        and the typical 0.1 ms step are timed, as a plain loop a user would
        write and with the Python overhead minimised:
          per-step  min: precomputed force array, bound locals, scalar
                      updates, no Jacobian once the force is zero.
          per-stage min: springs/dampers as native jnt_stiffness/dof_damping
                      (C, per stage), constant preload in qfrc_applied, the
                      callback only during the pulse, then one
                      mj_step(m, d, nstep) C call per 0.5 ms sample.
          floor     : mj_step(m, d, nstep) over the whole 0.3 s in one call
                      with nothing updated (not the impact; accuracy n/a):
                      what MuJoCo's C RK4 alone costs for that many steps.
Times are wall-clock per simulation, best of N repeats (--repeat, default 20),
cut short when a row's repeats exceed --budget seconds (the "reps" column
says how many ran).  Model compilation and the fixture load are not timed.

Run:  python3 tools/peer/impact_peers.py [--repeat 20] [--budget 30] [--json]
      (--json: the table goes to stderr, JSON to stdout.)
Needs tools/oracle/requirements.txt (mujoco 4.0.1, numpy, scipy).
"""
import argparse
import json
import math
import os
import platform
import sys
import time

import mujoco
import numpy as np
import scipy
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "oracle"))
import gen_impacts as gi  # noqa: E402
import headneck_mj as hm  # noqa: E402

FIXTURE = os.path.join(ROOT, "tests", "fixtures", "impacts.json")
NAME = "lab_tensed"
TOL = 1e-6           # accuracy target: max |w - w_ref| / peak |w_ref|
SAMPLE = 0.0005      # fixture sample interval (2 kHz)
DT_MAX = SAMPLE      # MuJoCo steps are DT_MAX / 2^k

SC = next(s for s in gi.SCENARIOS if s["name"] == NAME)


def load_reference():
    """The fixture's w trace, after checking it is the scenario we simulate."""
    with open(FIXTURE) as f:
        rec = next(s for s in json.load(f)["scenarios"] if s["name"] == NAME)
    assert rec["anatomy"] == SC["anatomy"] and rec["joints"] == SC["joints"], "fixture/scenario mismatch"
    assert rec["force"] == SC["force"] and tuple(rec["direction"]) == tuple(SC["direction"])
    assert tuple(rec["point_head"]) == tuple(SC["point"]) == (0.0, 0.0), "force must act at the CoM"
    assert rec["duration"] == SC["duration"] == 0.3 and rec["sample_rate"] == 2000
    assert rec["gravity_preload"] and SC["preload"] and SC["force"]["type"] == "half_sine"
    assert rec["t"] == [i / 2000 for i in range(601)]
    return np.array(rec["angular_velocity"])


W_REF = load_reference()
W_PEAK = float(np.max(np.abs(W_REF)))


def err(w):
    return float(np.max(np.abs(np.asarray(w) - W_REF)) / W_PEAK)


AN = SC["anatomy"]
J = SC["joints"]
Q0 = np.array([math.radians(SC["initial"][0]), math.radians(SC["initial"][1]), 0.0])
PEAK, T_PULSE, T0 = SC["force"]["peak"], SC["force"]["duration"], SC["force"]["start"]
UX, UY = SC["direction"]
T_END = T0 + T_PULSE
DUR = SC["duration"]
assert T0 == 0.0


# ============================== SciPy peer ===================================
def make_rhs():
    """Scalar closed-form RHS of MODEL.md section 3, state (th, ph, x, dth, dph, dx)."""
    mH, mB, mN = AN["head_mass"], AN["body_mass"], AN["neck_mass"]
    L, h, Hzz, Nzz, g = (AN["lower_link_length"], AN["upper_link_length"],
                         AN["head_inertia"], AN["neck_inertia"], AN["gravity"])
    k1, k2, b1, b2 = J["k_c7"], J["k_oc"], J["b_c7"], J["b_oc"]
    th0, ph0 = float(Q0[0]), float(Q0[1])
    G0 = hm.cf_G(AN, Q0)                       # preload -G(q0)
    P1, P2 = float(G0[0]), float(G0[1])
    m11c = Hzz + Nzz + mH * (h * h + L * L) + mN * L * L / 4
    m11v = 2 * mH * h * L
    m12c = Hzz + mH * h * h
    m12v = mH * h * L
    M22 = Hzz + mH * h * h
    M33 = mH + mB + mN
    a13 = mH * L + mN * L / 2                  # (m_H + m_N/2) L
    mh = mH * h
    mhL = mH * h * L
    sin, cos, pi = math.sin, math.cos, math.pi
    w_pulse = pi / T_PULSE
    fxu, fyu = PEAK * UX, PEAK * UY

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
        # Q - C  (C: MODEL.md section 3, corrected forms)
        r1 = -k1 * (th - th0) - b1 * w1 + g * (a13 * st + mh * ss) - P1 - mhL * sp * (w12 - ws2)
        r2 = -k2 * (ph - ph0) - b2 * w2 + g * mh * ss - P2 - mhL * sp * w12
        r3 = -(a13 * st * w12 + mh * ss * ws2)
        if T0 <= t <= T_END:                    # J_v(CoM)^T F
            f = sin(w_pulse * (t - T0))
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


RHS = make_rhs()
TS10K = [i / 10000 for i in range(3001)]
I_SPLIT = 700
assert TS10K[I_SPLIT] == T_END and TS10K[::5] == [i / 2000 for i in range(601)]


def check_rhs():
    """Our scalar RHS == the oracle's closed form == MuJoCo's qacc (sanity)."""
    sim = gi.Sim(SC)
    rng = np.random.default_rng(1)
    worst = 0.0
    for t in (0.0, 0.013, 0.035, 0.069, 0.1, 0.2):
        q = Q0 + rng.uniform(-0.4, 0.4, 3)
        qd = rng.uniform(-8, 8, 3)
        ours = np.array(RHS(t, np.concatenate([q, qd]))[3:])
        for other in (sim.qacc_closed_form(t, q, qd), sim.qacc(t, q, qd)[0]):
            worst = max(worst, float(np.max(np.abs(ours - other)) / np.max(np.abs(other))))
    assert worst < 1e-11, worst
    return worst


def scipy_sim(rtol, atol):
    """Returns (w at the 601 fixture times, nfev)."""
    y0 = np.concatenate([Q0, np.zeros(3)])
    s1 = solve_ivp(RHS, (0.0, T_END), y0, method="DOP853", t_eval=TS10K[:I_SPLIT + 1],
                   rtol=rtol, atol=atol)
    s2 = solve_ivp(RHS, (T_END, DUR), s1.y[:, -1], method="DOP853", t_eval=TS10K[I_SPLIT:],
                   rtol=rtol, atol=atol)
    assert s1.success and s2.success
    w = np.concatenate([s1.y[3] + s1.y[4], (s2.y[3] + s2.y[4])[1:]])  # 3001 samples at 10 kHz
    return w[::5], s1.nfev + s2.nfev


# ============================== MuJoCo peer ==================================
class MJ:
    """One compiled model (tools/oracle/headneck_mj.Chain) set up for RK4."""

    def __init__(self, native_springs=False):
        self.ch = ch = hm.Chain(AN, SC["point"])
        self.m, self.d = ch.m, ch.d
        self.m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        self.ic7, self.ioc, self.ix = (int(i) for i in ch.perm)
        self.head = ch.head
        self.q0 = ch.to_mj(Q0)
        self.K = ch.to_mj([J["k_c7"], J["k_oc"], 0.0])
        self.B = ch.to_mj([J["b_c7"], J["b_oc"], 0.0])
        # preload -G(q0) == +qfrc_bias(q0, 0) with gravity (MuJoCo's own G)
        self.pre = ch.to_mj(ch.bias(Q0, np.zeros(3), gravity=True))
        if native_springs:
            m = self.m
            for nm, k, b in (("c7", J["k_c7"], J["b_c7"]), ("oc", J["k_oc"], J["b_oc"])):
                jt = m.joint(nm)
                m.jnt_stiffness[jt.id] = k
                m.qpos_spring[jt.qposadr[0]] = Q0[0] if nm == "c7" else Q0[1]
                m.dof_damping[jt.dofadr[0]] = b

    def reset(self, dt):
        m, d = self.m, self.d
        m.opt.timestep = dt
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.q0
        d.qvel[:] = 0.0
        nsub = round(SAMPLE / dt)
        nstep = round(DUR / dt)
        npulse = round(T_END / dt)
        assert nsub * dt == SAMPLE and nstep == 600 * nsub and npulse * dt == T_END
        return nsub, nstep, npulse


def force(t):
    if T0 <= t <= T_END:
        f = PEAK * math.sin(math.pi * (t - T0) / T_PULSE)
        return f * UX, f * UY
    return 0.0, 0.0


# ---- per-step qfrc_applied (zero-order hold over the RK4 step) ---------------
def per_step_plain(mj, dt):
    """The loop as a user would write it: recompute kinematics at the new state,
    J_com^T F + springs + dampers + preload into qfrc_applied, mj_step."""
    nsub, nstep, _ = mj.reset(dt)
    m, d = mj.m, mj.d
    jacp = np.zeros((3, m.nv))
    w = [0.0]
    for n in range(nstep):
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacBodyCom(m, d, jacp, None, mj.head)
        fx, fy = force(n * dt)
        d.qfrc_applied[:] = (-mj.K * (d.qpos - mj.q0) - mj.B * d.qvel + mj.pre
                             + jacp.T @ np.array([fx, 0.0, fy]))
        mujoco.mj_step(m, d)
        if (n + 1) % nsub == 0:
            w.append(d.qvel[mj.ic7] + d.qvel[mj.ioc])
    return np.array(w)


def per_step_min(mj, dt):
    """Same arithmetic, less Python: precomputed force samples, bound locals,
    scalar element updates, no kinematics/Jacobian after the pulse."""
    nsub, nstep, npulse = mj.reset(dt)
    m, d = mj.m, mj.d
    a, b, c = mj.ic7, mj.ioc, mj.ix
    k1, k2, b1, b2 = J["k_c7"], J["k_oc"], J["b_c7"], J["b_oc"]
    q01, q02 = float(mj.q0[a]), float(mj.q0[b])
    p1, p2, p3 = (float(v) for v in mj.pre[[a, b, c]])
    ph = np.sin(np.pi * np.arange(npulse) * dt / T_PULSE) * PEAK
    FX, FY = (ph * UX).tolist(), (ph * UY).tolist()
    qpos, qvel, qfa = d.qpos, d.qvel, d.qfrc_applied
    jacp = np.zeros((3, m.nv))
    jx, jz = jacp[0], jacp[2]
    step, kin, compos, jac = mujoco.mj_step, mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_jacBodyCom
    head = mj.head
    w = [0.0] * 601
    for n in range(npulse):
        kin(m, d)
        compos(m, d)
        jac(m, d, jacp, None, head)
        fx, fy = FX[n], FY[n]
        qfa[a] = -k1 * (qpos[a] - q01) - b1 * qvel[a] + p1 + jx[a] * fx + jz[a] * fy
        qfa[b] = -k2 * (qpos[b] - q02) - b2 * qvel[b] + p2 + jx[b] * fx + jz[b] * fy
        qfa[c] = p3 + jx[c] * fx + jz[c] * fy
        step(m, d)
        if (n + 1) % nsub == 0:
            w[(n + 1) // nsub] = qvel[a] + qvel[b]
    qfa[c] = p3
    for n in range(npulse, nstep):
        qfa[a] = -k1 * (qpos[a] - q01) - b1 * qvel[a] + p1
        qfa[b] = -k2 * (qpos[b] - q02) - b2 * qvel[b] + p2
        step(m, d)
        if (n + 1) % nsub == 0:
            w[(n + 1) // nsub] = qvel[a] + qvel[b]
    return np.array(w)


# ---- per-stage qfrc_applied (mjcb_control: genuine RK4) ---------------------
def per_stage_plain(mj, dt):
    nsub, nstep, _ = mj.reset(dt)
    head, K, B, q0, pre = mj.head, mj.K, mj.B, mj.q0, mj.pre
    jacp = np.zeros((3, mj.m.nv))

    def control(m, d):       # kinematics are current: called after the pos/vel stages
        fx, fy = force(d.time)
        mujoco.mj_jacBodyCom(m, d, jacp, None, head)
        d.qfrc_applied[:] = -K * (d.qpos - q0) - B * d.qvel + pre + jacp.T @ np.array([fx, 0.0, fy])

    m, d = mj.m, mj.d
    w = [0.0]
    mujoco.set_mjcb_control(control)
    try:
        for n in range(nstep):
            mujoco.mj_step(m, d)
            if (n + 1) % nsub == 0:
                w.append(d.qvel[mj.ic7] + d.qvel[mj.ioc])
    finally:
        mujoco.set_mjcb_control(None)
    return np.array(w)


def per_stage_min(mj, dt):
    """mj must have native_springs=True: springs/dampers in C (mj_passive, every
    stage), preload constant in qfrc_applied, the Python callback only while the
    force is on, then one mj_step(m, d, nsub) call per 0.5 ms sample."""
    nsub, nstep, npulse = mj.reset(dt)
    m, d = mj.m, mj.d
    a, b, c = mj.ic7, mj.ioc, mj.ix
    p1, p2, p3 = (float(v) for v in mj.pre[[a, b, c]])
    qvel, qfa = d.qvel, d.qfrc_applied
    qfa[a], qfa[b], qfa[c] = p1, p2, p3
    jacp = np.zeros((3, m.nv))
    jx, jz = jacp[0], jacp[2]
    jac, head, sin, wp = mujoco.mj_jacBodyCom, mj.head, math.sin, math.pi / T_PULSE
    fxu, fyu = PEAK * UX, PEAK * UY

    def control(m_, d_):
        f = sin(wp * d_.time)
        fx, fy = fxu * f, fyu * f
        jac(m_, d_, jacp, None, head)
        qfa[a] = p1 + jx[a] * fx + jz[a] * fy
        qfa[b] = p2 + jx[b] * fx + jz[b] * fy
        qfa[c] = p3 + jx[c] * fx + jz[c] * fy

    w = [0.0] * 601
    step = mujoco.mj_step
    mujoco.set_mjcb_control(control)
    try:
        for i in range(1, npulse // nsub + 1):
            step(m, d, nsub)
            w[i] = qvel[a] + qvel[b]
    finally:
        mujoco.set_mjcb_control(None)
    qfa[a], qfa[b], qfa[c] = p1, p2, p3
    for i in range(npulse // nsub + 1, 601):
        step(m, d, nsub)
        w[i] = qvel[a] + qvel[b]
    return np.array(w)


def floor_c(mj, dt):
    """Not the impact: the C cost of nstep RK4 steps in one call."""
    _, nstep, _ = mj.reset(dt)
    mujoco.mj_step(mj.m, mj.d, nstep)
    return None


# ============================== harness ======================================
def bench(fn, repeat, budget):
    """Best wall time of up to `repeat` runs (stops early past `budget` s)."""
    times, out = [], None
    total = 0.0
    while len(times) < repeat:
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        times.append(dt)
        total += dt
        if total > budget:
            break
    return min(times), len(times), out


def halving(run, max_halvings, log):
    """Largest DT_MAX / 2^k whose run meets TOL; returns (dt, err, history)."""
    hist = []
    for k in range(max_halvings + 1):
        dt = DT_MAX / 2 ** k
        e = err(run(dt))
        hist.append((dt, e))
        log(f"  halving: dt = {dt * 1e3:.6g} ms  err {e:.3e}")
        if e <= TOL:
            return dt, e, hist
    return None, None, hist


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=20, help="repeats per row, best taken (default 20)")
    ap.add_argument("--budget", type=float, default=30.0,
                    help="stop repeating a row once its runs exceed this many seconds (default 30)")
    ap.add_argument("--max-halvings", type=int, default=16)
    ap.add_argument("--json", action="store_true", help="JSON to stdout, table to stderr")
    args = ap.parse_args()
    out = sys.stderr if args.json else sys.stdout

    def log(s):
        print(s, file=out, flush=True)

    rows = []
    searches = {"scipy_rtol_scan": [], "mujoco_halving": {}}

    def row(peer, setting, t, reps, e, **extra):
        r = dict(peer=peer, setting=setting, us_per_sim=t * 1e6, repeats=reps, err_over_peak=e)
        r.update(extra)
        rows.append(r)
        es = "n/a" if e is None else f"{e:.2e}"
        log(f"  -> {peer:8s} {setting:58s} {t * 1e6:12.0f} us  err {es}  (best of {reps})")

    la = os.getloadavg()
    log(f"{NAME}: peak |w_ref| = {W_PEAK:.6f} rad/s, target err <= {TOL:g}; "
        f"python {platform.python_version()}, mujoco {mujoco.__version__}, scipy {scipy.__version__}, "
        f"numpy {np.__version__}; load avg at start {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}")
    log(f"scalar RHS vs oracle closed form and MuJoCo qacc: max rel diff {check_rhs():.1e}")

    # ---- SciPy ----
    chosen = None
    for j in range(6, 25):                        # rtol 1e-3 .. 1e-12, half decades
        rtol = float(f"{10 ** (-j / 2):.0e}")
        w, nfev = scipy_sim(rtol, rtol / 100)
        e = err(w)
        log(f"  scipy scan: rtol {rtol:.0e} atol {rtol / 100:.0e}  err {e:.3e}  nfev {nfev}")
        searches["scipy_rtol_scan"].append(dict(rtol=rtol, atol=rtol / 100, err_over_peak=e, nfev=nfev))
        if e <= TOL:
            chosen = (rtol, rtol / 100)
            break
    assert chosen, "no rtol met the target"
    for rtol, atol in (chosen, (1e-9, 1e-11)):
        t, reps, (w, nfev) = bench(lambda: scipy_sim(rtol, atol), args.repeat, args.budget)
        row("scipy", f"DOP853 rtol={rtol:.0e} atol={atol:.0e} (nfev {nfev})", t, reps, err(w),
            rtol=rtol, atol=atol, nfev=nfev)

    # ---- MuJoCo ----
    mj = MJ()
    mjn = MJ(native_springs=True)
    # the fast loops do the same arithmetic as the plain ones (checked here at 0.5 ms)
    for f_plain, f_min, o in ((per_step_plain, per_step_min, mj), (per_stage_plain, per_stage_min, mjn)):
        d = float(np.max(np.abs(f_plain(mj, DT_MAX) - f_min(o, DT_MAX))) / W_PEAK)
        log(f"  {f_plain.__name__} vs {f_min.__name__} at 0.5 ms: max |diff|/peak {d:.1e}")
        assert d < 1e-12, d
    for label, plain, fast, obj in (("per-stage qfrc_applied (mjcb_control)", per_stage_plain, per_stage_min, mjn),
                                    ("per-step qfrc_applied (held over RK4 stages)", per_step_plain, per_step_min, mj)):
        log(f"mujoco RK4, {label}: halving search")
        dt_ok, e_ok, hist = halving(lambda dt: fast(obj, dt), args.max_halvings, log)
        searches["mujoco_halving"][label] = [dict(dt=dt, err_over_peak=e) for dt, e in hist]
        settings = [(0.0001, "typical")]
        if dt_ok is not None:
            settings.insert(0, (dt_ok, "largest meeting 1e-6"))
        else:
            log(f"  no step down to {DT_MAX / 2 ** args.max_halvings * 1e3:.3g} ms met the target")
        for dt, why in settings:
            tag = f"{label.split(' ')[0]} dt={dt * 1e3:.6g} ms ({why})"
            t, reps, w = bench(lambda: plain(mj, dt), args.repeat, args.budget)
            row("mujoco", tag + " plain loop", t, reps, err(w), dt=dt)
            t, reps, w = bench(lambda: fast(obj, dt), args.repeat, args.budget)
            row("mujoco", tag + " min overhead", t, reps, err(w), dt=dt)
            t, reps, _ = bench(lambda: floor_c(mj, dt), args.repeat, args.budget)
            row("mujoco", f"floor: mj_step(m,d,{round(DUR / dt)}) one C call, dt={dt * 1e3:.6g} ms",
                t, reps, None, dt=dt)

    # ---- table ----
    la2 = os.getloadavg()
    log("")
    log(f"{'peer':8s} {'setting':78s} {'us/sim':>12s} {'err/peak':>9s} reps")
    for r in rows:
        es = "n/a" if r["err_over_peak"] is None else f"{r['err_over_peak']:.2e}"
        log(f"{r['peer']:8s} {r['setting']:78s} {r['us_per_sim']:12.0f} {es:>9s} {r['repeats']:4d}")
    log(f"load avg at end {la2[0]:.2f} {la2[1]:.2f} {la2[2]:.2f} ({os.cpu_count()} cpus)")
    if args.json:
        json.dump(dict(scenario=NAME, target=TOL, w_peak=W_PEAK, metric="max|w - w_ref|/max|w_ref| "
                       "at the fixture's 601 times", load_start=la, load_end=la2,
                       versions=dict(python=platform.python_version(), mujoco=mujoco.__version__,
                                     scipy=scipy.__version__, numpy=np.__version__),
                       rows=rows, searches=searches), sys.stdout, indent=1)
        print()


if __name__ == "__main__":
    main()
