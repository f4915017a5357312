#!/usr/bin/env python3
"""Would a band learned from similar runs let the early stop judge sooner? (docs/campaign.md "Early stop")

The campaign's forecast of ln|dV_inf| from a prefix has one band for every judged run: the smallest and
largest leave-one-out residual over all teaching runs (bench/early_stop_limit.py). If the residuals
depended on the prefix's shape (runs still growing fast scatter more than runs that flatten), a band
from the k teaching runs nearest in growth, ln|dV(t)/dV(t/2)|, would be narrower for some runs. This
script measures, per campaign database and prefix length, the global band's width, the local bands'
median width, and how often a run's own leave-one-out residual falls inside its local band (the
coverage a verdict relies on: a run outside its band could be a success stopped). It reads the
databases only.

    /usr/bin/python3 bench/early_stop_local.py OUT/*/demo.sqlite     (after bench/recovery.sh)
"""
import math
import sqlite3
import sys

import numpy as np

from early_stop_features import loo_residuals, run_history, teaching_shape

PREFIX_ROWS = (10, 20, 30)
NEAREST = 20


def main(paths):
    ratios, coverage, cases = [], [0, 0], 0
    for path in paths:
        con = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        runs = con.execute(
            "SELECT r.id, m.delta_v_inf_m_s FROM runs r JOIN metrics m ON m.run_id = r.id "
            "JOIN fits f ON f.run_id = r.id AND f.quantity = 'delta_v' "
            "WHERE r.state = 'finished' AND f.trustworthy = 1 AND r.rerun_of IS NULL").fetchall()
        histories = [(final, *run_history(con, run_id)) for run_id, final in runs]
        for rows in PREFIX_ROWS:
            x, z = [], []
            for final, t, y in histories:
                shape = teaching_shape(t, y, rows, final)
                if shape is None:
                    continue
                x.append(shape)
                z.append(math.log(abs(final)))
            if len(z) <= NEAREST:
                continue
            x, z = np.array(x), np.array(z)
            residual = loo_residuals(x, z)
            if residual is None:
                continue
            growth = x[:, 3]  # ln|dV(t) / dV(t/2)|
            widths, inside = [], 0
            for i in range(len(z)):
                distance = np.abs(growth - growth[i])
                distance[i] = np.inf
                nearest = np.argsort(distance)[:NEAREST]
                lo, hi = residual[nearest].min(), residual[nearest].max()
                widths.append(hi - lo)
                inside += lo <= residual[i] <= hi
            width = residual.max() - residual.min()
            ratios.append(np.median(widths) / width)
            coverage[0] += inside
            coverage[1] += len(z)
            cases += 1
            print(f'{path}: {rows} rows, {len(z)} runs: global band {width:.3f}, local bands (k = {NEAREST}) '
                  f'median {np.median(widths):.3f}; own residual inside its local band {inside} of {len(z)}')
    if cases:
        print(f'over {cases} (campaign, prefix) cases: local band / global band, median {np.median(ratios):.2f}; '
              f'runs inside their local band {coverage[0]} of {coverage[1]} '
              f'({100 * coverage[0] / coverage[1]:.1f} %)')


if __name__ == '__main__':
    main(sys.argv[1:])
