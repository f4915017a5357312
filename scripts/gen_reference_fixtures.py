#!/usr/bin/python3
"""Reference fixtures for the campaign numerics (sampling/, surrogate/, extrapolate/).

Writes, with fixed seeds:
  tests/fixtures/tree_reference.json   scikit-learn DecisionTreeRegressor predictions and
                                       feature importances for several depth / leaf settings,
                                       plus a RandomForestRegressor's held-out error
  tests/fixtures/curve_fit_reference.json  scipy.optimize.curve_fit fits of the ΔV(t) / β(t)
                                       model (with and without the Gaussian term), noiseless
                                       and noisy

Regenerate (Debian's python3-sklearn and python3-scipy import only under /usr/bin/python3):
    /usr/bin/python3 scripts/gen_reference_fixtures.py
then rebuild and run:  ctest --test-dir build -R "surrogate|extrapolate"

Inputs are rounded to float32 because scikit-learn trains trees on float32 copies of X;
with float32-exact inputs both implementations see identical values and thresholds.
"""
import json
import os
import sys

import numpy as np
import scipy
import sklearn
from scipy.optimize import curve_fit
from sklearn.ensemble import RandomForestRegressor
from sklearn.tree import DecisionTreeRegressor

TIE_PROBE_SEEDS = 16
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests", "fixtures")


def f32(a):
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def truth_function(x):
    """Smooth 5-D response with an interaction, so the tree has real structure to find."""
    return np.sin(2 * np.pi * x[:, 0]) + 2.0 * x[:, 1] ** 2 + x[:, 2] * x[:, 3] + 0.1 * x[:, 4]


def tree_fixture():
    rng = np.random.default_rng(20220601)
    n_train, n_test, dim = 240, 300, 5
    x_train = f32(rng.random((n_train, dim)))
    y_train = truth_function(x_train) + 0.1 * rng.standard_normal(n_train)
    x_test = f32(rng.random((n_test, dim)))
    configs = []
    for max_depth, min_leaf, min_split in [(3, 1, 2), (8, 5, 10), (None, 1, 2), (34, 3, 2), (12, 2, 7)]:
        make = lambda seed: DecisionTreeRegressor(max_depth=max_depth, min_samples_leaf=min_leaf,
                                                  min_samples_split=min_split, random_state=seed)
        tree = make(0).fit(x_train, y_train)
        # scikit-learn breaks exact ties between features by a random feature order, so
        # points whose prediction changes with random_state sit behind a tied split; only
        # the tie-free points (and tie-free importances) are a fair reference.
        variants = [make(seed).fit(x_train, y_train) for seed in range(TIE_PROBE_SEEDS)]
        test_variants = np.array([v.predict(x_test) for v in variants])
        # (1e-12, not ==: the order samples are summed in, hence the last bits, also varies)
        tie_free = np.all(np.abs(test_variants - test_variants[0]) < 1e-12, axis=0)
        importance_variants = np.array([v.feature_importances_ for v in variants])
        importances_tie_free = bool(np.all(np.abs(importance_variants - importance_variants[0]) < 1e-9))
        configs.append({
            "test_tie_free": tie_free.astype(int).tolist(),
            "importances_tie_free": importances_tie_free,
            "max_depth": 0 if max_depth is None else max_depth,
            "min_samples_leaf": min_leaf,
            "min_samples_split": min_split,
            "node_count": int(tree.tree_.node_count),
            "depth": int(tree.get_depth()),
            "train_predictions": tree.predict(x_train).tolist(),
            "test_predictions": tree.predict(x_test).tolist(),
            "feature_importances": tree.feature_importances_.tolist(),
        })
    truth_test = truth_function(x_test)
    forest = RandomForestRegressor(n_estimators=100, max_features=0.6, random_state=0).fit(x_train, y_train)
    deep_tree = DecisionTreeRegressor(random_state=0).fit(x_train, y_train)
    rmse = lambda p: float(np.sqrt(np.mean((p - truth_test) ** 2)))
    return {
        "generator": "scripts/gen_reference_fixtures.py",
        "sklearn_version": sklearn.__version__,
        "x_train": x_train.tolist(), "y_train": y_train.tolist(),
        "x_test": x_test.tolist(), "truth_test": truth_test.tolist(),
        "trees": configs,
        "forest": {"n_estimators": 100, "max_features": 0.6,
                   "rmse_vs_truth": rmse(forest.predict(x_test)),
                   "deep_tree_rmse_vs_truth": rmse(deep_tree.predict(x_test))},
    }


def rise(t, c1, c2, c3):
    return c1 * (1.0 - np.exp(-c2 * (t + c3)))


def rise_bump(t, c1, c2, c3, c4, c5, c6):
    return rise(t, c1, c2, c3) + c4 * np.exp(-(t - c5) ** 2 / (2.0 * c6))


def curve_fixture():
    rng = np.random.default_rng(7224)
    cases = []
    specs = [
        # name, model, truth, t range, points, noise sigma
        ("dv_noiseless_exponential", "exponential", [-0.01972, 3.0, 0.05], (0.02, 2.0), 80, 0.0),
        ("dv_noiseless_bump", "exponential_gaussian", [-0.01972, 2.0, 0.02, -0.006, 0.35, 0.01], (0.01, 3.0), 120, 0.0),
        ("dv_noisy_exponential", "exponential", [-0.0200, 2.5, 0.03], (0.02, 2.5), 120, 2e-4),
        ("dv_noisy_bump", "exponential_gaussian", [-0.0190, 1.6, 0.02, -0.008, 0.40, 0.015], (0.01, 3.5), 150, 2e-4),
        ("beta_noisy_exponential", "exponential", [3.2, 2.2, 0.01], (0.01, 2.0), 100, 0.03),
        ("dv_short_noisy", "exponential", [-0.0197, 1.5, 0.0], (0.02, 1.2), 40, 3e-4),
    ]
    for name, model, truth, (t0, t1), n, sigma in specs:
        t = np.linspace(t0, t1, n)
        fn = rise if model == "exponential" else rise_bump
        y = fn(t, *truth) + sigma * rng.standard_normal(n)
        # curve_fit starts near the truth: the reference is the least-squares optimum itself.
        p0 = np.array(truth) * (1.0 + 0.05 * np.arange(1, len(truth) + 1) / len(truth))
        popt, pcov = curve_fit(fn, t, y, p0=p0, method="lm", maxfev=20000, xtol=1e-14, ftol=1e-14)
        cases.append({
            "name": name, "model": model, "truth": truth, "noise_sigma": sigma,
            "t": t.tolist(), "y": y.tolist(),
            "scipy_popt": popt.tolist(), "scipy_stderr": np.sqrt(np.diag(pcov)).tolist(),
            "scipy_rss": float(np.sum((fn(t, *popt) - y) ** 2)),
        })
    return {"generator": "scripts/gen_reference_fixtures.py", "scipy_version": scipy.__version__, "cases": cases}


def write(name, payload):
    path = os.path.join(OUT, name)
    with open(path, "w") as handle:
        json.dump(payload, handle, separators=(",", ":"))
        handle.write("\n")
    print(f"wrote {path} ({os.path.getsize(path)} bytes)")


def main():
    os.makedirs(OUT, exist_ok=True)
    write("tree_reference.json", tree_fixture())
    write("curve_fit_reference.json", curve_fixture())
    return 0


if __name__ == "__main__":
    sys.exit(main())
