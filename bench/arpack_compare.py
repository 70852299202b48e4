#!/usr/bin/env python3
"""The baseline: scipy's ARPACK shift-invert eigsh on the very matrices eigenquad solves.

  bench/arpack_compare.py DIR NAME [--k 60] [--runs 3] [--tol 1e-10]

reads DIR/NAME.L.mtx and DIR/NAME.M.mtx (written by eq_bench_eigs --export DIR) and prints
one JSON line with the median time of eigsh(L, k, M, sigma, which='LM', tol) and its residual.
The shift is the one eigenquad uses: sigma = -1e-8 * tr(L) / tr(M).
Needs Debian's python3-scipy (run with /usr/bin/python3).
"""
import argparse
import json
import statistics
import time

import numpy as np
import scipy
import scipy.io
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("name")
    ap.add_argument("--k", type=int, default=60)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--tol", type=float, default=1e-10)
    a = ap.parse_args()
    L = sp.csc_matrix(scipy.io.mmread(f"{a.dir}/{a.name}.L.mtx"))
    M = sp.csc_matrix(scipy.io.mmread(f"{a.dir}/{a.name}.M.mtx"))
    sigma = -1e-8 * L.diagonal().sum() / M.diagonal().sum()
    times = []
    for _ in range(a.runs):
        t0 = time.perf_counter()
        vals, vecs = eigsh(L, k=a.k, M=M, sigma=sigma, which="LM", tol=a.tol)
        times.append(time.perf_counter() - t0)
    order = np.argsort(vals)
    vals, vecs = vals[order], vecs[:, order]
    R = L @ vecs - (M @ vecs) * vals
    normL = abs(L).sum(axis=0).max()
    res = np.linalg.norm(R, axis=0) / (normL * np.linalg.norm(vecs, axis=0))
    print(json.dumps({"input": a.name, "vertices": L.shape[0], "solver": "scipy-arpack", "scipy": scipy.__version__,
                      "k": a.k, "tol": a.tol, "runs": a.runs, "solve_s": statistics.median(times),
                      "max_residual": float(res.max()), "eigenvalues_head": vals[:5].tolist()}))


if __name__ == "__main__":
    main()
