#!/usr/bin/env python3
"""same_ensemble_results.py A B: exit 0 if the two ensemble.json agree on everything but how
they ran (the 'run' record and each member's 'execution'); else name what differs, exit 1."""
import json
import sys


def results(path):
    d = json.load(open(path))
    d.pop('run')
    for m in d['members']:
        m.pop('execution')
    return d


a, b = results(sys.argv[1]), results(sys.argv[2])
if a != b:
    for key in a:
        if a[key] != b.get(key):
            print('differs in', key, file=sys.stderr)
            if key == 'members':
                for x, y in zip(a[key], b[key]):
                    if x != y:
                        print(json.dumps(x), '\n', json.dumps(y), file=sys.stderr)
                        break
    sys.exit(1)
