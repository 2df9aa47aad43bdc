#!/usr/bin/env python3
"""Write tests/fixtures/impacts.json: impact responses of the head-neck chain,
MuJoCo dynamics (qacc from mj_forward) integrated by SciPy DOP853 at tight
tolerance, piecewise between every force breakpoint and every output sample
time (no step straddles a kink; no dense-output interpolation).

Options:
  --check   also rerun every scenario at rtol=1e-10 (atol=1e-12), and with
            every sample interval split into 8 restarted substeps at rtol=1e-13
            (atol=1e-15), and print the difference from the written traces,
            relative to each trace's peak (see README).
"""

import math
import os
import sys
import time

import mujoco
import numpy as np
import scipy
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import headneck_mj as hm  # noqa: E402

RTOL = 1e-12
ATOL = 1e-14
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT = os.path.join(ROOT, "tests", "fixtures", "impacts.json")


def joints(k_c7, k_oc, b_c7, b_oc):
    return {"k_c7": k_c7, "k_oc": k_oc, "b_c7": b_c7, "b_oc": b_oc}


def human(**kw):
    an = dict(hm.HUMAN)
    an.update(kw)
    return an


D20 = math.radians(20.0)
SCENARIOS = [
    dict(name="lab_tensed", anatomy=human(), joints=joints(20.28, 30.10, 2.854, 3.048),
         initial=(0.0, 0.0), point=(0.0, 0.0),
         force={"type": "half_sine", "peak": 180.0, "duration": 0.070, "start": 0.0},
         direction=(-1.0, 0.0), duration=0.3, sample_rate=2000, preload=True),
    dict(name="lab_relaxed", anatomy=human(), joints=joints(1.197, 0.552, 1.471, 0.555),
         initial=(0.0, 0.0), point=(0.0, 0.0),
         force={"type": "half_sine", "peak": 150.0, "duration": 0.065, "start": 0.0},
         direction=(-1.0, 0.0), duration=0.3, sample_rate=2000, preload=True),
    dict(name="delayed_offcentre", anatomy=human(), joints=joints(26.11, 45.82, 2.303, 5.504),
         initial=(10.0, -15.0), point=(0.05, 0.08),
         force={"type": "half_sine", "peak": 300.0, "duration": 0.030, "start": 0.020},
         direction=(-0.8, -0.6), duration=0.25, sample_rate=4000, preload=True),
    dict(name="impulse_chin", anatomy=human(), joints=joints(1.696, 3.786, 2.234, 1.147),
         initial=(-5.0, 10.0), point=(0.09, -0.07),
         force={"type": "impulse", "impulse": 6.0, "duration": 0.020, "start": 0.005},
         direction=(-math.cos(D20), math.sin(D20)), duration=0.2, sample_rate=5000, preload=True),
    dict(name="trace_force", anatomy=human(), joints=joints(4.703, 16.69, 2.813, 0.097),
         initial=(0.0, 0.0), point=(0.02, 0.03),
         force={"type": "trace", "t": [0.005, 0.015, 0.035, 0.055, 0.085],
                "fx": [0.0, -100.0, -250.0, -80.0, 0.0], "fy": [0.0, 20.0, 50.0, 10.0, 0.0]},
         direction=None, duration=0.2, sample_rate=2000, preload=True),
    dict(name="woodpecker_fixed", anatomy=dict(hm.WOODPECKER), joints=joints(0.05, 0.02, 0.002, 0.001),
         initial=(30.0, -20.0), point=(0.03, 0.0),
         force={"type": "half_sine", "peak": 20.0, "duration": 0.001, "start": 0.0005},
         direction=(-1.0, 0.0), duration=0.02, sample_rate=20000, preload=True),
    dict(name="gravity_off", anatomy=human(gravity=0.0), joints=joints(13.89, 10.85, 2.072, 2.831),
         initial=(20.0, 10.0), point=(0.0, 0.0),
         force={"type": "half_sine", "peak": 200.0, "duration": 0.060, "start": 0.0},
         direction=(-1.0, 0.0), duration=0.3, sample_rate=2000, preload=True),
    dict(name="no_preload", anatomy=human(), joints=joints(27.15, 77.87, 1.597, 5.730),
         initial=(-10.0, 5.0), point=(0.0, 0.05),
         force={"type": "half_sine", "peak": 150.0, "duration": 0.080, "start": 0.0},
         direction=(-1.0, 0.0), duration=0.3, sample_rate=2000, preload=False),
]


class Force:
    def __init__(self, spec, direction):
        self.spec = spec
        self.type = spec["type"]
        if self.type in ("half_sine", "impulse"):
            self.T = spec["duration"]
            self.t0 = spec["start"]
            self.peak = spec["peak"] if self.type == "half_sine" else spec["impulse"] * math.pi / (2.0 * self.T)
            self.u = np.array(direction, float)
            self.kinks = [self.t0, self.t0 + self.T]
        elif self.type == "trace":
            self.tk = np.array(spec["t"], float)
            self.fx = np.array(spec["fx"], float)
            self.fy = np.array(spec["fy"], float)
            self.kinks = list(self.tk)
        else:
            raise ValueError(self.type)

    def __call__(self, t):
        if self.type == "trace":
            return np.array([np.interp(t, self.tk, self.fx, left=0.0, right=0.0),
                             np.interp(t, self.tk, self.fy, left=0.0, right=0.0)])
        if self.t0 <= t <= self.t0 + self.T:
            return self.peak * math.sin(math.pi * (t - self.t0) / self.T) * self.u
        return np.zeros(2)


class Sim:
    def __init__(self, sc):
        self.sc = sc
        self.an = sc["anatomy"]
        self.ch = hm.Chain(self.an, sc["point"])
        self.n = self.ch.n
        th0, ph0 = (math.radians(v) for v in sc["initial"])
        self.q0 = np.array([th0, ph0] + [0.0] * (self.n - 2))
        j = sc["joints"]
        self.k = np.array([j["k_c7"], j["k_oc"]] + [0.0] * (self.n - 2))
        self.b = np.array([j["b_c7"], j["b_oc"]] + [0.0] * (self.n - 2))
        self.force = Force(sc["force"], sc["direction"])
        # preload -G(q0) = +qfrc_bias(q0, 0) with gravity on (MuJoCo's G)
        if sc["preload"]:
            self.preload = self.ch.bias(self.q0, np.zeros(self.n), gravity=True)
            if self.n == 3:
                assert self.preload[2] == 0.0
        else:
            self.preload = np.zeros(self.n)
        self.nfev = 0

    def generalized_force(self, t, q, qd):
        """Q except gravity (MuJoCo adds that itself): springs, dampers, preload, J^T F."""
        ch = self.ch
        ch.set_state(q, qd)
        mujoco.mj_kinematics(ch.m, ch.d)
        mujoco.mj_comPos(ch.m, ch.d)
        jp = np.zeros((3, self.n))
        mujoco.mj_jacSite(ch.m, ch.d, jp, None, ch.site_point)
        F = self.force(t)
        qfrc_ext = jp.T @ np.array([F[0], 0.0, F[1]])           # MuJoCo dof order
        tau = -self.k * (q - self.q0) - self.b * qd              # our order
        return ch.to_mj(tau + self.preload) + qfrc_ext, F

    def qacc(self, t, q, qd):
        ch = self.ch
        Q, F = self.generalized_force(t, q, qd)
        ch.d.qfrc_applied[:] = Q
        mujoco.mj_forward(ch.m, ch.d)
        self.nfev += 1
        return ch.from_mj(ch.d.qacc), F

    def rhs(self, t, y):
        n = self.n
        qdd, _ = self.qacc(t, y[:n], y[n:])
        return np.concatenate([y[n:], qdd])

    def run(self, rtol=RTOL, atol=ATOL, substeps=1):
        """substeps > 1 (accuracy check only) also restarts at substeps-1 points
        evenly inside every sample interval."""
        sc, n = self.sc, self.n
        ns = int(round(sc["duration"] * sc["sample_rate"]))
        ts = [i / sc["sample_rate"] for i in range(ns + 1)]
        # every piece ends at a sample time or a force kink
        knots = list(ts)
        for a, b in zip(ts[:-1], ts[1:]):
            knots += [a + (b - a) * j / substeps for j in range(1, substeps)]
        for k in self.force.kinks:
            if 0.0 < k < ts[-1] and min(abs(k - s) for s in ts) > 1e-12:
                knots.append(k)
        knots = sorted(knots)
        sample_idx = {t: i for i, t in enumerate(ts)}
        y = np.concatenate([self.q0, np.zeros(n)])
        states = [y.copy()]
        for ta, tb in zip(knots[:-1], knots[1:]):
            sol = solve_ivp(self.rhs, (ta, tb), y, method="DOP853", rtol=rtol, atol=atol)
            if not sol.success:
                raise RuntimeError(sol.message)
            assert sol.t[-1] == tb
            y = sol.y[:, -1].copy()
            if tb in sample_idx:
                states.append(y.copy())
        assert len(states) == len(ts)
        out = {k: [] for k in ("q", "qd", "qdd", "angular_velocity", "angular_acceleration",
                               "linear_acceleration", "force_samples", "lin_rne", "lin_cf")}
        ch = self.ch
        for t, y in zip(ts, states):
            q, qd = y[:n], y[n:]
            qdd, F = self.qacc(t, q, qd)          # leaves mj_forward state at (t, y)
            Jc, _ = ch.jac_com()
            Jdc, _ = ch.jacdot_com()
            a_lin = Jc @ qdd + Jdc @ qd
            out["q"].append(q.tolist())
            out["qd"].append(qd.tolist())
            out["qdd"].append(qdd.tolist())
            out["angular_velocity"].append(float(qd[0] + qd[1]))
            out["angular_acceleration"].append(float(qdd[0] + qdd[1]))
            out["linear_acceleration"].append(a_lin.tolist())
            out["force_samples"].append([float(F[0]), float(F[1])])
            out["lin_rne"].append(ch.com_acc_rne().tolist())
            out["lin_cf"].append(hm.cf_com_acc(self.an, q, qd, qdd).tolist())
        out["t"] = ts
        return out

    # ---- closed-form RHS (MODEL.md section 3), cross-check only ----------------
    def qacc_closed_form(self, t, q, qd):
        an = self.an
        F = self.force(t)
        Q = (hm.cf_Jv(an, q, self.sc["point"]).T @ F
             - self.k * (q - self.q0) - self.b * qd + hm.cf_G(an, q))
        if self.sc["preload"]:
            Q = Q - hm.cf_G(an, self.q0)
        return np.linalg.solve(hm.cf_M(an, q), Q - hm.cf_C(an, q, qd))


def trace_keys():
    return ("q", "qd", "qdd", "angular_velocity", "angular_acceleration", "linear_acceleration")


def per_trace(out):
    """Every scalar trace of a run: name -> 1-D array."""
    res = {}
    for k in trace_keys():
        a = np.array(out[k], float)
        if a.ndim == 1:
            res[k] = a
        else:
            for j in range(a.shape[1]):
                res[f"{k}[{j}]"] = a[:, j]
    return res


def compare(ref, other):
    """max |diff| / peak |ref| for each trace; returns (worst, name)."""
    worst, name = 0.0, None
    A, B = per_trace(ref), per_trace(other)
    for k in A:
        peak = np.max(np.abs(A[k]))
        if peak == 0.0:
            assert np.max(np.abs(B[k])) == 0.0
            continue
        r = float(np.max(np.abs(A[k] - B[k])) / peak)
        if r > worst:
            worst, name = r, k
    return worst, name


def cross_check(sim, out):
    """MuJoCo vs closed forms: RHS at sample states, CoM acceleration at all samples."""
    n = sim.n
    idx = np.linspace(0, len(out["t"]) - 1, 9).round().astype(int).tolist()
    # add samples inside the force pulse
    F = np.array(out["force_samples"])
    on = np.nonzero(np.any(F != 0, axis=1))[0]
    idx += on[:: max(1, len(on) // 6)].tolist()
    worst_rhs = 0.0
    for i in idx:
        t = out["t"][i]
        q, qd = np.array(out["q"][i]), np.array(out["qd"][i])
        qdd_mj, _ = sim.qacc(t, q, qd)
        qdd_cf = sim.qacc_closed_form(t, q, qd)
        # relative to the scenario's peak |qdd|, and to this state's own |qdd|
        scale = max(np.max(np.abs(out["qdd"])) * 1e-3, np.max(np.abs(qdd_cf)))
        worst_rhs = max(worst_rhs, float(np.max(np.abs(qdd_mj - qdd_cf)) / scale))
    a = np.array(out["linear_acceleration"])
    peak = np.max(np.abs(a))
    lin_cf = float(np.max(np.abs(a - np.array(out["lin_cf"]))) / peak)
    lin_rne = float(np.max(np.abs(a - np.array(out["lin_rne"]))) / peak)
    # J^T F via mj_jacSite == mj_applyFT at one in-pulse sample
    i = on[len(on) // 2]
    q, qd = np.array(out["q"][i]), np.array(out["qd"][i])
    Q, Fv = sim.generalized_force(out["t"][i], q, qd)
    tau = sim.ch.to_mj(-sim.k * (q - sim.q0) - sim.b * qd + sim.preload)
    qf = np.zeros(n)
    mujoco.mj_applyFT(sim.ch.m, sim.ch.d, np.array([Fv[0], 0.0, Fv[1]]), np.zeros(3),
                      sim.ch.d.site_xpos[sim.ch.site_point].copy(), sim.ch.head, qf)
    aft = hm.relerr(Q - tau, qf)
    assert worst_rhs < 1e-10, (sim.sc["name"], worst_rhs)
    assert lin_cf < 1e-10 and lin_rne < 1e-10, (sim.sc["name"], lin_cf, lin_rne)
    assert aft < 1e-13, aft
    return dict(rhs=worst_rhs, lin_cf=lin_cf, lin_rne=lin_rne, applyFT=aft)


def scenario_record(sc, out):
    rec = {
        "name": sc["name"],
        "anatomy": sc["anatomy"],
        "joints": sc["joints"],
        "initial": {"c7_deg": sc["initial"][0], "oc_deg": sc["initial"][1]},
        "point_head": list(sc["point"]),
        "force": sc["force"],
    }
    if sc["direction"] is not None:
        rec["direction"] = list(sc["direction"])
    rec.update({
        "duration": sc["duration"], "sample_rate": sc["sample_rate"],
        "gravity_preload": sc["preload"],
    })
    for k in ("t", "q", "qd", "qdd", "angular_velocity", "angular_acceleration",
              "linear_acceleration", "force_samples"):
        rec[k] = out[k]
    return rec


def main():
    check = "--check" in sys.argv[1:]
    records = []
    for sc in SCENARIOS:
        sim = Sim(sc)
        t0 = time.time()
        out = sim.run()
        dt = time.time() - t0
        cc = cross_check(sim, out)
        msg = (f"{sc['name']:18s} n={len(out['t']):5d} nfev={sim.nfev:7d} {dt:6.1f}s  "
               f"rhs-vs-closed-form {cc['rhs']:.1e}  lin-acc closed-form {cc['lin_cf']:.1e} "
               f"rne {cc['lin_rne']:.1e}  applyFT {cc['applyFT']:.1e}")
        if check:
            loose, lname = compare(out, Sim(sc).run(rtol=1e-10, atol=1e-12))
            fine, fname = compare(out, Sim(sc).run(rtol=1e-13, atol=1e-15, substeps=8))
            msg += (f"\n{'':18s} |rtol1e-10 - written|/peak {loose:.2e} ({lname});  "
                    f"|8 substeps rtol1e-13 - written|/peak {fine:.2e} ({fname})")
        print(msg, flush=True)
        records.append(scenario_record(sc, out))
    doc = {
        "engine": hm.engine_string(),
        "integrator": f"scipy {scipy.__version__} DOP853 rtol={RTOL!r} atol={ATOL!r}, restarted at every "
                      "force breakpoint and output sample time",
        "generator": "tools/oracle/gen_impacts.py",
        "scenarios": records,
    }
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        f.write(hm.dumps(doc) + "\n")
    print(f"wrote {OUT}: {len(records)} scenarios, {os.path.getsize(OUT)} bytes")


if __name__ == "__main__":
    main()
