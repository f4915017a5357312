#!/usr/bin/env python3
"""What bounds the early stop's forecast: the prefix, or the final extrapolation it must forecast?

The campaign forecasts ln|dV_inf| of a running run from its prefix's shape (docs/campaign.md "Early
stop") and may stop it only where the band of leave-one-out residuals misses the window. This script
refits the same least squares (bench/early_stop_features.py: same features, faint ridge and exact
leave-one-out residuals) over the finished runs of each campaign database given, for three targets:

  dV_inf      the run's own final extrapolated dV_inf (what the rule forecasts today);
  dV(t_end)   the last value of the run's history (no extrapolation);
  dV_inf, resolved   dV_inf over the runs whose fit gives it a standard error within the window's
              half-width (the others' dV_inf cannot tell a hit from a miss by itself).

and prints each band's width (max - min residual of ln|.|) per prefix length, and the share of runs
whose dV_inf comes from a fit that saturates barely (C2 t_max < 1.5 e-folding times). It reads the
databases only.

    /usr/bin/python3 bench/early_stop_limit.py OUT/*/demo.sqlite     (after bench/recovery.sh)
"""
import json
import math
import sqlite3
import sys

import numpy as np

from early_stop_features import loo_band, run_history, teaching_shape

PREFIX_ROWS = (10, 20, 30, 40)


def campaign_tolerance(con):
    """The target window's half-width [m/s] of the database's (first) campaign."""
    return con.execute('SELECT target_tolerance_m_s FROM campaigns LIMIT 1').fetchone()[0]


def main(paths):
    widths = {'dV_inf': [], 'dV(t_end)': [], 'dV_inf, resolved': []}
    for path in paths:
        con = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        tolerance = campaign_tolerance(con)
        runs = con.execute(
            "SELECT r.id, m.delta_v_inf_m_s, f.asymptote_stderr, f.coefficients_json, f.t_max_s FROM runs r "
            "JOIN metrics m ON m.run_id = r.id JOIN fits f ON f.run_id = r.id AND f.quantity = 'delta_v' "
            "WHERE r.state = 'finished' AND f.trustworthy = 1 AND r.rerun_of IS NULL").fetchall()
        histories, unresolved, barely = [], 0, 0
        for run_id, final, stderr, coefficients, t_max in runs:
            resolved = stderr <= tolerance
            unresolved += not resolved
            barely += json.loads(coefficients)[1] * t_max < 1.5
            histories.append((final, resolved, *run_history(con, run_id)))
        print(f'{path}: {len(histories)} finished runs with a trustworthy dV_inf; {unresolved} of them with a '
              f'standard error above the window half-width {tolerance:.3g} m/s; {barely} whose fit covers '
              f'C2 t_max < 1.5 e-folding times')
        for rows in PREFIX_ROWS:
            data = {name: ([], []) for name in widths}
            for final, resolved, t, y in histories:
                shape = teaching_shape(t, y, rows, final)
                if shape is None or y[-1] * y[rows - 1] <= 0:
                    continue
                for name, value, keep in (('dV_inf', final, True), ('dV(t_end)', y[-1], True),
                                          ('dV_inf, resolved', final, resolved)):
                    if keep:
                        data[name][0].append(shape)
                        data[name][1].append(math.log(abs(value)))
            line = []
            for name, (x, z) in data.items():
                band = loo_band(np.array(x), np.array(z)) if len(z) >= 20 else None
                if band is None:
                    line.append(f'{name}: none')
                    continue
                widths[name].append(band[1] - band[0])
                line.append(f'{name} ({len(z)} runs) {band[1] - band[0]:.3f}')
            print(f'  {rows:3d} rows: ' + ' | '.join(line))
    for name, w in widths.items():
        if w:
            print(f'{name}: median band width {np.median(w):.3f} over {len(w)} (database, prefix) cases')


if __name__ == '__main__':
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
