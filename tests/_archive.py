"""Members of a saved result file, read and rewritten for the file-schema tests."""

from __future__ import annotations

import json

import numpy as np


def members(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def write(path, members):
    np.savez(path, **{k: v for k, v in members.items() if v is not None})
    return path


def meta(members):
    return json.loads(bytes(members["meta"]).decode())


def with_meta(members, meta):
    return dict(members, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))


# --- crafted compressed files -----------------------------------------------------------
_BLOCK = 2**20


def npy_header(shape, descr="<f8"):
    """The .npy header (format 1.0) of an array of `shape`."""
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False, "shape": tuple(shape)})
    return buf.getvalue()


def _deflated(prefix, zeros):
    """Raw deflate of `prefix` and `zeros` zero bytes, and its CRC-32, in O(compressed size):
    after a full flush the compressor starts afresh, so one compressed megabyte of zeros is
    repeated as it is (gigabytes of zeros cost milliseconds)."""
    import zlib

    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    parts = [c.compress(prefix), c.flush(zlib.Z_FULL_FLUSH)]
    crc = zlib.crc32(prefix)
    whole, rest = divmod(zeros, _BLOCK)
    if whole:
        block = bytes(_BLOCK)
        unit = c.compress(block) + c.flush(zlib.Z_FULL_FLUSH)
        parts.append(unit * whole)
        for _ in range(whole):
            crc = zlib.crc32(block, crc)
    tail = bytes(rest)
    parts += [c.compress(tail), c.flush(zlib.Z_FINISH)]
    return b"".join(parts), zlib.crc32(tail, crc)


def write_crafted(path, members, declared=None):
    """An .npz (a zip of deflated members) written by hand: `members` maps a member name to
    (its first bytes, the number of zero bytes that follow); `declared` maps a name to the
    uncompressed size its zip headers state (default: the true one). Small on disk however
    much it decompresses to (< 4 GiB a member: no zip64)."""
    import struct

    out, central = bytearray(), bytearray()
    for name, (prefix, zeros) in members.items():
        data, crc = _deflated(prefix, zeros)
        size = (declared or {}).get(name, len(prefix) + zeros)
        fname = name.encode()
        offset = len(out)
        out += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0x21, crc, len(data), size, len(fname), 0)
        out += fname + data
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0x21, crc, len(data), size,
                               len(fname), 0, 0, 0, 0, 0, offset) + fname
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(members), len(members), len(central), len(out), 0)
    with open(path, "wb") as fh:
        fh.write(bytes(out + central + end))
    return path
