#!/usr/bin/env python3
"""Resolution ladder of the inverse test: Delta V, beta, ejecta, damage and crater against resolution.

Runs the shipped rungs configs/ladder/inverse_test_{1m,50cm,25cm,12.5cm}.json (the inverse test of
configs/inverse_test_coarse.json: the paper's shape, impact point, impactor and physics, at 1, 0.5,
0.25 and 0.125 m spacing at the impact point, a refinement ratio of 2; every rung with a resolved
impactor of 93 particles, 3 per radius, and individual time steps) for two materials of the paper's
search space (by default the three rungs that run on a workstation, 1 to 0.25 m; --rungs
1,0.5,0.25,0.125 adds the cluster rung); optional side runs (--side) change one choice at one rung (0.25 m): the shell
grading, the impactor's resolution, the flaw seed (the run-to-run noise), the kernel, the EOS, the
ε–α compaction parameters, the flaw activation, the velocity-gradient correction. Each run
is one `deflect solve` on one core; `--jobs` runs that many at once. A run whose folder already holds
a finished result of the same spec is not run again, so the ladder resumes where it stopped.

At the fixed times (0.02, 0.05, 0.1 s by default) it prints, per material and rung: particles,
steps, wall time, Delta V, beta, ejecta mass, damaged mass fraction and crater diameter/depth, and a
Richardson extrapolation of each quantity from the three finest rungs with the observed order
p = ln((f1 - f2)/(f2 - f3)) / ln r, with each rung's deviation from that limit. The cheapest rung whose
Delta V(t_last) lies within --tolerance of the limit for every material is reported as the trusted one.

    /usr/bin/python3 bench/resolution_ladder.py [--deflect build/deflect] [--out bench-out/ladder]
        [--rungs 1,0.5,0.25,0.125] [--shell-ratio R] [--t-end 0.1] [--jobs 2] [--side] [--report-only]
        [--impactor-cold-cut 0.8,0.7] [--json FILE] [--plot FILE]
"""
import argparse
import concurrent.futures
import copy
import csv
import json
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Two corners of the paper's space (configs/paper/search_spaces.json): a strong, dense rock (the
# "strong intact rock" phase) and a weak, porous one (the "weak fractured rock" phase).
MATERIALS = {
    'strong_dense': {'Y_s0_Pa': 1.0e8, 'Y_d0_Pa': 5.0e5, 'G_s0_Pa': 5.0e10, 'G_d0_Pa': 5.0e8,
                     'P_min_Pa': -1.0e7, 'P_d_min_Pa': -1.0e3, 'porosity': 0.10},
    'weak_porous': {'Y_s0_Pa': 1.0e4, 'Y_d0_Pa': 1.0e3, 'G_s0_Pa': 1.0e8, 'G_d0_Pa': 1.0e7,
                    'P_min_Pa': -1.0e4, 'P_d_min_Pa': -10.0, 'porosity': 0.50},
}
# Side runs: one numerical choice changed at one rung (--side).
SIDE = {
    'grading_1.075': {'shell_ratio': 1.075},
    'impactor_ppr_1': {'particles_per_radius': 1.0},
    'impactor_ppr_5': {'particles_per_radius': 5.0},
    # The paper's kernel (configs/paper/inverse_test_setup.json): a quintic B-spline with ~268 neighbours.
    # Run-to-run noise: the same rung with other Weibull flaw draws (controls.seed).
    'seed_2': {'seed': 2},
    'seed_3': {'seed': 3},
    # The target's EOS (the paper's LEOS/ANEOS SiO2 is not open; docs/materials.md): other open sets.
    # A set's reference density is the solid density, so the asteroid's mass moves with it.
    'eos_tillotson_granite': {'eos': {'type': 'tillotson', 'material': 'granite'}},
    'eos_tillotson_basalt': {'eos': {'type': 'tillotson', 'material': 'basalt'}},
    'eos_mie_gruneisen_granite': {'eos': {'type': 'mie_gruneisen', 'material': 'granite'}},
    'quintic_kernel': {'numerics': {'kernel': 'quintic_spline', 'nodes_per_h': 1.35}},
    # Model choices the paper's record fixes (configs/paper/inverse_test_setup.json: eps_e -1.88e-4,
    # kappa 0.9, pseudo-plastic-strain activation), moved one at a time to measure what they weigh.
    'eps_alpha_kappa_0.8': {'material': {'porosity': {'kappa': 0.8}}},
    'eps_alpha_eps_e_x10': {'material': {'porosity': {'eps_e': -1.88e-3}}},
    'damage_tensile_strain': {'material': {'damage': {'activation': 'tensile_strain'}}},
    # The impactor's cold tension: Tillotson's cold pressure ramped to 0 between 0.8 and 0.7 rho0
    # (docs/materials.md, "cold cut"); the classic form gives hot expanded aluminium GPa tension.
    'impactor_cold_cut': {'impactor_eos': {'cold_cut_eta_min': 0.8, 'cold_cut_eta_zero': 0.7}},
    'eos_tillotson_granite+impactor_cold_cut': {'eos': {'type': 'tillotson', 'material': 'granite'},
                                                'impactor_eos': {'cold_cut_eta_min': 0.8, 'cold_cut_eta_zero': 0.7}},
    # A scheme choice: the velocity gradient without its correction matrix.
    'uncorrected_gradient': {'numerics': {'correct_velocity_gradient': False}},
}
QUANTITIES = ('delta_v', 'beta', 'ejecta_mass', 'damaged_mass_fraction')


def ladder_templates():
    """The shipped rungs, configs/ladder/*.json, keyed by their spacing at the impact point [m]."""
    folder = os.path.join(ROOT, 'configs', 'ladder')
    templates = {}
    for name in sorted(os.listdir(folder)):
        if not name.endswith('.json'):
            continue
        config = json.load(open(os.path.join(folder, name)))
        template = {k: v for k, v in config.items() if k not in ('campaign', 'truth', 'description')}
        template['problem']['shape']['file'] = os.path.join(ROOT, template['problem']['shape']['file'])
        templates[template['problem']['resolution']['spacing_at_impact_m']] = template
    return templates


def make_spec(template, material, dx, shell_ratio, ppr, max_bins, t_end, times):
    """A rung's run spec for one material; the rung's own config fixes everything the arguments do not."""
    spec = copy.deepcopy(template)
    params = MATERIALS[material]
    target = spec['target']['material']
    for key in ('Y_s0_Pa', 'Y_d0_Pa', 'G_s0_Pa', 'G_d0_Pa'):
        target['strength'][key] = params[key]
    target['damage']['P_min_Pa'] = params['P_min_Pa']
    target['damage']['P_d_min_Pa'] = params['P_d_min_Pa']
    target['porosity']['porosity'] = params['porosity']
    if shell_ratio is None:  # the rung's own grading
        shell_ratio = spec['problem']['resolution']['shell_ratio']
    spec['problem']['resolution'] = {'spacing_at_impact_m': dx, 'shell_ratio': shell_ratio,
                                     'max_spacing_m': 4.0}
    spec['problem']['crater'] = {'times_s': [t for t in times if t < t_end]}
    spec['impactor']['particles_per_radius'] = ppr
    # An impactor lattice finer than 3 target spacings per radius is the point of the ladder's
    # coarse rungs; the flag only accepts the coarse target around it.
    spec['impactor']['allow_under_resolved'] = True
    spec['numerics']['time_bins'] = {'max_bins': max_bins}
    spec['controls'] = {'t_end_s': t_end, 'history_interval_s': 0.001, 'checkpoint_interval_wall_s': 600,
                        'seed': 1}
    return spec


def folder_name(label, spec):
    """'0.25m_x1.0375' for a rung, with '_<side>' for a side run: spacing and grading name the run."""
    resolution = spec['problem']['resolution']
    side = label.split(':', 1)[1] if ':' in label else None
    name = f"{resolution['spacing_at_impact_m']:g}m_x{resolution['shell_ratio']:g}"
    return name + (f'_{side}' if side else '')


def holds_run(folder, spec, status='finished'):
    """Whether the folder holds a run of exactly this spec that ended with this status."""
    spec_path = os.path.join(folder, 'spec.json')
    result_path = os.path.join(folder, 'run', 'result.json')
    return (os.path.exists(spec_path) and os.path.exists(result_path) and json.load(open(spec_path)) == spec
            and json.load(open(result_path)).get('status') == status)


def run_one(deflect, folder, spec):
    os.makedirs(folder, exist_ok=True)
    spec_path = os.path.join(folder, 'spec.json')
    if holds_run(folder, spec):
        return folder, 'reused'
    json.dump(spec, open(spec_path, 'w'), indent=1)
    restart = []
    if os.path.exists(spec_path) and os.path.isdir(os.path.join(folder, 'run', 'checkpoint')):
        restart = ['--restart']
    command = [deflect, 'solve', spec_path, '--out', os.path.join(folder, 'run'), '--threads', '1'] + restart
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0 and restart:  # a checkpoint of another spec: start afresh
        done = subprocess.run(command[:-1], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise RuntimeError(f'{folder}: deflect solve failed: {done.stderr.strip()[-400:]}')
    return folder, 'ran'


def history(folder):
    rows = list(csv.reader(open(os.path.join(folder, 'run', 'history.h5.csv'))))
    names = [h.split(' [')[0] for h in rows[0]]
    return names, [list(map(float, r)) for r in rows[1:]]


def at_time(names, data, column, t):
    k = names.index(column)
    times = [r[0] for r in data]
    for i in range(1, len(data)):
        if times[i] >= t - 1e-12:
            w = (t - times[i - 1]) / (times[i] - times[i - 1])
            return data[i - 1][k] + w * (data[i][k] - data[i - 1][k])
    return None


def partial_result(folder, names, data):
    """What result.json would say of a run still under way (or stopped): from its history and newest checkpoint."""
    import glob
    import h5py
    checkpoints = sorted(glob.glob(os.path.join(folder, 'run', 'checkpoint', 'ckpt_*.h5')))
    count = int(h5py.File(checkpoints[-1], 'r').attrs['particle_count']) if checkpoints else None
    last = data[-1]
    return {'particles': count, 'steps': int(last[names.index('step')]), 'wall_time_s': last[names.index('wall_time')],
            'setup': {'particles': {'impactor_particles': None}}, 'status': 'unfinished',
            'metrics': {'simulated_time_s': last[0], 'initial_asteroid_mass_kg': data[0][names.index('asteroid_mass')]}}


def summarise(folder, times):
    names, data = history(folder)
    path = os.path.join(folder, 'run', 'result.json')
    result = json.load(open(path)) if os.path.exists(path) else partial_result(folder, names, data)
    if result.get('status') not in ('finished', 'unfinished', 'failed'):
        result = partial_result(folder, names, data)
    particles = result['setup']['particles']
    row = {'status': result.get('status'), 'particles': result['particles'],
           'impactor_particles': particles['impactor_particles'],
           'steps': result['steps'], 'substeps': result.get('substeps'),
           'particle_updates': result.get('particle_updates'), 'wall_s': result['wall_time_s'],
           'simulated_s': result['metrics']['simulated_time_s'],
           'asteroid_mass_kg': result['metrics']['initial_asteroid_mass_kg'], 'at': {}}
    k = names.index('total_energy')
    row['energy_drift'] = max(abs(r[k] - data[0][k]) for r in data) / data[0][k]
    craters = {round(m['time_s'], 9): m for m in result.get('measurements', [])}
    final = result['metrics']
    for t in times:
        values = {q: at_time(names, data, q, t) for q in QUANTITIES}
        crater = craters.get(round(t, 9))
        if crater is None and abs(t - row['simulated_s']) < 1e-9:
            crater = {'ok': final.get('crater_diameter_m') is not None,
                      'diameter_m': final.get('crater_diameter_m'), 'depth_m': final.get('crater_depth_m')}
        values['crater_diameter_m'] = crater.get('diameter_m') if crater and crater.get('ok') else None
        values['crater_depth_m'] = crater.get('depth_m') if crater and crater.get('ok') else None
        row['at'][f'{t:g}'] = values
    return row


def richardson(values, ratio):
    """Limit and observed order from the three finest rungs (coarse to fine); None when not monotone."""
    if len(values) < 3 or any(v is None for v in values[-3:]):
        return None, None
    f1, f2, f3 = values[-3:]
    if f2 == f3 or (f1 - f2) * (f2 - f3) <= 0:
        return None, None  # oscillating or stalled: no asymptotic order to extrapolate with
    p = math.log((f1 - f2) / (f2 - f3)) / math.log(ratio)
    if p <= 0:
        return None, p  # the differences grow with refinement: not in the asymptotic range
    return f3 + (f3 - f2) / (ratio ** p - 1.0), p


def fmt(v, digits=4):
    return '—' if v is None else f'{v:.{digits}g}'


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--deflect', default=os.path.join(ROOT, 'build', 'deflect'))
    parser.add_argument('--out', default=os.path.join(ROOT, 'bench-out', 'ladder'))
    parser.add_argument('--rungs', help='spacings at the impact point [m], coarse to fine (default: 1,0.5,0.25, '
                        'the rungs of configs/ladder/ that run on a workstation; a spacing without its own config '
                        'takes the coarsest one\'s)')
    parser.add_argument('--shell-ratio', type=float,
                        help='one shell grading for every rung (default: each rung\'s own, refined with it)')
    parser.add_argument('--ppr', type=float, default=3.0, help='impactor particles per radius')
    parser.add_argument('--max-bins', type=int, default=6)
    parser.add_argument('--t-end', type=float, default=0.1)
    parser.add_argument('--times', default='0.02,0.05,0.1')
    parser.add_argument('--materials', default=','.join(MATERIALS))
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--side', action='store_true', help='also the side runs, at --side-rung')
    parser.add_argument('--sides', help='only these side runs (comma-separated names; default: all)')
    parser.add_argument('--side-rung', type=float, default=0.25, help='spacing of the side runs [m]')
    parser.add_argument('--tolerance', type=float, default=0.05)
    parser.add_argument('--impactor-cold-cut', metavar='ETA_MIN,ETA_ZERO',
                        help="the impactor's Tillotson cold cut in every run (docs/materials.md), e.g. 0.8,0.7")
    parser.add_argument('--report-only', action='store_true', help='tables of the finished runs; start none')
    parser.add_argument('--partial', action='store_true',
                        help='with --report-only: also runs still under way or stopped, up to the time they reached')
    parser.add_argument('--json', help='write the summary here')
    parser.add_argument('--plot', help='write Delta V(t) per rung and material here (PNG or SVG)')
    args = parser.parse_args()

    ladder_configs = ladder_templates()
    # The 12.5 cm rung (~7e5 particles, ~20 core-hours per 0.1 s) is a cluster job: only on request.
    default_rungs = [dx for dx in sorted(ladder_configs, reverse=True) if dx >= 0.25]
    rungs = [float(x) for x in args.rungs.split(',')] if args.rungs else default_rungs
    times = [float(x) for x in args.times.split(',') if float(x) <= args.t_end + 1e-12]
    materials = args.materials.split(',')

    def spec_for(material, dx, shell_ratio, ppr, max_bins):
        template = ladder_configs.get(dx, ladder_configs[max(ladder_configs)])
        spec = make_spec(template, material, dx, shell_ratio, ppr, max_bins, args.t_end, times)
        if args.impactor_cold_cut:  # every run, rungs and side runs alike
            eta_min, eta_zero = (float(x) for x in args.impactor_cold_cut.split(','))
            spec['impactor']['material']['eos'].update({'cold_cut_eta_min': eta_min, 'cold_cut_eta_zero': eta_zero})
        return spec

    jobs = []
    for material in materials:
        for dx in reversed(rungs):  # the finest, longest runs first, so the cheap ones fill the gaps
            jobs.append((material, f'{dx:g}', spec_for(material, dx, args.shell_ratio, args.ppr, args.max_bins)))
    for material in materials:  # after every ladder: the side runs only qualify its answer
        if args.side:
            dx = args.side_rung
            for name, change in SIDE.items():
                if args.sides and name not in args.sides.split(','):
                    continue
                spec = spec_for(material, dx, change.get('shell_ratio', args.shell_ratio),
                                change.get('particles_per_radius', args.ppr), change.get('max_bins', args.max_bins))
                spec['numerics'].update(change.get('numerics', {}))
                spec['controls']['seed'] = change.get('seed', spec['controls']['seed'])
                if 'eos' in change:
                    spec['target']['material']['eos'] = change['eos']
                spec['impactor']['material']['eos'].update(change.get('impactor_eos', {}))
                for section, keys in change.get('material', {}).items():
                    spec['target']['material'][section].update(keys)
                jobs.append((material, f'{dx:g}:{name}', spec))
    print(f'== resolution ladder: {len(jobs)} runs to {args.t_end:g} s, {args.jobs} at once, 1 thread each, '
          f'{time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}, load average {os.getloadavg()[0]:.2f} '
          f'{os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}', flush=True)
    folders = {}
    if args.report_only:  # tables of the finished runs; nothing is started
        for m, label, spec in jobs:
            folder = os.path.join(args.out, m, folder_name(label, spec))
            if (holds_run(folder, spec) or holds_run(folder, spec, 'failed')
                    or (args.partial and os.path.exists(os.path.join(folder, 'run', 'history.h5.csv')))):
                folders[(m, label)] = folder
        jobs = [job for job in jobs if (job[0], job[1]) in folders]
        missing = [m for m in materials for dx in rungs if (m, f'{dx:g}') not in folders]
        if missing:
            sys.exit(f'--report-only: rungs not finished for {sorted(set(missing))}')
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {}
        for m, label, s in jobs:
            if (m, label) not in folders:
                folder = os.path.join(args.out, m, folder_name(label, s))
                futures[pool.submit(run_one, args.deflect, folder, s)] = (m, label, folder)
        for future in concurrent.futures.as_completed(futures):
            material, label, folder = futures[future]
            try:
                folder, how = future.result()
            except RuntimeError as error:  # a failed run is a result too: listed with its reason, the rest go on
                print(f'   {material} {label}: FAILED: {str(error)[-300:]}', flush=True)
                if os.path.exists(os.path.join(folder, 'run', 'result.json')):
                    folders[(material, label)] = folder
                continue
            folders[(material, label)] = folder
            row = summarise(folder, times)
            print(f'   {material} {label}: {how}, {row["particles"]} particles, {row["wall_s"]:.0f} s wall, '
                  f'dV({times[-1]:g}) = {fmt(row["at"][f"{times[-1]:g}"]["delta_v"])} m/s', flush=True)
    print(f'   load average after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}')

    summary = {'rungs_m': rungs, 'shell_ratio': args.shell_ratio, 'impactor_particles_per_radius': args.ppr,
               'max_bins': args.max_bins, 't_end_s': args.t_end, 'times_s': times, 'materials': {}}
    ratio = rungs[-2] / rungs[-1] if len(rungs) > 1 else None  # richardson() needs three rungs anyway
    trusted = {}
    for material in materials:
        labels = [f'{dx:g}' for dx in rungs] + [label for m, label, _ in jobs if m == material and ':' in label]
        rows = {label: summarise(folders[(material, label)], times) for label in labels}
        ladder = [rows[f'{dx:g}'] for dx in rungs]
        limits = {}
        for t in times:
            for q in QUANTITIES + ('crater_diameter_m', 'crater_depth_m'):
                limit, order = richardson([r['at'][f'{t:g}'][q] for r in ladder], ratio)
                limits[f'{q}@{t:g}'] = {'limit': limit, 'order': order}
        summary['materials'][material] = {'parameters': MATERIALS[material], 'runs': rows, 'richardson': limits}
        print(f'\n-- {material}: ' + ', '.join(f'{k} {v:g}' for k, v in MATERIALS[material].items()))
        head = f'{"rung":>18} {"particles":>9} {"steps":>6} {"sub-steps":>9} {"wall [s]":>8}'
        for t in times:
            head += f' {"dV@" + format(t, "g"):>10}'
        t_last = f'{times[-1]:g}'
        head += f' {"beta@" + t_last:>9} {"ejecta@" + t_last + " [kg]":>16} {"damaged@" + t_last:>12} {"crater D/d [m]":>14} {"E drift":>8}'
        print(head)
        for label, r in rows.items():
            shown = (label if r['status'] == 'finished' else
                     f'{label} failed at {r["simulated_s"]:.4f} s' if r['status'] == 'failed' else
                     f'{label} to {r["simulated_s"]:.3f} s')
            line = f'{shown:>18} {r["particles"] or 0:>9} {r["steps"]:>6} {r.get("substeps") or 0:>9} {r["wall_s"]:>8.0f}'
            for t in times:
                line += f' {fmt(r["at"][f"{t:g}"]["delta_v"]):>10}'
            last = r['at'][t_last]
            crater = f'{fmt(last["crater_diameter_m"], 3)}/{fmt(last["crater_depth_m"], 3)}'
            line += (f' {fmt(last["beta"]):>9} {fmt(last["ejecta_mass"]):>16} {fmt(last["damaged_mass_fraction"], 3):>12}'
                     f' {crater:>14} {fmt(r["energy_drift"], 2):>8}')
            print(line)
        line = f'{"Richardson limit":>18} {"":>9} {"":>6} {"":>9} {"":>8}'
        for t in times:
            line += f' {fmt(limits[f"delta_v@{t:g}"]["limit"]):>10}'
        print(line + f' {fmt(limits[f"beta@{t_last}"]["limit"]):>9} {fmt(limits[f"ejecta_mass@{t_last}"]["limit"]):>16}'
              f' {fmt(limits[f"damaged_mass_fraction@{t_last}"]["limit"], 3):>12}')
        line = f'{"observed order":>18} {"":>9} {"":>6} {"":>9} {"":>8}'
        for t in times:
            line += f' {fmt(limits[f"delta_v@{t:g}"]["order"], 2):>10}'
        print(line + f' {fmt(limits[f"beta@{t_last}"]["order"], 2):>9}')
        seeds = [r['at'][t_last]['delta_v'] for label, r in rows.items()
                 if label == f'{args.side_rung:g}' or label.startswith(f'{args.side_rung:g}:seed_')]
        if len(seeds) >= 3:
            mean = sum(seeds) / len(seeds)
            sd = math.sqrt(sum((v - mean) ** 2 for v in seeds) / (len(seeds) - 1))
            summary['materials'][material]['seed_noise'] = {'rung_m': args.side_rung, 'runs': len(seeds),
                                                            'mean_m_s': mean, 'sd_m_s': sd}
            print(f'   flaw-seed noise at {args.side_rung:g} m ({len(seeds)} seeds): dV({t_last} s) = {mean:.5g} '
                  f'± {sd:.2g} m/s (sd, {100 * sd / abs(mean):.1f} %)')
        limit = limits[f'delta_v@{t_last}']['limit']
        if limit is not None:
            print(f'   dV({t_last} s) against the limit {limit:.5g} m/s:')
            for dx, r in zip(rungs, ladder):
                error = (r['at'][t_last]['delta_v'] - limit) / abs(limit)
                cost = r['wall_s'] / r['simulated_s'] * 0.1
                print(f'     {dx:>6g} m: {100 * error:+6.1f} %   ({cost:.0f} s wall per 0.1 s simulated on one core)')
                if abs(error) <= args.tolerance and material not in trusted:
                    trusted[material] = dx
        elif sum(r['at'][t_last]['delta_v'] is not None for r in ladder) < 3:
            print(f'   dV({t_last} s): fewer than three rungs reached it, no Richardson limit')
        else:
            print(f'   dV({t_last} s): the three finest rungs are not monotone, no Richardson limit')
    if len(trusted) == len(materials):
        rung = min(trusted.values())
        summary['trusted_rung_m'] = rung
        print(f'\ncheapest rung within {100 * args.tolerance:g} % of the limit for every material: {rung:g} m')
    else:
        summary['trusted_rung_m'] = None
        print(f'\nno rung within {100 * args.tolerance:g} % of a Richardson limit for every material')
    if args.json:
        json.dump(summary, open(args.json, 'w'), indent=1)
    if args.plot:
        plot(args.plot, folders, materials, rungs)


def plot(path, folders, materials, rungs):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(1, len(materials), figsize=(5.5 * len(materials), 4), squeeze=False)
    for ax, material in zip(axes[0], materials):
        for dx in rungs:
            names, data = history(folders[(material, f'{dx:g}')])
            k = names.index('delta_v')
            ax.plot([r[0] for r in data], [100 * r[k] for r in data], label=f'{dx:g} m')
        ax.set_title(material.replace('_', ' '))
        ax.set_xlabel('t [s]')
        ax.set_ylabel('ΔV [cm/s]')
        ax.grid(alpha=0.3)
        ax.legend(title='spacing at impact')
    figure.tight_layout()
    figure.savefig(path)


if __name__ == '__main__':
    sys.exit(main())
