#!/usr/bin/env python3
"""NPY oracle: arrays saved by NumPy's own writer (numpy.save).

Writes tests/fixtures/npy/*.npy; tests/render.rs encodes the same arrays
with the crate's writer and requires the same bytes, so the service's .npy
files are what NumPy itself would write (and so load in it), checked in CI
without Python. No code of the crate is used.

Run: python3 tools/oracle/gen_npy.py  (deterministic; numpy from
requirements.txt).
"""
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "..", "tests", "fixtures", "npy")

CASES = {
    # Non-finite values and a subnormal-adjacent one, 2-D.
    "a2.npy": np.array([[1.0, -2.5, 3.25], [1e-300, np.nan, np.inf]]),
    "a1.npy": np.array([0.0, 1.0, 2.0, 3.0]),
    "a3.npy": np.array([9.0, 8.0, 7.0, 6.0]).reshape(2, 1, 2),
    "a0.npy": np.array(-0.0),
    "empty.npy": np.zeros((0,)),
    # A grid-sized header: a sweep's [c7 steps, oc steps] and plane contact.
    "grid.npy": np.arange(1000 * 3, dtype="<f8").reshape(1000, 3) / 7.0,
    "contact.npy": (np.arange(2 * 3 * 2, dtype="<f8").reshape(2, 3, 2) - 5.5) * 1e-3,
}


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, a in CASES.items():
        assert a.dtype == np.dtype("<f8"), name
        np.save(os.path.join(OUT, name), a, allow_pickle=False)
    print(f"numpy {np.__version__}: wrote {len(CASES)} files to {os.path.normpath(OUT)}")


if __name__ == "__main__":
    main()
