#!/usr/bin/python3
"""Helpers of bench/accuracy_sweep.sh (standard library only):
  --config SCENE MODE PATCH OUT_DIR   prints the diastereo config of a sweep run
  --two-views S2P_CONFIG              keeps the first two images of an s2p config
  --table WORK NAME...                prints the sweep table"""
import glob
import json
import os
import sys


def merge(base, patch):
    for key, value in patch.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merge(base[key], value)
        else:
            base[key] = value


def config(scene, mode, patch, out_dir):
    meta = json.load(open(os.path.join(scene, 'scene.json')))
    views = [os.path.join(scene, v['name'] + '.tif') for v in meta['views']][:2]
    cfg = {"images": views, "dsm": {"like": os.path.join(scene, 'gt_dsm.tif')},
           "output": os.path.join(out_dir, 'out')}
    if mode == 'altrange':
        cfg["altitude_range"] = meta['height_range_m']
    merge(cfg, json.loads(patch))
    print(json.dumps(cfg, indent=1))


def two_views(path):
    cfg = json.load(open(path))
    cfg['images'] = cfg['images'][:2]
    json.dump(cfg, open(path, 'w'), indent=1)


def score(path):
    try:
        raw = json.load(open(path))['variants']['raw']
        return raw['mae'], raw['median_abs'], raw['completeness']
    except (OSError, KeyError, ValueError):
        return None


def table(work, names):
    tools = (['s2p'] if os.path.isdir(os.path.join(work, 's2p')) else []) + names
    groups = {}
    for tool in tools:
        for run in sorted(glob.glob(os.path.join(work, tool, '*'))):
            preset, seed, mode = os.path.basename(run).rsplit('_', 2)
            s = score(os.path.join(run, 'report.json'))
            if s:
                groups.setdefault((preset, mode), {}).setdefault(tool, {})[seed] = s
    header = ' | '.join(f'{t} MAE / median / completeness' for t in tools)
    ratios = ' | '.join(f'{t} / s2p MAE' for t in names) if 's2p' in tools else ''
    print(f'| preset | mode | seeds | {header} |' + (f' {ratios} |' if ratios else ''))
    print('|---|---|---|' + '---|' * (len(tools) + (len(names) if ratios else 0)))
    for (preset, mode), by_tool in sorted(groups.items()):
        # only the seeds every tool has, so that the means compare the same scenes
        seeds = set.intersection(*(set(by_tool.get(t, {})) for t in tools))
        if not seeds:
            continue
        means = {t: [sum(by_tool[t][s][i] for s in seeds) / len(seeds) for i in range(3)]
                 for t in tools}
        cells = ' | '.join(f'{m[0]:.3f} / {m[1]:.3f} / {100 * m[2]:.1f} %'
                           for m in (means[t] for t in tools))
        line = f'| {preset} | {mode} | {",".join(sorted(seeds))} | {cells} |'
        if ratios:
            line += ' ' + ' | '.join(f'{means[t][0] / means["s2p"][0]:.2f}' for t in names) + ' |'
        print(line)


if __name__ == '__main__':
    if sys.argv[1] == '--config':
        config(*sys.argv[2:6])
    elif sys.argv[1] == '--two-views':
        two_views(sys.argv[2])
    elif sys.argv[1] == '--table':
        table(sys.argv[2], sys.argv[3:])
    else:
        sys.exit(__doc__)
