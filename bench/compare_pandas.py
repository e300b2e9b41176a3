#!/usr/bin/env python3
"""bomi's Motive CSV and feature-table readers against pandas.read_csv, side by side.

Generates (once; rewritten only when the parameters change) a Motive CSV export of
format 1.23 -- 10 minutes at 240 Hz, 20 rigid bodies with quaternion rotations,
positions and mean marker errors, the header rows Motive writes, and a few dropouts
(empty cells) -- and two feature tables of 20k samples x 27 features (values with 6
decimals, as the scikit-learn benchmark writes them, and at full precision, as bomi
writes them). Then times, in one run, `bomi-bench read motive|table FILE` (bomi's
reader: file read, parse, poses or dataset built) and `pandas.read_csv` on the same
files, several repetitions each, and prints the medians and the ratio
pandas / bomi (above 1: bomi is faster). Exits 1 if bomi reads the Motive CSV slower
than pandas (issue 4's goal; the tables are for reference).

    cargo build --release -p bomi-bench      # the script also does this
    python3 bench/compare_pandas.py [--repeats 5] [--one-core] [--out bench/out] [--no-build]

pandas reads the Motive data with `skiprows=7, header=None` (the seven header lines
skipped, every column parsed as float by its C engine, on one thread) -- its fastest
configuration, and less work than bomi's, which also checks every cell, builds the poses
and converts the axes. bomi parses large files on every core; `--one-core` also times it
pinned to one core (taskset), for a thread-for-thread comparison.
"""

import argparse
import io
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
RATE_HZ = 240
MINUTES = 10
BODIES = 20


def write_if_changed(path, params, write):
    """Calls write(path) unless a file made with the same params is there."""
    stamp = path.with_suffix(path.suffix + ".params")
    key = json.dumps(params, sort_keys=True)
    if path.exists() and stamp.exists() and stamp.read_text() == key:
        return
    write(path)
    stamp.write_text(key)


def motive_csv(path, seed=0):
    """A Motive 1.23 export: 20 rigid bodies, quaternion rotation, metres."""
    rng = np.random.default_rng(seed)
    n = RATE_HZ * 60 * MINUTES
    frames = f"{n}"
    meta = [
        ("Format Version", "1.23"), ("Take Name", "bench"), ("Take Notes", ""),
        ("Capture Frame Rate", f"{RATE_HZ:.6f}"), ("Export Frame Rate", f"{RATE_HZ:.6f}"),
        ("Capture Start Time", "2024-05-06 10.11.12.131 AM"), ("Capture Start Frame", "0"),
        ("Total Frames in Take", frames), ("Total Exported Frames", frames),
        ("Rotation Type", "Quaternion"), ("Length Units", "Meters"),
        ("Coordinate Space", "Global"),
    ]
    cols_per_body = ["Rotation"] * 4 + ["Position"] * 3 + ["Mean Marker Error"]
    axes_per_body = ["X", "Y", "Z", "W", "X", "Y", "Z", ""]
    names = [f"Rigid Body {b + 1}" for b in range(BODIES)]
    ids = [f"{b + 1}" for b in range(BODIES)]
    header = [
        ",".join(f"{k},{v}" for k, v in meta),
        "",
        ",Type," + ",".join(",".join(["Rigid Body"] * 8) for _ in names),
        ",Name," + ",".join(",".join([nm] * 8) for nm in names),
        ",ID," + ",".join(",".join([i] * 8) for i in ids),
        ",," + ",".join(",".join(cols_per_body) for _ in names),
        "Frame,Time (Seconds)," + ",".join(",".join(axes_per_body) for _ in names),
    ]
    t = np.arange(n) / RATE_HZ
    blocks = [np.arange(n, dtype=np.float64)[:, None], t[:, None]]
    for _ in range(BODIES):
        q = rng.normal(size=4) + np.cumsum(rng.normal(scale=0.01, size=(n, 4)), axis=0)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        p = rng.uniform(-2, 2, size=3) + np.cumsum(rng.normal(scale=0.001, size=(n, 3)), axis=0)
        err = rng.uniform(0.0001, 0.002, size=(n, 1))
        blocks += [q, p, err]
    data = np.hstack(blocks)
    dropouts = set(rng.choice(n, size=n // 1000, replace=False).tolist())
    fmt = ["%d", "%.6f"] + ["%.6f"] * (8 * BODIES)
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(header) + "\n")
        step = 20_000
        for s in range(0, n, step):
            buf = io.StringIO()
            np.savetxt(buf, data[s:s + step], fmt=fmt, delimiter=",")
            lines = buf.getvalue().split("\n")
            for k in range(len(lines)):
                if s + k in dropouts:
                    cells = lines[k].split(",")
                    b = (s + k) % BODIES
                    cells[2 + 8 * b:2 + 8 * b + 8] = [""] * 8
                    lines[k] = ",".join(cells)
            f.write("\n".join(lines))


def feature_table(path, decimals, seed=1):
    """A 20k x 27 feature table with 4 DoFs in the protocol layout bomi reads."""
    rng = np.random.default_rng(seed)
    n, p, dofs = 20_000, 27, ["forward", "lateral", "vertical", "yaw_rate"]
    segments = ["torso", "left_upper_arm", "left_forearm", "left_hand", "right_upper_arm",
                "right_forearm", "right_hand", "head", "pelvis"]
    features = [f"{s}.{a}" for s in segments for a in ("roll", "pitch", "yaw")][:p]
    x = np.cumsum(rng.normal(scale=0.01, size=(n, p)), axis=0)
    u = np.zeros((n, len(dofs)))
    phases, reps = [], []
    seg = n // (2 * len(dofs) * 2 + 1)
    for i in range(n):
        k = i // seg
        if k % 2 == 0 or k // 2 >= 2 * len(dofs) * 2:
            phases.append("rest")
            reps.append(0)
            continue
        m = (k // 2) % (2 * len(dofs))
        d, sign = m // 2, (1 if m % 2 == 0 else -1)
        u[i, d] = sign * np.sin(np.pi * (i % seg) / seg)
        phases.append(f"{dofs[d]}{'+' if sign > 0 else '-'}")
        reps.append((k // 2) // (2 * len(dofs)))
    fmt = (lambda v: f"{v:.{decimals}f}") if decimals else (lambda v: repr(float(v)))
    with open(path, "w") as f:
        f.write("\t".join(["time"] + features + [f"cmd.{d}" for d in dofs] + ["phase", "rep"]) + "\n")
        for i in range(n):
            row = [repr(i / 100)] + [fmt(v) for v in x[i]] + [fmt(v) for v in u[i]]
            f.write("\t".join(row + [phases[i], str(reps[i])]) + "\n")


def time_pandas(read, repeats):
    read()  # warm-up: page cache, imports
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        read()
        times.append(time.perf_counter() - t)
    return times


def time_bomi(binary, kind, path, repeats, one_core):
    cmd = [str(binary), "read", kind, str(path), "--repeats", str(repeats)]
    if one_core:
        cmd = ["taskset", "-c", "0"] + cmd
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "out")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--binary", type=Path, help="bomi-bench to run (default: target/release/)")
    ap.add_argument("--one-core", action="store_true",
                    help="also time bomi pinned to one core")
    ap.add_argument("--json", type=Path, help="write the results here too")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    if not (a.no_build or a.binary):
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "bomi-bench"], cwd=ROOT,
                       check=True)
    binary = a.binary or ROOT / "target" / "release" / "bomi-bench"

    motive = a.out / "motive_10min_240hz_20bodies.csv"
    write_if_changed(motive, {"rate": RATE_HZ, "minutes": MINUTES, "bodies": BODIES, "v": 1},
                     motive_csv)
    tables = {}
    for name, decimals in [("6 decimals", 6), ("full precision", 0)]:
        path = a.out / f"table_20k_27_{decimals or 'full'}.tsv"
        write_if_changed(path, {"n": 20000, "p": 27, "decimals": decimals, "v": 2},
                         lambda p, d=decimals: feature_table(p, d))
        tables[name] = path

    results = {"pandas": pd.__version__, "numpy": np.__version__, "cores": os.cpu_count(),
               "repeats": a.repeats, "files": []}

    def report(label, path, kind, pandas_read):
        size = path.stat().st_size
        pandas_t = time_pandas(pandas_read, a.repeats)
        runs = [("bomi", False)] + ([("bomi, one core", True)] if a.one_core else [])
        row = {"file": label, "path": str(path), "bytes": size,
               "pandas_median_s": statistics.median(pandas_t), "pandas_times_s": pandas_t}
        print(f"\n{label}: {path.name} ({size / 1e6:.1f} MB)")
        print(f"  pandas.read_csv   median {row['pandas_median_s'] * 1e3:9.1f} ms")
        for name, one in runs:
            b = time_bomi(binary, kind, path, a.repeats, one)
            key = name.replace(", ", "_").replace(" ", "_")
            row[f"{key}_median_s"] = b["median_s"]
            row[f"{key}_times_s"] = b["times_s"]
            ratio = row["pandas_median_s"] / b["median_s"]
            row[f"{key}_ratio"] = ratio
            print(f"  {name:<17} median {b['median_s'] * 1e3:9.1f} ms   "
                  f"pandas / bomi = {ratio:.2f}  ({b['rows']} rows)")
        results["files"].append(row)

    report("Motive CSV, 10 min at 240 Hz, 20 rigid bodies", motive, "motive",
           lambda: pd.read_csv(motive, skiprows=7, header=None))
    for name, path in tables.items():
        report(f"feature table 20k x 27, {name}", path, "table",
               lambda p=path: pd.read_csv(p, sep="\t"))
    if a.json:
        a.json.write_text(json.dumps(results, indent=2))
    # The goal (issue 4) is the Motive reader's; the tables are reported for reference.
    motive_ratio = results["files"][0]["bomi_ratio"]
    if motive_ratio < 1.0:
        print(f"\nbomi reads the Motive CSV slower than pandas (ratio {motive_ratio:.2f})")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
