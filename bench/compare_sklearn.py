#!/usr/bin/env python3
"""bomi against numpy + scikit-learn, on the same data in the same run (issue 8).

Generates seeded synthetic imitation recordings, writes them as feature tables under
bench/out/, and times

  * every method's fit: scikit-learn's equivalent pipeline in this process, bomi's
    library call (the `bomi-bench` binary: median per fit, file reading excluded and
    reported apart) and bomi's CLI (`bomi fit`, wall time including process start and
    reading);
  * the evaluation grid: N datasets x every method x leave-one-repetition-out x clean and
    noisy, in scikit-learn, in bomi's library (`bomi-bench grid`, the same precomputed
    noise) and through `bomi evaluate` (bomi's own seeded noise);
  * the memory bandwidth of the machine, against which the fit at 1M x 27 is judged, and
    its peak rate of multiply-adds, which with the bandwidth gives each fit's floor: the
    least time the one pass over the samples can take on this machine (so the largest
    ratio against scikit-learn any implementation of that design could reach here);

then prints medians and ratios (scikit-learn / bomi) and checks that the R² agree to
1e-6. See bench/README.md for the design and docs/performance.md for a full run.

Usage:
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python3 bench/compare_sklearn.py [--quick]
        [--threads N] [--out DIR] [--no-build] [--json FILE]

Requires numpy 2.4.6, scikit-learn 1.9.1 and scipy; nothing else.
"""

import argparse
import hashlib
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OPENBLAS_VARS = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
SK_FIT = os.path.join(HERE, "sk_fit.py")


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="1k and 20k samples only, 3 grid datasets (a smoke test, < 1 min)")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1,
                    help="threads for both sides (default: every core)")
    ap.add_argument("--out", default=os.path.join(HERE, "out"),
                    help="folder for the tables and results (default bench/out)")
    ap.add_argument("--json", help="results file (default OUT/results[-quick].json)")
    ap.add_argument("--no-build", action="store_true",
                    help="use target/release/{bomi,bomi-bench} as they are")
    ap.add_argument("--keep-openblas-env", action="store_true",
                    help="do not drop OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE")
    ap.add_argument("--grid-datasets", type=int, help="number of grid datasets (30; 3 quick)")
    ap.add_argument("--markdown", metavar="RESULTS_JSON",
                    help="print the tables of a results file as Markdown and exit")
    return ap.parse_args()


ARGS = parse_args() if __name__ == "__main__" else None

# OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE pin an old kernel and slow numpy down: run this
# script (only this script) without them, as the environment notes advise.
if ARGS is not None and not ARGS.markdown and not ARGS.keep_openblas_env and any(v in os.environ for v in OPENBLAS_VARS):
    env = {k: v for k, v in os.environ.items() if k not in OPENBLAS_VARS}
    print("note: re-running without " + " and ".join(OPENBLAS_VARS), file=sys.stderr)
    os.execve(sys.executable, [sys.executable] + sys.argv, env)

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import sklearn  # noqa: E402
from joblib import Parallel, delayed  # noqa: E402
from sklearn.decomposition import PCA  # noqa: E402
from sklearn.exceptions import ConvergenceWarning  # noqa: E402
from sklearn.linear_model import (  # noqa: E402
    Lasso, LassoCV, LinearRegression, Ridge, RidgeCV, lasso_path)
from sklearn.metrics import r2_score  # noqa: E402
from sklearn.model_selection import GridSearchCV  # noqa: E402
from sklearn.pipeline import Pipeline  # noqa: E402
from sklearn.preprocessing import StandardScaler  # noqa: E402
from threadpoolctl import threadpool_info, threadpool_limits  # noqa: E402

DATA_VERSION = 1
R2_TOL = 1e-6
METHODS = ["synergy", "synergy-reduced", "least-squares", "ridge", "lasso", "pcr", "ranked"]
DOF_NAMES = ["x", "y", "z", "roll", "pitch", "yaw"]
AMPLITUDES = [1.0, 0.8, 1.2, 0.6, 0.9, 1.1]
TORSO_HANDS = [
    "torso.roll", "torso.pitch", "torso.yaw",
    "right_hand.x", "right_hand.y", "right_hand.z",
    "right_hand.roll", "right_hand.pitch", "right_hand.yaw",
    "left_hand.x", "left_hand.y", "left_hand.z",
    "left_hand.roll", "left_hand.pitch", "left_hand.yaw",
]
SEGMENTS = ["torso", "left_shoulder", "right_shoulder", "left_upper_arm", "right_upper_arm",
            "left_forearm", "right_forearm", "left_hand", "right_hand"]
FULL_ANGLES = [f"{s}.{a}" for s in SEGMENTS for a in ("roll", "pitch", "yaw")]
RIDGE_ALPHAS = np.logspace(-3, 3, 13)
REDUCED_K = 0.8
RANKED_THRESHOLD = 0.05
LASSO = dict(eps=1e-3, n_alphas=100, tol=1e-4, max_iter=10_000)
# The R² check of the lasso runs both sides at this duality-gap tolerance: at the default
# 1e-4 two correct solvers may stop up to ~1e-4 apart in R² (the gap bounds the
# objective, not the iterate), and on a flat CV curve that can even move the chosen alpha.
CHECK_LASSO_TOL = 1e-8
# bomi's ridge and lasso standardise each CV fold on its own training samples (a Pipeline
# inside the CV loop); RidgeCV / LassoCV on a scaled X standardise once. These re-derive
# bomi's estimator exactly with scikit-learn for the check; the natural ones are timed.
CHECK_METHODS = {"ridge": "ridge/exact", "lasso": "lasso/exact"}
NOISE_M = 0.01                 # 1 cm on positions
NOISE_RAD = np.pi / 180.0      # 1 degree on angles
X_SCALE, U_SCALE = 10**6, 10**9  # features kept to 6 decimals, commands to 9


# ----------------------------------------------------------------------------- data


def layout(n, d, reps=2):
    """Phase (DoF index, -1 for rest), sign (+1/-1, 0 for rest), rep and command of each
    of n samples: an initial rest, then per repetition, per DoF, + then -: a manoeuvre of
    T samples and a rest of Rs samples (the imitation protocol, as in the oracle)."""
    blocks = reps * d * 2
    L = n // blocks
    Rs = max(1, L // 4)
    T = L - Rs
    init = n - blocks * L
    dof = np.full(n, -1, dtype=np.int64)
    sign = np.zeros(n, dtype=np.int64)
    rep = np.zeros(n, dtype=np.int64)
    u = np.zeros((n, d))
    shape = 0.5 * (1.0 - np.cos(2.0 * np.pi * np.arange(T) / T))
    i = init
    for r in range(reps):
        for j in range(d):
            for s in (1, -1):
                dof[i:i + T] = j
                sign[i:i + T] = s
                u[i:i + T, j] = s * AMPLITUDES[j] * shape
                rep[i:i + L] = r
                i += L
    assert i == n
    return dof, sign, rep, u


def feature_names(p):
    return list(TORSO_HANDS) if p == 15 else list(FULL_ANGLES)


def make_dataset(seed, n, p, d):
    """A seeded recording: features are a sparse mixing of the commands plus offsets, a
    slow drift and sensor noise, quantised to 6 decimals so the table holds them exactly."""
    rng = np.random.default_rng(seed)
    dof, sign, rep, u = layout(n, d)
    ui = np.rint(u * U_SCALE).astype(np.int64)
    u = ui / U_SCALE
    mask = rng.random((p, d)) < 0.45
    for j in range(d):
        while mask[:, j].sum() < 2:
            mask[rng.integers(p), j] = True
    M = np.where(mask, rng.normal(0.0, 0.6, (p, d)), 0.0)
    t = np.arange(n, dtype=np.float64)
    offsets = 1.5 + rng.uniform(-1.0, 1.0, p)
    phase = rng.uniform(0.0, 2.0 * np.pi, p)
    amp = 0.02 * rng.uniform(0.5, 1.5, p)
    x = u @ M.T + offsets
    x += amp * np.sin(2.0 * np.pi * t[:, None] / (1.3 * n) + phase)
    x += rng.normal(0.0, 0.01, (n, p))
    xi = np.rint(x * X_SCALE).astype(np.int64)
    names = feature_names(p)
    stds = np.array([NOISE_M if nm.endswith((".x", ".y", ".z")) else NOISE_RAD for nm in names])
    noisy_i = np.rint((xi / X_SCALE + rng.normal(0.0, 1.0, (n, p)) * stds) * X_SCALE).astype(np.int64)
    return {
        "seed": seed, "n": n, "p": p, "d": d, "names": names, "dofs": DOF_NAMES[:d],
        "xi": xi, "x": xi / X_SCALE, "noisy_i": noisy_i, "x_noisy": noisy_i / X_SCALE,
        "ui": ui, "u": u, "dof": dof, "sign": sign, "rep": rep,
    }


def pass_multiply_adds(ds):
    """Multiply-adds the one pass over the samples cannot do without: the products of
    each sample's moving columns, p(p+1)/2 at rest and (p+1)(p+2)/2 during a manoeuvre
    (the features and the one command that moves). Sums are additions, not counted."""
    p = ds["p"]
    moving = int(np.count_nonzero(ds["dof"] >= 0))
    rest = ds["n"] - moving
    return rest * p * (p + 1) // 2 + moving * (p + 1) * (p + 2) // 2


def floor_s(row, peak, bw):
    """The fit's floor on this machine: its multiply-adds at the measured peak rate, or one
    read of X and u at the measured bandwidth, whichever is longer (perfect overlap)."""
    return max(row["pass_multiply_adds"] / (peak["all_threads_gfma_s"] * 1e9),
               row["pass_bytes"] / (bw["all_threads_gb_s"] * 1e9))


def digest(*arrays):
    h = hashlib.sha256(f"v{DATA_VERSION}".encode())
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def write_table(path, ds, x_int):
    """The feature table: time, features, cmd.<dof>, phase, rep. `x_int / 1e6` formatted
    with 6 decimals is exactly the decimal x_int * 1e-6, which parses back to the same
    double, so both sides see bit-identical data. Skipped when an identical file exists."""
    key = digest(x_int, ds["ui"], ds["dof"], ds["sign"], ds["rep"])
    stamp = path + ".sha256"
    if os.path.exists(path) and os.path.exists(stamp) and open(stamp).read().strip() == key:
        return False
    n, p, d = ds["n"], ds["p"], ds["d"]
    header = ["time"] + ds["names"] + [f"cmd.{k}" for k in ds["dofs"]] + ["phase", "rep"]
    fmt = "\t".join(["%.2f"] + ["%.6f"] * p + ["%.9f"] * d + ["%s", "%d"]) + "\n"
    phase_names = np.array([f"{k}{s}" for k in ds["dofs"] for s in "+-"] + ["rest"])
    code = np.where(ds["dof"] >= 0, 2 * ds["dof"] + (ds["sign"] < 0), 2 * d)
    phases = phase_names[code].tolist()
    reps = ds["rep"].tolist()
    tmp = path + ".part"
    with open(tmp, "w") as f:
        f.write("\t".join(header) + "\n")
        step = 50_000
        for a in range(0, n, step):
            b = min(n, a + step)
            vals = np.column_stack([np.arange(a, b) / 100.0, x_int[a:b] / X_SCALE,
                                    ds["ui"][a:b] / U_SCALE]).tolist()
            f.write("".join(fmt % (*v, phases[a + k], reps[a + k]) for k, v in enumerate(vals)))
    os.replace(tmp, path)
    with open(stamp, "w") as f:
        f.write(key + "\n")
    return True


# ------------------------------------------------------------ scikit-learn's methods


def inner_splits(dof, sign, rep):
    """bomi's CvScheme::Inner: leave-one-repetition-out with two or more repetitions,
    else leave-one-sign-out (each rest goes with the manoeuvre after it, the final rest
    with the last, negative one)."""
    n = len(dof)
    reps = np.unique(rep)
    if len(reps) >= 2:
        return [(np.flatnonzero(rep != r), np.flatnonzero(rep == r)) for r in reps]
    idx = np.where(sign != 0, np.arange(n), n)
    nxt = np.minimum.accumulate(idx[::-1])[::-1]
    nxt_sign = np.where(nxt < n, sign[np.minimum(nxt, n - 1)], -1)
    fold = (nxt_sign < 0).astype(np.int64)
    return [(np.flatnonzero(fold != f), np.flatnonzero(fold == f)) for f in (0, 1)]


def collapse(A_std, b_std, sc):
    """u = A_std x~ + b_std with x~ = (x - mean) / scale  ->  u = A x + b."""
    A = A_std / sc.scale_[None, :]
    return A, b_std - A @ sc.mean_


def sk_synergy(x, u, dof, sign, rep, k=None):
    """StandardScaler + one PCA(1) per DoF interval (+ the reduced synergy's trimming) +
    LinearRegression of all commands on all synergies."""
    sc = StandardScaler().fit(x)
    xs = sc.transform(x)
    d = u.shape[1]
    W = np.empty((d, x.shape[1]))
    for j in range(d):
        w = PCA(n_components=1).fit(xs[dof == j]).components_[0]
        if k is not None:
            a = np.abs(w)
            w = np.where(a >= k * a.max(), w, 0.0)
            w = w / np.linalg.norm(w)
        W[j] = w
    lr = LinearRegression().fit(xs @ W.T, u)
    A, b = collapse(lr.coef_ @ W, lr.intercept_, sc)
    return A, b, {}


def sk_least_squares(x, u, dof, sign, rep):
    pipe = Pipeline([("sc", StandardScaler()), ("lr", LinearRegression())]).fit(x, u)
    A, b = collapse(pipe["lr"].coef_, pipe["lr"].intercept_, pipe["sc"])
    return A, b, {}


def sk_ridge(x, u, dof, sign, rep):
    """StandardScaler + RidgeCV over logspace(-3, 3, 13) with bomi's inner folds."""
    cv = inner_splits(dof, sign, rep)
    pipe = Pipeline([("sc", StandardScaler()),
                     ("ridge", RidgeCV(alphas=RIDGE_ALPHAS, cv=cv))]).fit(x, u)
    A, b = collapse(pipe["ridge"].coef_, pipe["ridge"].intercept_, pipe["sc"])
    return A, b, {"alpha": float(pipe["ridge"].alpha_)}


def sk_ridge_exact(x, u, dof, sign, rep):
    """bomi's ridge exactly: GridSearchCV of the whole Pipeline(StandardScaler, Ridge),
    so that each fold is standardised on its own training samples."""
    cv = inner_splits(dof, sign, rep)
    gs = GridSearchCV(Pipeline([("sc", StandardScaler()), ("ridge", Ridge())]),
                      {"ridge__alpha": RIDGE_ALPHAS}, cv=cv).fit(x, u)
    pipe = gs.best_estimator_
    A, b = collapse(pipe["ridge"].coef_, pipe["ridge"].intercept_, pipe["sc"])
    return A, b, {"alpha": float(gs.best_params_["ridge__alpha"])}


def sk_lasso(x, u, dof, sign, rep, threads=1):
    """StandardScaler + one LassoCV per command (LassoCV is single-output), 100 alphas,
    bomi's inner folds, tol 1e-4, max_iter 10000, on the Gram matrix (precompute=True:
    the same results as the default and about three times faster here, since the
    default refits the chosen alpha without the Gram matrix)."""
    cv = inner_splits(dof, sign, rep)
    sc = StandardScaler().fit(x)
    xs = sc.transform(x)
    d = u.shape[1]
    coef = np.empty((d, x.shape[1]))
    icpt = np.empty(d)
    alphas = []
    for j in range(d):
        m = LassoCV(eps=LASSO["eps"], alphas=LASSO["n_alphas"], tol=LASSO["tol"],
                    max_iter=LASSO["max_iter"], cv=cv,
                    precompute=True, n_jobs=threads if threads > 1 else None).fit(xs, u[:, j])
        coef[j], icpt[j] = m.coef_, m.intercept_
        alphas.append(float(m.alpha_))
    A, b = collapse(coef, icpt, sc)
    return A, b, {"alpha": alphas}


def sk_lasso_exact(x, u, dof, sign, rep, tol=LASSO["tol"]):
    """bomi's lasso exactly: the alpha path of the whole standardised data, each fold
    standardised on its own training samples (a Pipeline inside the CV loop), warm starts
    along the path (lasso_path), the smallest mean held-out MSE, then Lasso on all."""
    cv = inner_splits(dof, sign, rep)
    n = len(x)
    sc = StandardScaler().fit(x)
    xs = sc.transform(x)
    uc = u - u.mean(axis=0)
    amax = np.abs((xs - xs.mean(axis=0)).T @ uc).max(axis=0) / n
    path = np.logspace(0, np.log10(LASSO["eps"]), LASSO["n_alphas"])
    d = u.shape[1]
    mse = np.zeros((LASSO["n_alphas"], d))
    for tr, te in cv:
        s2 = StandardScaler().fit(x[tr])
        xtr, xte = s2.transform(x[tr]), s2.transform(x[te])
        mx = xtr.mean(axis=0)
        for j in range(d):
            my = u[tr, j].mean()
            _, coefs, _ = lasso_path(xtr - mx, u[tr, j] - my, alphas=amax[j] * path,
                                     tol=tol, max_iter=LASSO["max_iter"])
            pred = (xte - mx) @ coefs + my
            mse[:, j] += ((u[te, j][:, None] - pred) ** 2).mean(axis=0) / len(cv)
    best = np.argmin(mse, axis=0)
    coef = np.empty((d, x.shape[1]))
    icpt = np.empty(d)
    for j in range(d):
        m = Lasso(alpha=amax[j] * path[best[j]], tol=tol, max_iter=LASSO["max_iter"],
                  precompute=True).fit(xs, u[:, j])
        coef[j], icpt[j] = m.coef_, m.intercept_
    A, b = collapse(coef, icpt, sc)
    return A, b, {"alpha": [float(amax[j] * path[best[j]]) for j in range(d)]}


def sk_pcr(x, u, dof, sign, rep):
    d = u.shape[1]
    pipe = Pipeline([("sc", StandardScaler()), ("pca", PCA(n_components=d)),
                     ("lr", LinearRegression())]).fit(x, u)
    A_std = pipe["lr"].coef_ @ pipe["pca"].components_
    b_std = pipe["lr"].intercept_ - A_std @ pipe["pca"].mean_
    A, b = collapse(A_std, b_std, pipe["sc"])
    return A, b, {}


def sk_ranked(x, u, dof, sign, rep):
    """The RA-L 2020 feature-ranked latent regression in numpy + scikit-learn: per DoF,
    score |mean(x~_i u_j)| var(x~_i) over its manoeuvres, keep shares >= 0.05, PCA(1) of
    the kept features there, LinearRegression of u_j on that latent over all samples."""
    sc = StandardScaler().fit(x)
    xs = sc.transform(x)
    d, p = u.shape[1], x.shape[1]
    coef = np.zeros((d, p))
    icpt = np.empty(d)
    for j in range(d):
        rows = dof == j
        xr, ur = xs[rows], u[rows, j]
        score = np.abs((xr * ur[:, None]).mean(axis=0)) * xr.var(axis=0)
        total = score.sum()
        kept = np.flatnonzero(score / total >= RANKED_THRESHOLD) if total > 0 else np.array([], int)
        if len(kept) == 0:
            kept = np.array([int(np.argmax(score))])
        w = PCA(n_components=1).fit(xr[:, kept]).components_[0]
        t = np.zeros(p)
        t[kept] = w / np.linalg.norm(w)
        lr = LinearRegression().fit((xs @ t)[:, None], u[:, j])
        coef[j] = lr.coef_[0] * t
        icpt[j] = lr.intercept_
    A, b = collapse(coef, icpt, sc)
    return A, b, {}


def sk_method(name, threads=1):
    return {
        "synergy": sk_synergy,
        "synergy-reduced": lambda *a: sk_synergy(*a, k=REDUCED_K),
        "least-squares": sk_least_squares,
        "ridge": sk_ridge,
        "lasso": lambda *a: sk_lasso(*a, threads=threads),
        "pcr": sk_pcr,
        "ranked": sk_ranked,
        "ridge/exact": sk_ridge_exact,
        "lasso/exact": lambda *a: sk_lasso_exact(*a, tol=CHECK_LASSO_TOL),
    }[name]


def r2(u, x, A, b):
    return r2_score(u, x @ A.T + b, multioutput="raw_values")


def sk_grid_one(ds, methods, threads=1):
    """One dataset of the grid: every method, leave-one-repetition-out, fitted once per
    fold on the clean training rows, scored on the held-out rows clean and noisy."""
    x, xn, u, dof, sign, rep = ds["x"], ds["x_noisy"], ds["u"], ds["dof"], ds["sign"], ds["rep"]
    out = {}
    for name in methods:
        fit = sk_method(name, threads)
        clean, noisy = [], []
        for r in np.unique(rep):
            tr, te = rep != r, rep == r
            A, b, _ = fit(x[tr], u[tr], dof[tr], sign[tr], rep[tr])
            clean.append(r2(u[te], x[te], A, b))
            noisy.append(r2(u[te], xn[te], A, b))
        out[name] = {"clean_folds": np.array(clean), "noisy_folds": np.array(noisy)}
    return out


def sk_grid(datasets, methods, threads):
    def job(ds):
        with threadpool_limits(1), warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            return sk_grid_one(ds, methods)
    slim = [{k: ds[k] for k in ("x", "x_noisy", "u", "dof", "sign", "rep")} for ds in datasets]
    if threads > 1:
        return Parallel(n_jobs=threads)(delayed(job)(ds) for ds in slim)
    return [job(ds) for ds in slim]


# --------------------------------------------------------------------------- helpers


def med(v):
    return float(statistics.median(v))


def timeit(f, repeats):
    times, result = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - t)
    return times, result


def run(cmd, env=None, capture=True):
    res = subprocess.run(cmd, env=env, capture_output=capture, text=True)
    if res.returncode != 0:
        raise SystemExit(f"command failed ({res.returncode}): {' '.join(cmd)}\n{res.stderr}")
    return res


def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def mem_total():
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def time_v(cmd, env):
    """Wall time and peak RSS (bytes) of a command, by /usr/bin/time -v where present."""
    tv = shutil.which("time") or ("/usr/bin/time" if os.path.exists("/usr/bin/time") else None)
    t = time.perf_counter()
    if tv:
        res = subprocess.run([tv, "-v"] + cmd, env=env, capture_output=True, text=True)
    else:
        res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if res.returncode != 0:
        raise SystemExit(f"command failed: {' '.join(cmd)}\n{res.stderr}")
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", res.stderr)
    return wall, (int(m.group(1)) * 1024 if m else None)


def build(no_build):
    bomi = os.path.join(ROOT, "target", "release", "bomi")
    bench = os.path.join(ROOT, "target", "release", "bomi-bench")
    if not no_build:
        for pkg in ("bomi-bench", "bomi-cli"):
            res = subprocess.run(["cargo", "build", "--release", "-q", "-p", pkg], cwd=ROOT,
                                 capture_output=True, text=True)
            if res.returncode != 0:
                exe = bench if pkg == "bomi-bench" else bomi
                if not os.path.exists(exe):
                    raise SystemExit(f"cargo build -p {pkg} failed:\n{res.stderr}")
                print(f"warning: cargo build -p {pkg} failed; using the existing {exe}",
                      file=sys.stderr)
    for exe in (bomi, bench):
        if not os.path.exists(exe):
            raise SystemExit(f"{exe} is missing: cargo build --release -p bomi-bench -p bomi-cli")
    return bomi, bench


def fmt_ms(s):
    return f"{s * 1e3:10.2f}" if s is not None else f"{'-':>10}"


def fmt_ratio(a, b):
    return f"{a / b:8.1f}x" if a and b else f"{'-':>9}"


# ------------------------------------------------------------------------------ main


def bench_json(bench, threads, *args, env=None):
    return json.loads(run([bench, "--threads", str(threads), *args], env=env).stdout)


def fit_tables(args, bench, bomi, threads, env, shapes, repeats, tables):
    """Every method on every fit table: scikit-learn, bomi's library, bomi's CLI."""
    rows = []
    for (n, p, d) in shapes:
        seed = 1000 + 10 * p + d + n
        t0 = time.perf_counter()
        ds = make_dataset(seed, n, p, d)
        path = os.path.join(tables, f"fit_n{n}_p{p}_d{d}.tsv")
        wrote = write_table(path, ds, ds["xi"])
        size = os.path.getsize(path)
        print(f"\n== n={n} p={p} d={d}: {os.path.relpath(path, ROOT)} ({size / 2**20:.1f} MiB, "
              f"{'written' if wrote else 'cached'}, {time.perf_counter() - t0:.1f} s)", flush=True)
        lib = bench_json(bench, threads, "fit", path, "--repeats", str(repeats(n, "bomi", "")),
                         env=env)
        chk = bench_json(bench, threads, "fit", path, "--methods", "lasso", "--repeats", "1",
                         "--lasso-tol", str(CHECK_LASSO_TOL), env=env)
        bomi_fits = {f["method"]: f for f in lib["fits"]}
        bomi_fits["lasso/exact"] = chk["fits"][0]
        bomi_fits["ridge/exact"] = bomi_fits["ridge"]
        x, u, dof, sign, rep = ds["x"], ds["u"], ds["dof"], ds["sign"], ds["rep"]
        out_json = os.path.join(args.out, "mapping.json")
        # The processes first: right after scikit-learn's fits, OpenBLAS's threads keep
        # spinning in this process and would take the cores from `bomi fit`.
        processes = {}
        for name in METHODS:
            walls, cli_rss, script = [], None, []
            for _ in range(repeats(n, "cli", name)):
                w, rss = time_v([bomi, "fit", path, "--method", name, "--out", out_json], env)
                walls.append(w)
                cli_rss = max(cli_rss or 0, rss or 0) or None
            for _ in range(repeats(n, "script", name)):
                w, _ = time_v([sys.executable, SK_FIT, path, name, out_json, "--threads",
                               str(threads)], env)
                script.append(w)
            processes[name] = (walls, cli_rss, script)
        for name in METHODS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                times, (A, b, info) = timeit(lambda: sk_method(name, threads)(x, u, dof, sign, rep),
                                             repeats(n, "sk", name))
            sk_r2 = r2(u, x, A, b)
            bm = bomi_fits[name]
            walls, cli_rss, script = processes[name]
            diff = float(np.max(np.abs(sk_r2 - np.array(bm["r2_per_dof"]))))
            row = {
                "n": n, "p": p, "d": d, "method": name,
                "sklearn_s": med(times), "sklearn_times_s": times,
                "bomi_lib_s": bm["median_s"], "bomi_lib_times_s": bm["times_s"],
                "bomi_cli_s": med(walls), "bomi_cli_times_s": walls,
                "bomi_cli_peak_rss_bytes": cli_rss,
                "sklearn_script_s": med(script), "sklearn_script_times_s": script,
                "bomi_read_s": lib["read_s"], "x_bytes": lib["x_bytes"],
                "bomi_peak_rss_after_read_bytes": lib["peak_rss_after_read_bytes"],
                "bomi_rss_after_read_bytes": lib["rss_after_read_bytes"],
                "bomi_fit_extra_peak_x_copies": bm["fit_extra_peak_x_copies"],
                "bomi_apply_ns_per_frame": bm["apply_ns_per_frame"],
                "sklearn_r2": float(sk_r2.mean()), "bomi_r2": bm["r2"],
                "r2_max_abs_diff": diff, "sklearn_info": info,
                "bomi_alpha": bm["params"].get("alpha"), "table_bytes": size,
                "pass_multiply_adds": pass_multiply_adds(ds), "pass_bytes": n * (p + d) * 8,
            }
            check = CHECK_METHODS.get(name)
            if check:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ConvergenceWarning)
                    t = time.perf_counter()
                    A, b, cinfo = sk_method(check, threads)(x, u, dof, sign, rep)
                    check_s = time.perf_counter() - t
                cr2 = r2(u, x, A, b)
                cb = bomi_fits[check]
                row["check"] = {
                    "sklearn": check, "sklearn_s_one_run": check_s,
                    "lasso_tol": CHECK_LASSO_TOL if name == "lasso" else None,
                    "sklearn_r2": float(cr2.mean()), "bomi_r2": cb["r2"],
                    "r2_max_abs_diff": float(np.max(np.abs(cr2 - np.array(cb["r2_per_dof"])))),
                    "sklearn_alpha": cinfo.get("alpha"), "bomi_alpha": cb["params"].get("alpha"),
                }
                row["r2_match"] = row["check"]["r2_max_abs_diff"] <= R2_TOL
            else:
                row["r2_match"] = diff <= R2_TOL
            rows.append(row)
            extra = ""
            if check:
                extra = (f"  [{check}{' tol 1e-8' if name == 'lasso' else ''}: |Δ| "
                         f"{row['check']['r2_max_abs_diff']:.1e}]")
            print(f"  {name:16s} sklearn {fmt_ms(row['sklearn_s'])} ms  bomi "
                  f"{fmt_ms(row['bomi_lib_s'])} ms {fmt_ratio(row['sklearn_s'], row['bomi_lib_s'])}"
                  f"  cli {fmt_ms(row['bomi_cli_s'])} ms  R² {row['sklearn_r2']:.6f} / "
                  f"{row['bomi_r2']:.6f} |Δ| {diff:.1e}{extra} "
                  f"{'ok' if row['r2_match'] else 'MISMATCH'}", flush=True)
    return rows


def eval_grid(args, bench, bomi, threads, env, n_grid, tables):
    """The evaluation grid on n_grid seeded 20k-sample datasets."""
    print(f"\n== evaluation grid: {n_grid} datasets x {len(METHODS)} methods x "
          f"leave-one-repetition-out x clean and noisy", flush=True)
    grid_ds, lines, clean_paths = [], [], []
    for k in range(n_grid):
        p, d = (15, 27)[k % 2], 2 + k % 5
        ds = make_dataset(50_000 + k, 20_000, p, d)
        cp = os.path.join(tables, f"grid{k:02d}_p{p}_d{d}.tsv")
        npth = os.path.join(tables, f"grid{k:02d}_p{p}_d{d}_noisy.tsv")
        write_table(cp, ds, ds["xi"])
        write_table(npth, ds, ds["noisy_i"])
        grid_ds.append(ds)
        clean_paths.append(cp)
        lines.append(f"{cp}\t{npth}")
    manifest = os.path.join(args.out, "grid_manifest.tsv")
    with open(manifest, "w") as f:
        f.write("\n".join(lines) + "\n")

    t = time.perf_counter()
    sk_cells = sk_grid(grid_ds, METHODS, threads)
    sk_s = time.perf_counter() - t
    mode = f"joblib, {threads} processes" if threads > 1 else "sequential"
    print(f"  scikit-learn grid ({mode}): {sk_s:.2f} s", flush=True)
    t = time.perf_counter()
    sk_check = sk_grid(grid_ds, list(CHECK_METHODS.values()), threads)
    sk_check_s = time.perf_counter() - t
    print(f"  (check: {', '.join(CHECK_METHODS.values())} re-derived exactly: {sk_check_s:.2f} s)")
    g = bench_json(bench, threads, "grid", manifest, "--repeats", "3", env=env)
    print(f"  bomi library, same noise (bomi-bench grid): {g['median_s']:.3f} s "
          f"(+ {g['read_s']:.2f} s reading the {2 * n_grid} tables)", flush=True)
    gchk = bench_json(bench, threads, "grid", manifest, "--repeats", "1", "--methods",
                      ",".join(CHECK_METHODS), "--lasso-tol", str(CHECK_LASSO_TOL), env=env)
    c = bench_json(bench, threads, "compare", *clean_paths, "--repeats", "3", env=env)
    print(f"  bomi library, bomi's noise (eval::compare): {c['median_s']:.3f} s", flush=True)
    ev_json = os.path.join(args.out, "evaluate.json")
    walls, ev_rss = [], None
    for _ in range(3):
        w, ev_rss = time_v([bomi, "evaluate", *clean_paths, "--cv", "reps", "--noise",
                            "1cm,1deg", "--seed", "0", "--json", ev_json], env)
        walls.append(w)
    ev_s = med(walls)
    print(f"  bomi evaluate (CLI: process, reading, bomi's noise): {ev_s:.3f} s", flush=True)
    with open(ev_json) as f:
        ev = json.load(f)

    def index(cells):
        return {(cell["dataset"], cell["method"]): cell for cell in cells}

    gc, gk, cc, ec = index(g["cells"]), index(gchk["cells"]), index(c["cells"]), index(ev["cells"])
    check = {}
    for name in METHODS:
        w = {"clean": 0.0, "noisy": 0.0, "evaluate_vs_library": 0.0, "compare_vs_library": 0.0}
        means = {"clean": [], "noisy": [], "evaluate_noisy": []}
        for k, cp in enumerate(clean_paths):
            if name in CHECK_METHODS:
                sk, bm = sk_check[k][CHECK_METHODS[name]], gk[(cp, name)]
            else:
                sk, bm = sk_cells[k][name], gc[(cp, name)]
            for kind in ("clean", "noisy"):
                w[kind] = max(w[kind], float(np.max(np.abs(
                    sk[f"{kind}_folds"] - np.array(bm[f"{kind}_folds"])))))
            lib_clean = gc[(cp, name)]["clean"]
            w["evaluate_vs_library"] = max(w["evaluate_vs_library"],
                                           abs(ec[(cp, name)]["clean"]["r2"] - lib_clean))
            w["compare_vs_library"] = max(w["compare_vs_library"],
                                          abs(cc[(cp, name)]["clean"] - lib_clean))
            natural = sk_cells[k][name]
            means["clean"].append(natural["clean_folds"].mean(axis=1).mean())
            means["noisy"].append(natural["noisy_folds"].mean(axis=1).mean())
            means["evaluate_noisy"].append(ec[(cp, name)]["noisy"]["r2"])
        check[name] = {
            "max_abs_diff": w, "match": all(v <= R2_TOL for v in w.values()),
            "sklearn_variant": CHECK_METHODS.get(name, name),
            "sklearn_clean_mean": float(np.mean(means["clean"])),
            "sklearn_noisy_mean": float(np.mean(means["noisy"])),
            "bomi_evaluate_noisy_mean": float(np.mean(means["evaluate_noisy"])),
        }
    return {
        "datasets": n_grid, "n": 20_000, "sklearn_s": sk_s, "sklearn_mode": mode,
        "sklearn_check_s": sk_check_s,
        "bomi_grid_s": g["median_s"], "bomi_grid_times_s": g["times_s"],
        "bomi_grid_read_s": g["read_s"], "bomi_compare_s": c["median_s"],
        "bomi_compare_times_s": c["times_s"],
        "bomi_evaluate_cli_s": ev_s, "bomi_evaluate_cli_times_s": walls,
        "bomi_evaluate_peak_rss_bytes": ev_rss, "check": check,
    }


def report(fit_rows, grid, bw, peak, sizes, threads):
    print("\n" + "=" * 120)
    print(f"fit: median seconds per fit; ratio = scikit-learn / bomi; {threads} thread(s) per side")
    print(f"{'n':>8} {'p':>3} {'d':>2} {'method':16s} {'sklearn ms':>10} {'bomi ms':>10} "
          f"{'ratio':>9} {'min ratio':>9} {'bomi cli ms':>11} {'ratio':>9} {'script ms':>10} "
          f"{'ratio':>9} {'R² sklearn':>11} "
          f"{'R² bomi':>11} {'|ΔR²|':>8} {'check':>8}")
    for r in fit_rows:
        chk = r.get("check", {}).get("r2_max_abs_diff", r["r2_max_abs_diff"])
        print(f"{r['n']:8d} {r['p']:3d} {r['d']:2d} {r['method']:16s} {fmt_ms(r['sklearn_s'])} "
              f"{fmt_ms(r['bomi_lib_s'])} {fmt_ratio(r['sklearn_s'], r['bomi_lib_s'])} "
              f"{fmt_ratio(min(r['sklearn_times_s']), min(r['bomi_lib_times_s']))} "
              f"{fmt_ms(r['bomi_cli_s']):>11} {fmt_ratio(r['sklearn_s'], r['bomi_cli_s'])} "
              f"{fmt_ms(r.get('sklearn_script_s'))} "
              f"{fmt_ratio(r.get('sklearn_script_s'), r['bomi_cli_s'])} "
              f"{r['sklearn_r2']:11.7f} {r['bomi_r2']:11.7f} {r['r2_max_abs_diff']:8.1e} "
              f"{chk:8.1e}{'' if r['r2_match'] else '  MISMATCH'}")
    print("min ratio: of the fastest runs (less sensitive to other work on the machine).")
    print("bomi cli: `bomi fit` wall time, ratio against the in-process fit; script: "
          "bench/sk_fit.py's wall time (start, imports, pandas read, fit, write), ratio "
          "script / `bomi fit`.")
    print("|ΔR²|: largest per-DoF difference of the R² on the training table; for ridge and lasso,")
    print("'check' compares with scikit-learn's exact re-derivation (per-fold scaling; lasso at tol 1e-8).")
    sk_s = grid["sklearn_s"]
    print(f"\ngrid ({grid['datasets']} x 20k datasets, {grid['sklearn_mode']}): scikit-learn "
          f"{sk_s:.2f} s; bomi library {grid['bomi_grid_s']:.3f} s "
          f"({sk_s / grid['bomi_grid_s']:.0f}x); eval::compare {grid['bomi_compare_s']:.3f} s "
          f"({sk_s / grid['bomi_compare_s']:.0f}x); bomi evaluate {grid['bomi_evaluate_cli_s']:.3f} s "
          f"({sk_s / grid['bomi_evaluate_cli_s']:.0f}x)")
    for name, chk in grid["check"].items():
        w = chk["max_abs_diff"]
        print(f"  {name:16s} max |ΔR²| vs {chk['sklearn_variant']:12s} clean {w['clean']:.1e} "
              f"noisy {w['noisy']:.1e}; evaluate = library {w['evaluate_vs_library']:.1e}; "
              f"mean R² clean {chk['sklearn_clean_mean']:.4f} noisy {chk['sklearn_noisy_mean']:.4f}"
              f" (bomi's noise {chk['bomi_evaluate_noisy_mean']:.4f})"
              f"{'' if chk['match'] else '  MISMATCH'}")

    at20 = [r for r in fit_rows if r["n"] == 20_000]
    print(f"\nfits at 20k against their floor ({peak['all_threads_gfma_s']:.1f} GFMA/s, "
          f"{bw['all_threads_gb_s']:.1f} GB/s): ceiling = scikit-learn / floor, the largest "
          "ratio the one-pass design could reach here")
    for r in at20:
        fl = floor_s(r, peak, bw)
        print(f"  p={r['p']:2d} d={r['d']} {r['method']:16s} floor {fl * 1e3:6.3f} ms  bomi "
              f"{r['bomi_lib_s'] / fl:4.1f}x the floor  ratio {r['sklearn_s'] / r['bomi_lib_s']:5.0f}x"
              f"  ceiling {r['sklearn_s'] / fl:5.0f}x")

    nmax = max(sizes)
    big = [r for r in fit_rows if r["n"] == nmax and r["p"] == 27 and r["d"] == 6]
    pass_s = big[0]["x_bytes"] / (bw["all_threads_gb_s"] * 1e9)
    print(f"  floor of the fit at n={nmax}, p=27, d=6: {floor_s(big[0], peak, bw) * 1e3:.2f} ms = "
          f"{floor_s(big[0], peak, bw) / pass_s:.2f} passes over X (its multiply-adds at the peak)")
    print(f"\nfit at n={nmax}, p=27, d=6 against one pass over X ({big[0]['x_bytes'] / 1e6:.0f} MB "
          f"at {bw['all_threads_gb_s']:.1f} GB/s = {pass_s * 1e3:.2f} ms); memory in copies of X:")
    for r in big:
        print(f"  {r['method']:16s} {r['bomi_lib_s'] * 1e3:9.2f} ms = {r['bomi_lib_s'] / pass_s:5.1f} "
              f"passes; fit's extra peak {r['bomi_fit_extra_peak_x_copies'] or 0:.3f}; "
              f"`bomi fit` peak RSS {(r['bomi_cli_peak_rss_bytes'] or 0) / r['x_bytes']:.2f}")
    return {
        "fit_20k_ratio_min": min(r["sklearn_s"] / r["bomi_lib_s"] for r in at20),
        "fit_20k_ratio_median": med([r["sklearn_s"] / r["bomi_lib_s"] for r in at20]),
        "fit_20k_ratio_of_minima_min": min(min(r["sklearn_times_s"]) / min(r["bomi_lib_times_s"])
                                           for r in at20),
        "fit_20k_ratio_cli_min": min(r["sklearn_s"] / r["bomi_cli_s"] for r in at20),
        "fit_20k_ratio_script_over_cli_min": min(
            (r["sklearn_script_s"] / r["bomi_cli_s"] for r in at20 if r.get("sklearn_script_s")),
            default=None),
        "grid_ratio_library": sk_s / grid["bomi_grid_s"],
        "grid_ratio_compare": sk_s / grid["bomi_compare_s"],
        "grid_ratio_evaluate_cli": sk_s / grid["bomi_evaluate_cli_s"],
        "fit_20k_at_50x": sum(r["sklearn_s"] / r["bomi_lib_s"] >= 50 for r in at20),
        "fit_20k_pairs": len(at20),
        "fit_20k_ceiling_below_50x": sum(r["sklearn_s"] / floor_s(r, peak, bw) < 50 for r in at20),
        "fit_largest_p27_passes": {r["method"]: r["bomi_lib_s"] / pass_s for r in big},
        "fit_largest_p27_floor_passes": floor_s(big[0], peak, bw) / pass_s,
        "fit_largest_p27_extra_x_copies": {r["method"]: r["bomi_fit_extra_peak_x_copies"]
                                           for r in big},
        "all_r2_match": all(r["r2_match"] for r in fit_rows)
        and all(c["match"] for c in grid["check"].values()),
    }


def load(avg):
    return "unknown" if not avg else " / ".join(f"{v:.1f}" for v in avg)


def markdown(path):
    """The tables of docs/performance.md from a results file."""
    with open(path) as f:
        r = json.load(f)
    m, bw, g, goals = r["machine"], r["bandwidth"], r["grid"], r["goals"]
    print(f"Machine: {m['cpu']}, {m['nproc']} cores, {(m['memory_bytes'] or 0) / 2**30:.1f} GiB; "
          f"numpy {m['numpy']}, scikit-learn {m['scikit_learn']}, scipy {m['scipy']}; BLAS "
          + "; ".join(f"{b['internal_api']} {b['version']} ({b['architecture']}, "
                      f"{b['num_threads']} threads)" for b in m["blas"])
          + f"; {m['threads']} thread(s) per side; run took {r.get('wall_s', 0):.0f} s; "
          f"load average (1, 5, 15 min) at the start {load(m.get('loadavg_start'))}, at the end "
          f"{load(m.get('loadavg_end'))}.\n")
    print(f"Memory bandwidth: {bw['one_thread_gb_s']:.1f} GB/s on one thread, "
          f"{bw['all_threads_gb_s']:.1f} GB/s on {bw['threads']}.")
    peak = r.get("peak")
    if peak:
        print(f"Peak multiply-adds: {peak['one_thread_gfma_s']:.1f} GFMA/s on one thread, "
              f"{peak['all_threads_gfma_s']:.1f} GFMA/s on {peak['threads']}.")
    print()
    print("| n | p | d | method | scikit-learn ms | bomi ms | ratio | ratio of minima | "
          "`bomi fit` ms | ratio | script ms | script / `bomi fit` | R² scikit-learn | R² bomi | "
          "\\|ΔR²\\| | check \\|ΔR²\\| |")
    print("|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for f in r["fits"]:
        chk = f.get("check", {}).get("r2_max_abs_diff")
        print(f"| {f['n']} | {f['p']} | {f['d']} | {f['method']} | {f['sklearn_s'] * 1e3:.2f} | "
              f"{f['bomi_lib_s'] * 1e3:.3f} | {f['sklearn_s'] / f['bomi_lib_s']:.0f}× | "
              f"{min(f['sklearn_times_s']) / min(f['bomi_lib_times_s']):.0f}× | "
              f"{f['bomi_cli_s'] * 1e3:.1f} | {f['sklearn_s'] / f['bomi_cli_s']:.1f}× | "
              + (f"{sc * 1e3:.0f} | {sc / f['bomi_cli_s']:.0f}× | "
                 if (sc := f.get("sklearn_script_s")) else "| | ")
              + f"{f['sklearn_r2']:.7f} | {f['bomi_r2']:.7f} | {f['r2_max_abs_diff']:.1e} | "
              f"{'' if chk is None else f'{chk:.1e}'} |")
    if peak:
        print("\n| n | p | d | method | floor ms | bomi / floor | ratio | ceiling |")
        print("|---:|---:|---:|---|---:|---:|---:|---:|")
        for f in r["fits"]:
            if f["n"] != 20_000:
                continue
            fl = floor_s(f, peak, bw)
            print(f"| {f['n']} | {f['p']} | {f['d']} | {f['method']} | {fl * 1e3:.3f} | "
                  f"{f['bomi_lib_s'] / fl:.1f} | {f['sklearn_s'] / f['bomi_lib_s']:.0f}× | "
                  f"{f['sklearn_s'] / fl:.0f}× |")
    print("\n| grid, " + f"{g['datasets']} datasets | seconds | scikit-learn / bomi |")
    print("|---|---:|---:|")
    print(f"| scikit-learn ({g['sklearn_mode']}) | {g['sklearn_s']:.2f} | |")
    for label, key in (("bomi library, same noise (`bomi-bench grid`)", "bomi_grid_s"),
                       ("bomi library, `eval::compare`", "bomi_compare_s"),
                       ("`bomi evaluate` (CLI, reading included)", "bomi_evaluate_cli_s")):
        print(f"| {label} | {g[key]:.3f} | {g['sklearn_s'] / g[key]:.0f}× |")
    print("\n| method | checked against | max \\|ΔR²\\| clean | noisy | evaluate − library | "
          "mean R² clean | noisy | noisy, bomi's own noise |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for name, c in g["check"].items():
        w = c["max_abs_diff"]
        print(f"| {name} | {c['sklearn_variant']} | {w['clean']:.1e} | {w['noisy']:.1e} | "
              f"{w['evaluate_vs_library']:.1e} | {c['sklearn_clean_mean']:.4f} | "
              f"{c['sklearn_noisy_mean']:.4f} | {c['bomi_evaluate_noisy_mean']:.4f} |")
    nmax = max(f["n"] for f in r["fits"])
    big = [f for f in r["fits"] if f["n"] == nmax and f["p"] == 27 and f["d"] == 6]
    pass_s = big[0]["x_bytes"] / (bw["all_threads_gb_s"] * 1e9)
    print(f"\n| n = {nmax}, p = 27 | fit ms | passes over X ({pass_s * 1e3:.1f} ms each) | "
          "extra peak during fit (× X) | `bomi fit` peak RSS (× X) |")
    print("|---|---:|---:|---:|---:|")
    for f in big:
        print(f"| {f['method']} | {f['bomi_lib_s'] * 1e3:.1f} | {f['bomi_lib_s'] / pass_s:.1f} | "
              f"{f['bomi_fit_extra_peak_x_copies'] or 0:.3f} | "
              f"{(f['bomi_cli_peak_rss_bytes'] or 0) / f['x_bytes']:.2f} |")
    print(f"\nReading the table (bomi-bench): {big[0]['bomi_read_s']:.2f} s; resident after "
          f"reading {big[0]['bomi_rss_after_read_bytes'] / big[0]['x_bytes']:.2f} × X, peak while "
          f"reading {big[0]['bomi_peak_rss_after_read_bytes'] / big[0]['x_bytes']:.2f} × X.")
    print("\ngoals: " + json.dumps(goals, indent=1))
    return 0


def main(args):
    if args.markdown:
        return markdown(args.markdown)
    threads = max(1, args.threads)
    ncpu = os.cpu_count() or 1
    if hasattr(os, "sched_setaffinity") and threads < ncpu:
        os.sched_setaffinity(0, set(sorted(os.sched_getaffinity(0))[:threads]))
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    tables = os.path.join(args.out, "tables")
    os.makedirs(tables, exist_ok=True)
    quick = args.quick
    bomi, bench = build(args.no_build)
    started = time.perf_counter()

    sizes = [1_000, 20_000] if quick else [1_000, 20_000, 200_000, 1_000_000]
    shapes = [(n, p, 6) for n in sizes for p in (15, 27)]
    if not quick:
        shapes += [(20_000, p, 2) for p in (15, 27)]
    n_grid = args.grid_datasets or (3 if quick else 30)

    def repeats(n, side, method):
        if side == "bomi":
            return 11 if quick else (21 if n <= 20_000 else (7 if n <= 200_000 else 5))
        if side == "cli":
            return 2 if quick else (5 if n <= 20_000 else 3)
        if side == "script":
            return 1 if quick or n > 20_000 else 3
        if quick:
            return 1 if method == "lasso" and n > 1_000 else 3
        return 5 if n <= 20_000 else (3 if n <= 200_000 else 2)

    with threadpool_limits(threads):
        blas = [{k: i.get(k) for k in ("internal_api", "version", "architecture",
                                        "num_threads", "threading_layer")}
                for i in threadpool_info()]
        machine = {
            "cpu": cpu_model(), "nproc": ncpu, "memory_bytes": mem_total(),
            "python": platform.python_version(), "numpy": np.__version__,
            "scikit_learn": sklearn.__version__, "scipy": scipy.__version__,
            "blas": blas, "threads": threads,
            "openblas_env": {v: os.environ.get(v) for v in OPENBLAS_VARS},
            "loadavg_start": os.getloadavg() if hasattr(os, "getloadavg") else None,
        }
        print(f"machine: {machine['cpu']}, {ncpu} cores, "
              f"{(machine['memory_bytes'] or 0) / 2**30:.1f} GiB; threads per side: {threads}")
        print("BLAS: " + "; ".join(f"{b['internal_api']} {b['version']} {b['architecture']} "
                                   f"({b['num_threads']} threads)" for b in blas))
        bw = bench_json(bench, threads, "bandwidth", "--mib", "256" if quick else "1024")
        print(f"memory bandwidth (sum over {bw['bytes'] / 2**20:.0f} MiB, best of 5): "
              f"{bw['one_thread_gb_s']:.1f} GB/s on 1 thread, "
              f"{bw['all_threads_gb_s']:.1f} GB/s on {bw['threads']}")
        peak = bench_json(bench, threads, "fma")
        print(f"peak multiply-adds (registers only, best of 5): {peak['one_thread_gfma_s']:.1f} "
              f"GFMA/s on 1 thread, {peak['all_threads_gfma_s']:.1f} on {peak['threads']}")
        fit_rows = fit_tables(args, bench, bomi, threads, env, shapes, repeats, tables)
        grid = eval_grid(args, bench, bomi, threads, env, n_grid, tables)
        # Other work on a shared machine lowers the bandwidth too: measure it again at the
        # end and keep the best of the two (the machine's, not the moment's).
        bw_end = bench_json(bench, threads, "bandwidth", "--mib", "256" if quick else "1024")
        bw = {"start": bw, "end": bw_end,
              **{k: max(bw[k], bw_end[k]) for k in ("one_thread_gb_s", "all_threads_gb_s")},
              "bytes": bw["bytes"], "threads": bw["threads"]}
        print(f"memory bandwidth at the end: {bw_end['one_thread_gb_s']:.1f} GB/s on 1 thread, "
              f"{bw_end['all_threads_gb_s']:.1f} GB/s on {bw_end['threads']}; best of both: "
              f"{bw['one_thread_gb_s']:.1f} / {bw['all_threads_gb_s']:.1f} GB/s")
        peak_end = bench_json(bench, threads, "fma")
        peak = {"start": peak, "end": peak_end, "threads": peak["threads"],
                **{k: max(peak[k], peak_end[k]) for k in ("one_thread_gfma_s",
                                                          "all_threads_gfma_s")}}

    machine["loadavg_end"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"load average (1, 5, 15 min) at the start {machine['loadavg_start']}, "
          f"at the end {machine['loadavg_end']}: other work on the machine slows both sides")
    goals = report(fit_rows, grid, bw, peak, sizes, threads)
    print(f"\ngoals: fit at 20k >= 50x: min {goals['fit_20k_ratio_min']:.0f}x, median "
          f"{goals['fit_20k_ratio_median']:.0f}x (library; CLI min {goals['fit_20k_ratio_cli_min']:.1f}x);"
          f" {goals['fit_20k_at_50x']} of {goals['fit_20k_pairs']} pairs at 50x or more, "
          f"{goals['fit_20k_ceiling_below_50x']} whose floor rules 50x out;"
          f" grid >= 20x: {goals['grid_ratio_library']:.0f}x (library), "
          f"{goals['grid_ratio_evaluate_cli']:.0f}x (bomi evaluate); R² all match: "
          f"{goals['all_r2_match']}")
    result = {"machine": machine, "bandwidth": bw, "peak": peak, "quick": quick, "fits": fit_rows,
              "grid": grid, "goals": goals, "wall_s": time.perf_counter() - started,
              "command": " ".join([os.path.basename(sys.executable)] + sys.argv)}
    out = args.json or os.path.join(args.out, "results-quick.json" if quick else "results.json")
    with open(out, "w") as f:
        json.dump(result, f, indent=1,
                  default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    print(f"results written to {os.path.relpath(out, ROOT)} ({result['wall_s']:.0f} s)")
    return 0 if goals["all_r2_match"] else 1


if __name__ == "__main__":
    sys.exit(main(ARGS))
