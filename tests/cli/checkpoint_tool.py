#!/usr/bin/env python3
"""Reads and rewrites grainpile checkpoint files (format 4; the stage is read from the payload's head, the same in every format) for the CLI tests.

  checkpoint_tool.py stage FILE            prints the stage: settle, between, in_tilt, finished, quench
  checkpoint_tool.py set-version FILE V    rewrites the program version, with a valid CRC-32
"""
import struct
import sys
import zlib

STAGES = ['settle', 'between', 'in_tilt', 'finished', 'quench']


def read(path):
    b = open(path, 'rb').read()
    assert b[:8] == b'GPCHKPT\n', 'not a checkpoint'
    (payload,) = struct.unpack_from('<Q', b, 12)
    assert len(b) == 24 + payload, 'truncated'
    assert struct.unpack_from('<I', b, 20 + payload)[0] == zlib.crc32(b[:20 + payload]), 'bad CRC'
    return b


def stage(b):
    pos = 20
    for _ in range(2):  # version, configuration
        (n,) = struct.unpack_from('<Q', b, pos)
        pos += 8 + n
    pos += 16  # two hashes
    (files,) = struct.unpack_from('<Q', b, pos)
    pos += 8
    for _ in range(files):
        (n,) = struct.unpack_from('<Q', b, pos)
        pos += 8 + n + 8
    return STAGES[struct.unpack_from('<Q', b, pos)[0]]


def set_version(b, version):
    (n,) = struct.unpack_from('<Q', b, 20)
    v = version.encode()
    payload = struct.pack('<Q', len(v)) + v + b[28 + n:len(b) - 4]
    head = b[:12] + struct.pack('<Q', len(payload))
    body = head + payload
    return body + struct.pack('<I', zlib.crc32(body))


if __name__ == '__main__':
    cmd, path = sys.argv[1], sys.argv[2]
    data = read(path)
    if cmd == 'stage':
        print(stage(data))
    elif cmd == 'set-version':
        open(path, 'wb').write(set_version(data, sys.argv[3]))
    else:
        sys.exit('unknown command ' + cmd)
