#!/usr/bin/env python3
"""What a user runs instead of `bomi fit`: one Python process that reads a feature table
and fits scikit-learn's equivalent of a bomi method, then writes u = A x + b as JSON.

    python3 bench/sk_fit.py TABLE METHOD OUT.json [--threads N]

`compare_sklearn.py` times its wall clock beside `bomi fit`'s (process start, imports,
reading and writing included on both sides). The table is read with pandas' C parser
when pandas is installed, else with numpy.loadtxt; the fit is `compare_sklearn`'s own
scikit-learn pipeline for METHOD, so the two comparisons time the same fit.
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import compare_sklearn as cs  # noqa: E402


def read_table(path):
    """Features x, commands u, and each sample's DoF index, sign and repetition."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split("\t")
    try:
        import pandas as pd
        df = pd.read_csv(path, sep="\t")
        cols = {name: df[name].to_numpy() for name in header}
    except ImportError:
        raw = np.loadtxt(path, delimiter="\t", skiprows=1, dtype=str)
        cols = {name: raw[:, k] for k, name in enumerate(header)}
    dofs = [h[len("cmd."):] for h in header if h.startswith("cmd.")]
    features = [h for h in header[1:] if not h.startswith("cmd.") and h not in ("phase", "rep")]
    x = np.column_stack([np.asarray(cols[h], dtype=float) for h in features])
    u = np.column_stack([np.asarray(cols[f"cmd.{k}"], dtype=float) for k in dofs])
    phase = np.asarray(cols["phase"]).astype(str)
    dof = np.full(len(phase), -1, dtype=np.int64)
    sign = np.zeros(len(phase), dtype=np.int64)
    for j, name in enumerate(dofs):
        dof[phase == f"{name}+"] = j
        sign[phase == f"{name}+"] = 1
        dof[phase == f"{name}-"] = j
        sign[phase == f"{name}-"] = -1
    rep = np.asarray(cols["rep"]).astype(np.int64)
    return features, dofs, x, u, dof, sign, rep


def main(argv):
    if len(argv) < 3:
        raise SystemExit(__doc__)
    table, method, out = argv[:3]
    threads = int(argv[argv.index("--threads") + 1]) if "--threads" in argv else 1
    with cs.threadpool_limits(threads):
        features, dofs, x, u, dof, sign, rep = read_table(table)
        A, b, _ = cs.sk_method(method, threads)(x, u, dof, sign, rep)
    with open(out, "w") as f:
        json.dump({"method": method, "features": features, "dofs": dofs,
                   "A": np.asarray(A).tolist(), "b": np.asarray(b).tolist()}, f)


if __name__ == "__main__":
    main(sys.argv[1:])
