#!/usr/bin/env python3
"""How much could any early stop save? An upper bound from the misses themselves.

The early stop may stop a run only where its forecast interval for dV_inf misses the target window,
and it must never stop a success, so its interval must hold the run's final dV_inf. Give the rule an
oracle instead: at the first prefix it may judge (min_rows rows), an interval of half-width b in
ln|dV_inf| centred on the run's own final dV_inf. A miss is stopped there exactly when its final
dV_inf lies more than b beyond the window's nearer edge. No rule whose intervals are b wide or wider
can save more than this; a real forecast's interval is also off-centre and wider at short prefixes.

Prints, over the campaign databases given (campaigns run with early_stop.enabled false, so every miss
went to t_end: bench/early_stop.sh), the share of the misses' simulated time the oracle saves for
several b, how far the misses lie beyond the window, and their fits' own relative standard errors.
It reads the databases only.

    /usr/bin/python3 bench/early_stop_oracle.py build/bench-early-stop/*/demo.sqlite
"""
import math
import sqlite3
import sys

import numpy as np

from early_stop_features import run_history

HALF_WIDTHS = (0.0, 0.03, 0.05, 0.10, 0.20)
MIN_ROWS = 10  # the demo's early_stop.min_rows: the first prefix a verdict may come at


def misses(con):
    """(beyond, t_first, t_end, relative stderr) of every finished search run whose trustworthy dV_inf
    is outside the window; beyond = ln-distance of |dV_inf| past the window's nearer edge."""
    target, tolerance = con.execute('SELECT target_delta_v_m_s, target_tolerance_m_s FROM campaigns LIMIT 1').fetchone()
    low, high = sorted((abs(target) - tolerance, abs(target) + tolerance))
    rows = con.execute(
        "SELECT r.id, m.delta_v_inf_m_s, f.asymptote_stderr FROM runs r JOIN metrics m ON m.run_id = r.id "
        "JOIN fits f ON f.run_id = r.id AND f.quantity = 'delta_v' "
        "WHERE r.state = 'finished' AND f.trustworthy = 1 AND r.rerun_of IS NULL").fetchall()
    out = []
    for run_id, delta_v_inf, stderr in rows:
        size = abs(delta_v_inf)
        if low <= size <= high:
            continue
        times, _ = run_history(con, run_id)
        if len(times) <= MIN_ROWS:
            continue
        beyond = math.log(low / size) if size < low else math.log(size / high)
        out.append((beyond, times[MIN_ROWS - 1], times[-1], stderr / size))
    return out


def main(paths):
    all_misses = []
    for path in paths:
        all_misses += misses(sqlite3.connect(f'file:{path}?mode=ro', uri=True))
    if not all_misses:
        print('no misses in these databases')
        return
    beyond = np.array([m[0] for m in all_misses])
    total = sum(m[2] for m in all_misses)
    print(f'{len(all_misses)} misses in {len(paths)} campaigns, {total:.3f} s simulated')
    for b in HALF_WIDTHS:
        saved = sum(t_end - t_first for d, t_first, t_end, _ in all_misses if d > b)
        print(f'  oracle interval +-{b:.2f} in ln|dV_inf| at the first judgeable prefix: '
              f'{100 * saved / total:5.1f} % of the misses\' simulated time saved ({np.sum(beyond > b)} stopped)')
    edges = (0.05, 0.10, 0.20)
    counts = [np.sum(beyond <= edges[0])] + [np.sum((beyond > a) & (beyond <= b)) for a, b in zip(edges, edges[1:])]
    counts.append(np.sum(beyond > edges[-1]))
    print(f'  beyond the window edge (ln): <= 0.05: {counts[0]}, 0.05-0.10: {counts[1]}, 0.10-0.20: {counts[2]}, '
          f'> 0.20: {counts[3]}')
    relative = np.array([m[3] for m in all_misses])
    print(f'  their fits\' standard error of dV_inf / |dV_inf|: median {np.median(relative):.3f}, '
          f'quartiles {np.percentile(relative, 25):.3f} - {np.percentile(relative, 75):.3f}')


if __name__ == '__main__':
    main(sys.argv[1:])
