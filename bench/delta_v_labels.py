#!/usr/bin/env python3
"""Would a steadier dV_inf let the early stop judge sooner? (docs/campaign.md "Early stop")

The early stop forecasts each run's final dV_inf from its prefix, and its band is the spread of the
leave-one-out residuals of that forecast (bench/early_stop_features.py). Much of that spread is the
final extrapolation choosing between its two models: near-identical histories get dV_inf far apart,
one with the Gaussian bump term and one without. This script takes every finished run's refit
(build/bench/bench_delta_v_labels: both models' asymptote and BIC) and compares the forecast band
for four definitions of dV_inf:

  chosen     the campaign's (the model BIC prefers, if its bump is resolved);
  exp        the exponential model always;
  gauss      the exponential + Gaussian model always (where it converged);
  averaged   both models' asymptotes weighted by exp(-BIC / 2) (Bayesian model averaging).

For each, per campaign and prefix length, the band's width (max - min leave-one-out residual of
ln|dV_inf|), and how many of the runs the chosen label calls successes the other label still does.
It reads the databases and the CSV only.

    build/bench/bench_delta_v_labels build/bench-early-stop/*/demo.sqlite > labels.csv
    /usr/bin/python3 bench/delta_v_labels.py labels.csv
"""
import csv
import math
import sqlite3
import sys

import numpy as np

from early_stop_features import loo_residuals, run_history, teaching_shape

PREFIX_ROWS = (10, 20, 30)
LABELS = ('chosen', 'exp', 'gauss', 'averaged')


def labels_of(row):
    """The four definitions of dV_inf for one refit row (None where a model is missing)."""
    def number(key):
        return float(row[key]) if row[key] not in ('', 'nan', 'inf', '-inf') else None
    exp_c1, exp_bic = number('exp_c1'), number('exp_bic')
    gauss_c1, gauss_bic = number('gauss_c1'), number('gauss_bic')
    chosen = gauss_c1 if row['chosen'] == 'exponential+gaussian' else exp_c1
    fits = [(c1, bic) for c1, bic in ((exp_c1, exp_bic), (gauss_c1, gauss_bic)) if c1 is not None and bic is not None]
    averaged = None
    if fits:
        best = min(bic for _, bic in fits)
        weights = [math.exp(-(bic - best) / 2) for _, bic in fits]
        averaged = sum(w * c1 for w, (c1, _) in zip(weights, fits)) / sum(weights)
    return {'chosen': chosen, 'exp': exp_c1, 'gauss': gauss_c1 if gauss_c1 is not None else exp_c1, 'averaged': averaged}


def main(csv_path):
    by_database = {}
    for row in csv.DictReader(open(csv_path)):
        if row['trustworthy'] == '1':
            by_database.setdefault(row['database'], []).append((int(row['run_id']), labels_of(row)))
    widths = {label: [] for label in LABELS}
    kept = {label: [0, 0] for label in LABELS}
    for path, runs in by_database.items():
        con = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        target, tolerance = con.execute('SELECT target_delta_v_m_s, target_tolerance_m_s FROM campaigns LIMIT 1').fetchone()
        histories = {run_id: run_history(con, run_id) for run_id, _ in runs}
        for label in LABELS:
            for _, values in runs:
                chosen, other = values['chosen'], values[label]
                if chosen is not None and abs(chosen - target) <= tolerance:
                    kept[label][1] += 1
                    kept[label][0] += other is not None and abs(other - target) <= tolerance
        line = [f'{path}:']
        for rows in PREFIX_ROWS:
            cells = []
            for label in LABELS:
                x, z = [], []
                for run_id, values in runs:
                    t, y = histories[run_id]
                    final = values[label]
                    shape = None if final is None else teaching_shape(t, y, rows, final)
                    if shape is None:
                        continue
                    x.append(shape)
                    z.append(math.log(abs(final)))
                residual = loo_residuals(np.array(x), np.array(z)) if len(z) > 8 else None
                if residual is None:
                    cells.append(f'{label} -')
                    continue
                width = residual.max() - residual.min()
                widths[label].append(width)
                cells.append(f'{label} {width:.3f}')
            line.append(f'{rows} rows: ' + ', '.join(cells))
        print('\n  '.join(line))
    print('median band width over (campaign, prefix) cases, and the chosen label\'s successes that stay successes:')
    for label in LABELS:
        print(f'  {label:9s} band {np.median(widths[label]):.3f} ({len(widths[label])} cases); '
              f'successes kept {kept[label][0]} of {kept[label][1]}')


if __name__ == '__main__':
    main(sys.argv[1])
