#!/usr/bin/env python3
"""scipy RBFInterpolator(kernel='linear', degree=1) on the same points as `cargo bench -p refshare-rbf`.

Usage: scipy_bench.py DIR — DIR holds centres.f64, values.f64, queries.f64 (raw little-endian f64,
row-major) and meta.json {"dim", "n", "queries"}. Prints one JSON line:
{"fit_s", "eval_s", "pairs_per_s", "max_abs_diff_vs_rust"} (the last if rust.f32 is present).
"""
import json
import os
import sys
import time

import numpy as np
from scipy.interpolate import RBFInterpolator


def main() -> None:
    d = sys.argv[1]
    meta = json.load(open(os.path.join(d, "meta.json")))
    dim, n, m = meta["dim"], meta["n"], meta["queries"]
    centres = np.fromfile(os.path.join(d, "centres.f64"), dtype="<f8").reshape(n, dim)
    values = np.fromfile(os.path.join(d, "values.f64"), dtype="<f8").reshape(n)
    queries = np.fromfile(os.path.join(d, "queries.f64"), dtype="<f8").reshape(m, dim)
    t0 = time.perf_counter()
    f = RBFInterpolator(centres, values, kernel="linear", degree=1)
    fit_s = time.perf_counter() - t0
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        out = f(queries)
        times.append(time.perf_counter() - t0)
    eval_s = sorted(times)[1]
    result = {"fit_s": fit_s, "eval_s": eval_s, "pairs_per_s": n * m / eval_s}
    rust = os.path.join(d, "rust.f32")
    if os.path.exists(rust):
        r = np.fromfile(rust, dtype="<f4").astype(np.float64)
        result["max_abs_diff_vs_rust"] = float(np.max(np.abs(r - out)))
        result["max_abs_value"] = float(np.max(np.abs(out)))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
