#!/usr/bin/env python3
"""DAMAGE oracle: the oscillator of MODEL.md §7 integrated by SciPy.

Writes tests/fixtures/damage.json: DAMAGE = 2.9903·max|δ| of
δ̈ + c δ̇ + k δ = α(t) from rest, α linear between the samples (numpy.interp),
integrated by SciPy's DOP853 at rtol 1e-12 with its dense output, the maximum
taken over 4 000 001 evenly spaced instants of each record (so between samples
too). No code of the crate is used. Records:

- the UVA-CAB/DAMAGE example trace, Y axis (tests/fixtures/uva-damage/);
- the README's 5 ms CSV example of POST /v1/kinematics/metrics.

Run: python3 tools/oracle/gen_damage.py  (~10 s; deterministic).
"""
import csv
import json
import os

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
K = 23493.0
C = 5.9148e-3 * K
BETA = 2.9903


def damage(t, a):
    t = np.asarray(t, float)
    a = np.asarray(a, float)

    def f(tt, y):
        return [y[1], np.interp(tt, t, a) - C * y[1] - K * y[0]]

    dt = np.min(np.diff(t))
    s = solve_ivp(f, (t[0], t[-1]), [0.0, 0.0], method="DOP853", rtol=1e-12,
                  atol=1e-16, dense_output=True, max_step=min(dt, 2e-5))
    tt = np.linspace(t[0], t[-1], 4000001)
    return float(BETA * np.max(np.abs(s.sol(tt)[0])))


def uva():
    path = os.path.join(ROOT, "tests", "fixtures", "uva-damage", "example_data.csv")
    rows = [r for r in csv.reader(open(path)) if r and r[0].strip()]
    head = [h.strip().lower() for h in rows[0]]
    it, iy = head.index("t"), head.index("alpha_y")
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return data[:, it], data[:, iy]


def main():
    t, ay = uva()
    out = {
        "source": "tools/oracle/gen_damage.py: SciPy DOP853 rtol 1e-12, dense maximum",
        "uva_example_y": damage(t, ay),
        "readme_example": damage([0, 0.005, 0.01, 0.015, 0.02], [0, 2000, 1500, 0, -500]),
    }
    path = os.path.join(ROOT, "tests", "fixtures", "damage.json")
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
