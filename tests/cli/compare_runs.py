#!/usr/bin/env python3
"""Compares two grainpile run directories bit for bit, except wall-clock times.

Every output file must exist in both and be byte-identical, except:
  - log.txt (wall times, resume notes) and checkpoint*.bin (written at different moments);
  - run.lock (the writer's lock, with its PID);
  - tilts.csv: compared without its wall_s column;
  - summary.json: compared as JSON without any "wall_s" field, and without "table_bytes"
    (the tables' sizes, which tilts.csv's wall_s column changes; the tables are compared).
  - with --except-config SECTION.KEY (repeatable): that configuration key in summary.json;
  - with --any-version: the version stamps ("grainpile X.Y.Z (REV)" in the '#' lines, and
    summary.json's grainpile_version and git_revision), to compare two builds' outputs.
Usage: compare_runs.py [--any-version] [--except-config SECTION.KEY ...] DIR_A DIR_B
       (exit 1 and a list of differences if they differ)
"""
import csv
import io
import json
import os
import re
import sys

STAMP = re.compile(rb'grainpile [0-9.]+ \([^)]*\)')
ANY_VERSION = False


def stamped(data):
    return STAMP.sub(b'grainpile VERSION', data) if ANY_VERSION else data

SKIP = {'log.txt', 'checkpoint.bin', 'checkpoint.prev.bin', 'checkpoint.bin.tmp'}


def files(root):
    out = set()
    for d, _, names in os.walk(root):
        for n in names:
            rel = os.path.relpath(os.path.join(d, n), root)
            if rel not in SKIP and not os.path.basename(rel).startswith('run.lock'):
                out.add(rel)
    return out


def strip_wall(value):
    skip = {'wall_s', 'table_bytes', 'grainpile_version', 'git_revision'} if ANY_VERSION else {'wall_s', 'table_bytes'}
    if isinstance(value, dict):
        return {k: strip_wall(v) for k, v in value.items() if k not in skip}
    if isinstance(value, list):
        return [strip_wall(v) for v in value]
    return value


def tilts_without_wall(path):
    with open(path) as f:
        lines = f.read().splitlines()
    comments = [stamped(l.encode()).decode() for l in lines if l.startswith('#')]
    rows = list(csv.reader(l for l in lines if not l.startswith('#')))
    if not rows:
        return comments, rows
    wall = rows[0].index('wall_s')
    return comments, [r[:wall] + r[wall + 1:] for r in rows]


def drop_config(summary, keys):
    for key in keys:
        section, name = key.split('.', 1)
        summary.get('config', {}).get(section, {}).pop(name, None)
    return summary


def main(a, b, except_config=()):
    problems = []
    fa, fb = files(a), files(b)
    for name in sorted(fa ^ fb):
        problems.append('only in %s: %s' % (a if name in fa else b, name))
    for name in sorted(fa & fb):
        pa, pb = os.path.join(a, name), os.path.join(b, name)
        if name == 'summary.json':
            ja = drop_config(strip_wall(json.load(open(pa))), except_config)
            jb = drop_config(strip_wall(json.load(open(pb))), except_config)
            if ja != jb:
                keys = sorted(k for k in set(ja) | set(jb) if ja.get(k) != jb.get(k))
                problems.append('summary.json differs in %s' % keys)
        elif name == 'tilts.csv':
            if tilts_without_wall(pa) != tilts_without_wall(pb):
                problems.append('tilts.csv differs (wall_s ignored)')
        elif stamped(open(pa, 'rb').read()) != stamped(open(pb, 'rb').read()):
            problems.append('%s differs' % name)
    for p in problems:
        print('DIFF: ' + p)
    if not problems:
        print('same: %d files of %s and %s' % (len(fa), a, b))
    return 1 if problems else 0


if __name__ == '__main__':
    args, skip = sys.argv[1:], []
    if args and args[0] == '--any-version':
        ANY_VERSION = True
        args = args[1:]
    while len(args) > 2 and args[0] == '--except-config':
        skip.append(args[1])
        args = args[2:]
    if len(args) != 2:
        sys.exit(__doc__)
    sys.exit(main(args[0], args[1], skip))
