#!/usr/bin/env python3
"""Write tests/fixtures/dynamics.json: mass matrix, bias forces, kinematics,
Jacobians and FRA/FLA admittances of the head-neck chain at seeded random
states, every written value computed by MuJoCo (see README.md).

Each case is also checked against the closed forms of MODEL.md sections 3-4
(asserted to ~1e-12 relative); the closed forms are never written.
"""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import headneck_mj as hm  # noqa: E402

SEED = 20240611
N_PER_GROUP = 100
TOL = 1e-12
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT = os.path.join(ROOT, "tests", "fixtures", "dynamics.json")


def random_anatomy(rng):
    an = dict(
        head_mass=float(rng.uniform(0.005, 10.0)),
        body_mass=float(rng.uniform(0.05, 200.0)),
        neck_mass=float(rng.uniform(0.0, 3.0)),
        lower_link_length=float(rng.uniform(0.01, 0.3)),
        upper_link_length=float(rng.uniform(0.005, 0.15)),
        head_inertia=float(rng.uniform(1e-5, 0.1)),
        neck_inertia=float(rng.uniform(0.0, 0.01)),
        torso="sliding" if rng.uniform() < 0.5 else "fixed",
        gravity=float(rng.uniform(0.0, 12.0)),
    )
    # the two zero events are drawn independently, so all four neck layouts occur
    if rng.uniform() < 0.2:
        an["neck_mass"] = 0.0
    if rng.uniform() < 0.2:
        an["neck_inertia"] = 0.0
    return an


def random_state(rng, n):
    q = [float(rng.uniform(-math.pi / 2, math.pi / 2)), float(rng.uniform(-math.pi / 2, math.pi / 2))]
    if n == 3:
        q.append(float(rng.uniform(-0.5, 0.5)))
    qd = [float(v) for v in rng.uniform(-20.0, 20.0, size=n)]
    point = [float(v) for v in rng.uniform(-0.15, 0.15, size=2)]
    ang = float(rng.uniform(-math.pi, math.pi))
    u = [math.cos(ang), math.sin(ang)]
    return q, qd, point, u


def make_case(label, an, q, qd, point, u):
    ch = hm.Chain(an, point)
    n = ch.n
    q = np.array(q); qd = np.array(qd); u = np.array(u)

    # velocity bias with gravity off; gravity force = -bias at rest with gravity on
    coriolis = ch.bias(q, qd, gravity=False)
    gforce = -ch.bias(q, np.zeros(n), gravity=True)
    assert gforce.shape == (n,) and (n == 2 or gforce[2] == 0.0)

    # kinematics, M and Jacobians at q (state left by the last mj_forward)
    ch.set_state(q, qd)
    import mujoco
    mujoco.mj_forward(ch.m, ch.d)
    M = ch.mass_matrix()
    Jv, Jw_pt = ch.jac_site(ch.site_point)
    Jc, Jw = ch.jac_com()
    assert np.array_equal(Jw, Jw_pt)
    pw, cw, ow = ch.point_world(), ch.com_world(), ch.oc_world()

    Minv_JvT = np.linalg.solve(M, Jv.T)
    lam_vw = Jv @ np.linalg.solve(M, Jw)
    lam_v = Jv @ Minv_JvT
    fra = float(u @ lam_vw)
    fla = float(np.linalg.norm(lam_v @ u))
    ratio = abs(fra) / fla
    com_adm = Jc @ Minv_JvT
    com_fla = float(np.linalg.norm(com_adm @ u))

    # ---- cross-checks against MODEL.md closed forms (not written) ----------
    chk = {
        "M": hm.relerr(M, hm.cf_M(an, q)),
        "C": hm.relerr(coriolis, hm.cf_C(an, q, qd)) if np.any(coriolis) else 0.0,
        "Jv": hm.relerr(Jv, hm.cf_Jv(an, q, point)),
        "Jcom": hm.relerr(Jc, hm.cf_Jv(an, q, (0.0, 0.0))),
    }
    if an["gravity"] > 0:
        chk["G"] = hm.relerr(gforce, hm.cf_G(an, q))
    else:
        assert not np.any(gforce)
    oc, com, pt = hm.cf_positions(an, q, point)
    chk["pos"] = max(hm.relerr(ow, oc), hm.relerr(cw, com), hm.relerr(pw, pt))
    chk["Jw"] = hm.relerr(Jw, np.array([1.0, 1.0, 0.0][:n]))
    Mc = hm.cf_M(an, q)
    Jvc = hm.cf_Jv(an, q, point)
    fra_c = float(u @ (Jvc @ np.linalg.solve(Mc, np.array([1.0, 1.0, 0.0][:n]))))
    chk["fra"] = abs(fra - fra_c) / max(abs(fra_c), 1e-300) if abs(fra_c) > 1e-9 * fla else 0.0
    worst = max(chk.values())
    if worst > TOL:
        raise AssertionError(f"{label} closed-form mismatch {chk} layout={hm.layout(an)} an={an}")
    # symmetric, positive definite
    assert np.array_equal(M, M.T)
    np.linalg.cholesky(M)

    case = {
        "label": label,
        "anatomy": an,
        "q": q.tolist(), "qd": qd.tolist(),
        "point_head": [float(v) for v in point], "direction": u.tolist(),
        "mass_matrix": M.tolist(),
        "coriolis": coriolis.tolist(),
        "gravity_force": gforce.tolist(),
        "point_world": pw.tolist(), "com_world": cw.tolist(), "oc_world": ow.tolist(),
        "jv_point": Jv.tolist(), "jw": Jw.tolist(), "jv_com": Jc.tolist(),
        "lambda_vw": lam_vw.tolist(), "lambda_v": lam_v.tolist(),
        "fra": fra, "fla": fla, "ratio": ratio,
        "com_admittance": com_adm.tolist(), "com_fla": com_fla,
    }
    return case, worst


def representation_self_test():
    """The zero-neck workarounds agree with a plain neck body (see README)."""
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(20):
        an = random_anatomy(rng)
        an["neck_mass"] = max(an["neck_mass"], 0.1)
        an["neck_inertia"] = max(an["neck_inertia"], 1e-3)
        q, qd, point, _ = random_state(rng, 3 if an["torso"] == "sliding" else 2)
        plain = hm.Chain(an, point)
        assert hm.layout(an) == "plain"
        # same anatomy through the negative-armature route: body inertia J, armature Nzz - J
        xml = plain.xml.replace(
            f'armature="0.0"', f'armature="{hm._r(an["neck_inertia"] - 0.5)}"', 1).replace(
            f'diaginertia="{hm._r(an["neck_inertia"])} {hm._r(an["neck_inertia"])} {hm._r(an["neck_inertia"])}"',
            'diaginertia="0.5 0.5 0.5"', 1)
        assert xml != plain.xml
        import mujoco
        other = hm.Chain.__new__(hm.Chain)
        other.__dict__.update(plain.__dict__)
        other.m = mujoco.MjModel.from_xml_string(xml)
        other.d = mujoco.MjData(other.m)
        for ch in (plain, other):
            ch.set_state(q, qd)
            mujoco.mj_forward(ch.m, ch.d)
        worst = max(worst, hm.relerr(other.mass_matrix(), plain.mass_matrix()),
                    hm.relerr(other.from_mj(other.d.qfrc_bias), plain.from_mj(plain.d.qfrc_bias)))
    assert worst < 1e-14, worst
    return worst


def main():
    rng = np.random.default_rng(SEED)
    cases = []
    worst = {"human": 0.0, "woodpecker": 0.0, "random": 0.0}
    layouts = {}
    for label in ("human", "woodpecker", "random"):
        for _ in range(N_PER_GROUP):
            if label == "human":
                an = dict(hm.HUMAN)
            elif label == "woodpecker":
                an = dict(hm.WOODPECKER)
            else:
                an = random_anatomy(rng)
            n = 3 if an["torso"] == "sliding" else 2
            q, qd, point, u = random_state(rng, n)
            case, w = make_case(label, an, q, qd, point, u)
            worst[label] = max(worst[label], w)
            layouts[hm.layout(an)] = layouts.get(hm.layout(an), 0) + 1
            cases.append(case)
    st = representation_self_test()
    doc = {"engine": hm.engine_string(), "generator": "tools/oracle/gen_dynamics.py",
           "seed": SEED, "cases": cases}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        f.write(hm.dumps(doc) + "\n")
    print(f"wrote {OUT}: {len(cases)} cases, {os.path.getsize(OUT)} bytes")
    print("neck layouts:", layouts)
    print("worst closed-form relative mismatch per group:", worst)
    print(f"negative-armature vs plain neck body: {st:.2e}")


if __name__ == "__main__":
    main()
