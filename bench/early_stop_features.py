#!/usr/bin/env python3
"""Would the early stop's forecast be sharper if it also knew the run's material parameters?

The campaign forecasts ln|dV_inf| from a prefix's shape alone (docs/campaign.md "Early stop":
x = (1, ln|dV(t)|, ln|dV(t)/dV(3t/4)|, ln|dV(t)/dV(t/2)|, ln|dV(t)/dV(t/4)|)) and stops a run when the
band of leave-one-out residuals around that forecast misses the window. A narrower band stops more
misses sooner. This script refits the same least squares (same faint ridge, same exact leave-one-out
residuals e_i / (1 - h_ii)) over every finished run of each campaign database given, with and without
the run's parameters as extra features (log10 of the six strengths, moduli and tensile limits, and
the porosity; or the porosity alone), and prints the band [min, max] of the residuals and its width
per prefix length. It reads the databases only.

    /usr/bin/python3 bench/early_stop_features.py bench-out/recovery/*/demo.sqlite
"""
import math
import sqlite3
import sys

import numpy as np

AXES = ['G_d0_Pa', 'G_s0_Pa', 'Y_d0_Pa', 'Y_s0_Pa', 'neg_P_min_Pa', 'neg_Pd_min_Pa', 'porosity']
PREFIX_ROWS = (10, 15, 20, 25, 30, 40)


def prefix_shape(t, y, rows):
    """The campaign's prefix_shape (campaign/src/scan/monitor.cpp), or None where it has none."""
    t, y = np.asarray(t[:rows]), np.asarray(y[:rows])
    now = y[-1]
    if now == 0:
        return None
    features = [1.0, math.log(abs(now))]
    for fraction in (0.75, 0.5, 0.25):
        earlier = np.interp(fraction * t[-1], t, y)
        if not earlier * now > 0:
            return None
        features.append(math.log(now / earlier))
    return features


def run_history(con, run_id):
    """A run's history as (times [s], dV [m/s]) lists, in time order."""
    rows = con.execute('SELECT time_s, delta_v_m_s FROM history WHERE run_id = ? ORDER BY time_s', (run_id,)).fetchall()
    return [r[0] for r in rows], [r[1] for r in rows]


def teaching_shape(t, y, rows, final):
    """The shape of a run's `rows`-row prefix as a teaching case for its final dV_inf `final`: None where
    the history is not longer than the prefix, the prefix has no shape, or it has the other sign."""
    if len(t) <= rows:
        return None
    shape = prefix_shape(t, y, rows)
    return None if shape is None or final * y[rows - 1] <= 0 else shape


def loo_residuals(x, y):
    """Leave-one-out residuals e_i / (1 - h_ii) of the ridge-faint least squares, or None (a run its own model)."""
    normal = x.T @ x
    normal += np.eye(x.shape[1]) * 1e-8 * np.trace(normal) / x.shape[1]
    inverse = np.linalg.inv(normal)
    weights = inverse @ x.T @ y
    leverage = np.einsum('ij,jk,ik->i', x, inverse, x)
    if np.any(1 - leverage < 1e-6):
        return None
    return (y - x @ weights) / (1 - leverage)


def loo_band(x, y):
    """min and max leave-one-out residual of the ridge-faint least squares, or None (a run its own model)."""
    residual = loo_residuals(x, y)
    return None if residual is None else (residual.min(), residual.max())


def main(paths):
    ratios = {'shape + 7 parameters': [], 'shape + porosity': []}  # band width over the shape-only one
    for path in paths:
        con = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        columns = ', '.join(f'r."{a}"' for a in AXES)
        runs = con.execute(
            f"SELECT r.id, {columns}, m.delta_v_inf_m_s FROM runs r JOIN metrics m ON m.run_id = r.id "
            "JOIN fits f ON f.run_id = r.id AND f.quantity = 'delta_v' "
            "WHERE r.state = 'finished' AND f.trustworthy = 1 AND r.rerun_of IS NULL").fetchall()
        histories = [(run[1:-1], run[-1], *run_history(con, run[0])) for run in runs]
        print(f'{path}: {len(histories)} finished runs with a trustworthy dV_inf')
        for rows in PREFIX_ROWS:
            shapes, params, target = [], [], []
            for p, final, t, y in histories:
                s = teaching_shape(t, y, rows, final)
                if s is None:
                    continue
                shapes.append(s)
                params.append([math.log10(abs(v)) for v in p[:6]] + [p[6]])
                target.append(math.log(abs(final)))
            if len(target) < 20:
                continue
            x, z, y = np.array(shapes), np.array(params), np.array(target)
            bands = {'shape': loo_band(x, y), 'shape + 7 parameters': loo_band(np.hstack([x, z]), y),
                     'shape + porosity': loo_band(np.hstack([x, z[:, 6:7]]), y)}
            line = []
            for name, band in bands.items():
                line.append(f'{name} [{band[0]:+.3f}, {band[1]:+.3f}] width {band[1] - band[0]:.3f}' if band
                            else f'{name}: none')
                if band and bands['shape'] and name in ratios:  # compared only where both bands exist
                    ratios[name].append((band[1] - band[0]) / (bands['shape'][1] - bands['shape'][0]))
            print(f'  {rows:3d} rows, {len(y):3d} runs: ' + ' | '.join(line))
    for name, ratio in ratios.items():
        if ratio:
            ratio = np.array(ratio)
            print(f'{name}: band width / shape-only band width: median {np.median(ratio):.2f}, '
                  f'narrower in {int((ratio < 1).sum())} of {len(ratio)} (database, prefix) cases')


if __name__ == '__main__':
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
