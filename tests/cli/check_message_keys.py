#!/usr/bin/env python3
"""Every configuration key a message names is a key of the schema.

Usage: check_message_keys.py GRAINPILE SOURCE_DIR

Reads the schema from `GRAINPILE keys --markdown` and scans the string literals of every
.cpp/.hpp file under src/, include/ and apps/ (requireParam names, ConfigError messages and
the rest) for words of the form section.name whose section is a section of the schema, or an
old section name. Each must be a key of the schema under its current name. The schema's own
table and the presets (tested by the unit tests) are not scanned. Exits 1 listing the
offenders."""
import os
import re
import subprocess
import sys

SKIP = {os.path.join('apps', 'config_schema.cpp'), os.path.join('apps', 'config_presets.cpp')}
# File names (checkpoint.bin) are not keys.
EXTENSIONS = {'bin', 'csv', 'json', 'txt', 'toml', 'xyz', 'png', 'py', 'tmp', 'md'}
LITERAL = re.compile(r'"((?:[^"\\\n]|\\.)*)"')
WORD = re.compile(r'(?<![\w.:/-])([a-z]+)\.([a-z_]+)(?![\w.(])')


def schema(binary):
    text = subprocess.run([binary, 'keys', '--markdown'], check=True, capture_output=True, text=True).stdout
    keys, old = set(), set()
    part = 'keys'
    for line in text.splitlines():
        if line.startswith('## Renamed'):
            part = 'renamed'
        elif line.startswith('## '):
            part = 'other'
        cells = re.findall(r'\| `([^`]+)` ', line + ' ')
        if part == 'keys' and cells:
            keys.add(cells[0])
        elif part == 'renamed' and cells:
            old.add(cells[0])
    return keys, old


def main():
    binary, root = sys.argv[1], sys.argv[2]
    keys, old = schema(binary)
    if len(keys) < 20:
        print('could not read the schema from %s keys --markdown (%d keys)' % (binary, len(keys)))
        return 1
    sections = {k.split('.')[0] for k in keys if '.' in k} | {k.split('.')[0] for k in old}
    problems = []
    checked = 0
    for top in ('src', 'include', 'apps'):
        for d, _, names in os.walk(os.path.join(root, top)):
            for n in sorted(names):
                if not n.endswith(('.cpp', '.hpp')):
                    continue
                path = os.path.join(d, n)
                rel = os.path.relpath(path, root)
                if rel in SKIP:
                    continue
                for number, line in enumerate(open(path, encoding='utf-8'), 1):
                    for literal in LITERAL.findall(line):
                        for section, name in WORD.findall(literal):
                            if section not in sections or name in EXTENSIONS:
                                continue
                            checked += 1
                            key = section + '.' + name
                            if key not in keys:
                                why = 'an old name' if key in old else 'not in the schema'
                                problems.append('%s:%d: "%s" is %s' % (rel, number, key, why))
    for p in problems:
        print(p)
    print('%d key names in messages checked against %d schema keys: %s'
          % (checked, len(keys), 'ok' if not problems else '%d wrong' % len(problems)))
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main())
