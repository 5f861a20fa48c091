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
