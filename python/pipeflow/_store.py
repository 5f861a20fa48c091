"""The store of a streamed :func:`pipeflow.sweep` (``out=PATH``): results on disk as they
arrive, so that a sweep started again with the same store and cases skips what is there.

Layout of the store, a folder:

- ``sweep.json``: what the store is (``"format": "pipeflow-sweep"``, its version), the
  name of the ``reduce`` function whose values it holds, and the pipeflow version that
  made it. Written once, atomically, when the store is made.
- ``part-<hash>.nc``: one netCDF (classic, written with :mod:`scipy.io`, so no optional
  dependency; ``xarray.open_dataset`` reads it) per batch of finished cases (a chunk),
  each written atomically (:func:`pipeflow._io.atomic_path`: a temporary file in the
  folder, fsynced, renamed onto its name). A killed sweep leaves only complete parts (and
  perhaps a hidden temporary file, ignored); a restart reads the parts and runs the rest.

A part has a dimension ``case``; per case ``key`` (the case's hash, :func:`case_key`),
``inputs`` (the case's :meth:`Simulation.to_dict` as JSON, arrays included: the hash is
that text's), ``kind`` (how the value is rebuilt), ``fields`` (the names of a mapping
value, as JSON, in order), ``error_type`` and ``message`` (a failed case; empty
otherwise); and for each field ``f`` of the values, ``value_f`` (padded with NaN to the
largest shape of the part, dims ``case, f_0, f_1, …``) and ``shape_f`` (``[ndim, n0, n1,
…]`` of each case, ``ndim = -1`` where the case has no such field).

Values are stored as float64: numbers come back as Python floats, arrays as float64
arrays (bools and integers as floats, so ``True`` comes back as ``1.0``, which compares
equal).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from pipeflow._io import atomic_path, atomic_write_text

__all__ = ["FORMAT", "Store", "StoredCase", "case_key", "load_sweep"]

#: The ``format`` of ``sweep.json`` and its version.
FORMAT = ("pipeflow-sweep", 1)
_META = "sweep.json"
_PART = re.compile(r"^part-[0-9a-f]{16}\.nc$")
_FIELD = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")
#: How a value is rebuilt (the ``kind`` of a case).
_KINDS = ("number", "array", "sequence", "mapping", "failed")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")


def inputs_json(sim: Any) -> str:
    """The inputs of a case as canonical JSON: :meth:`Simulation.to_dict` (arrays included,
    keys sorted, floats by their shortest exact representation)."""
    return json.dumps(sim.to_dict(arrays=True), sort_keys=True, default=_json_default, allow_nan=True)


def case_key(sim: Any) -> str:
    """The stable hash of a case's inputs: the first 32 hex digits of the SHA-256 of
    :func:`inputs_json`. Two simulations with equal inputs have the same key, in any process
    and on any machine (a Python controller ``Control(law=callable)`` counts by its name)."""
    return _key(inputs_json(sim))


def _key(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def reduce_name(reduce: Any) -> str:
    """``module.qualname`` of a reduce function (what ``sweep.json`` records)."""
    return f"{getattr(reduce, '__module__', '?')}.{getattr(reduce, '__qualname__', type(reduce).__name__)}"


@dataclass(frozen=True)
class StoredCase:
    """A case as a sweep's store holds it (:func:`load_sweep`).

    Attributes
    ----------
    key : str
        The hash of its inputs (:func:`case_key`).
    inputs : dict
        Its :meth:`pipeflow.Simulation.to_dict` (``pipeflow.Simulation.from_dict`` rebuilds it).
    value : Any
        What ``reduce`` returned (numbers as float, arrays as float64), or None for a failed case.
    error_type : str
        For a failed case, the exception's name; empty otherwise.
    message : str
        For a failed case, its message; empty otherwise.
    """

    key: str
    inputs: dict[str, Any]
    value: Any
    error_type: str = ""
    message: str = ""


def _real_array(name: str, value: Any) -> npt.NDArray[np.float64]:
    try:
        a = np.asarray(value)
    except Exception as err:  # noqa: BLE001 -- a value numpy cannot take is reported below
        raise TypeError(f"sweep(out=...): {name} = {value!r} cannot be stored: {err}") from None
    if a.dtype.kind not in "biuf":
        raise TypeError(f"sweep(out=...): {name} has dtype {a.dtype} and cannot be stored: "
                        "reduce must return real numbers or arrays of them (or a mapping of names to them)")
    return np.asarray(a, dtype=np.float64)


def encode(value: Any) -> tuple[str, list[str], dict[str, npt.NDArray[np.float64]]]:
    """A reduced value as (kind, field names in order, name → float64 array).

    A real number, an array of reals, a flat sequence of numbers (a tuple comes back as a
    tuple of floats) or a mapping of names (letters, digits, ``_``; a letter first) to numbers
    or arrays. Anything else raises TypeError naming it."""
    if isinstance(value, Mapping):
        names = list(value)
        for n in names:
            if not isinstance(n, str) or not _FIELD.match(n):
                raise TypeError(f"sweep(out=...): the key {n!r} of a reduced value cannot be stored: "
                                "expected a name of letters, digits and _ (a letter first, at most 64)")
        return "mapping", names, {n: _real_array(f"reduce(result)[{n!r}]", value[n]) for n in names}
    if isinstance(value, (bool, int, float, np.bool_, np.integer, np.floating)):
        return "number", [], {"value": _real_array("reduce(result)", value)}
    if isinstance(value, np.ndarray):
        return "array", [], {"value": _real_array("reduce(result)", value)}
    if isinstance(value, (tuple, list)):
        a = _real_array("reduce(result)", value)
        if a.ndim != 1:
            raise TypeError("sweep(out=...): a sequence returned by reduce must be flat numbers to be stored")
        return "sequence", [], {"value": a}
    raise TypeError(f"sweep(out=...): reduce returned a {type(value).__name__}, which cannot be stored: "
                    "expected a number, an array, a flat tuple of numbers or a mapping of names to them")


def decode(kind: str, names: Sequence[str], data: Mapping[str, npt.NDArray[np.float64]]) -> Any:
    """Inverse of :func:`encode` (numbers as float, arrays as float64)."""

    def one(a: npt.NDArray[np.float64]) -> Any:
        return float(a) if a.ndim == 0 else a

    if kind == "mapping":
        return {n: one(data[n]) for n in names}
    if kind == "number":
        return float(data["value"])
    if kind == "array":
        return data["value"]
    if kind == "sequence":
        return tuple(float(x) for x in data["value"])
    return None


def _chars(texts: Sequence[str]) -> npt.NDArray[np.bytes_]:
    """Strings as a (n, width) char array (UTF-8, padded with NUL), netCDF classic's text."""
    raw = [t.encode("utf-8") for t in texts]
    width = max([1, *(len(r) for r in raw)])
    out = np.zeros((len(raw), width), dtype="S1")
    for i, r in enumerate(raw):
        if r:
            out[i, : len(r)] = np.frombuffer(r, dtype="S1")
    return out


def _texts(chars: Any) -> list[str]:
    a = np.asarray(chars)
    return [b"".join(row.tolist()).rstrip(b"\0").decode("utf-8") for row in a]


def write_part(path: Path, entries: Sequence[tuple[str, str, Any, str, str]]) -> None:
    """Write one part file atomically: entries of (key, inputs JSON, value, error_type, message)
    (value None for a failed case)."""
    from scipy.io import netcdf_file

    n = len(entries)
    kinds: list[str] = []
    names: list[list[str]] = []
    fields: dict[str, list[npt.NDArray[np.float64] | None]] = {}
    for i, (_, _, value, error_type, _) in enumerate(entries):
        order: list[str] = []
        data: dict[str, npt.NDArray[np.float64]] = {}
        if error_type:
            kind = "failed"
        else:
            kind, order, data = encode(value)
        kinds.append(kind)
        names.append(order)
        for f, arr in data.items():
            fields.setdefault(f, [None] * n)[i] = arr
    with atomic_path(path) as tmp:
        nc = netcdf_file(tmp, "w", version=2)
        try:
            nc.createDimension("case", n)

            def text(name: str, values: Sequence[str]) -> None:
                c = _chars(values)
                nc.createDimension(f"{name}_chars", c.shape[1])
                v = nc.createVariable(name, "c", ("case", f"{name}_chars"))
                v[:] = c

            text("key", [e[0] for e in entries])
            text("inputs", [e[1] for e in entries])
            text("kind", kinds)
            text("fields", [json.dumps(o) for o in names])
            text("error_type", [e[3] for e in entries])
            text("message", [e[4] for e in entries])
            for f, arrays in fields.items():
                ndim = max(a.ndim for a in arrays if a is not None)
                shape = [max((a.shape[d] for a in arrays if a is not None and a.ndim > d), default=1)
                         for d in range(ndim)]
                dims = [f"{f}_{d}" for d in range(ndim)]
                for d, size in zip(dims, shape, strict=True):
                    nc.createDimension(d, max(size, 1))
                padded = np.full((n, *[max(s, 1) for s in shape]), np.nan)
                shapes = np.full((n, 1 + ndim), -1, dtype=np.int32)
                for i, a in enumerate(arrays):
                    if a is None:
                        continue
                    shapes[i, 0] = a.ndim
                    shapes[i, 1:1 + a.ndim] = a.shape
                    where: tuple[Any, ...] = (i, *(slice(0, s) for s in a.shape), *([0] * (ndim - a.ndim)))
                    padded[where] = a
                nc.createDimension(f"{f}_shape", 1 + ndim)
                v = nc.createVariable(f"value_{f}", "d", ("case", *dims))
                v[:] = padded
                s = nc.createVariable(f"shape_{f}", "i", ("case", f"{f}_shape"))
                s[:] = shapes
        finally:
            nc.close()


def read_part(path: Path) -> list[StoredCase]:
    """The cases of one part file."""
    from scipy.io import netcdf_file

    with netcdf_file(path, "r", mmap=False) as nc:
        var = nc.variables
        keys, inputs, kinds = _texts(var["key"][:]), _texts(var["inputs"][:]), _texts(var["kind"][:])
        orders = [json.loads(t) for t in _texts(var["fields"][:])]
        errors, messages = _texts(var["error_type"][:]), _texts(var["message"][:])
        fields: dict[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]] = {name[len("value_"):]: (np.array(var[name][:], dtype=np.float64),
                                         np.array(var["shape_" + name[len("value_"):]][:]))
                  for name in var if name.startswith("value_")}
    out = []
    for i, key in enumerate(keys):
        data: dict[str, npt.NDArray[np.float64]] = {}
        for f, (values, shapes) in fields.items():
            ndim = int(shapes[i, 0])
            if ndim < 0:
                continue
            shape = tuple(int(s) for s in shapes[i, 1:1 + ndim])
            where: tuple[Any, ...] = (i, *(slice(0, s) for s in shape), *([0] * (values.ndim - 1 - ndim)))
            a = values[where]
            data[f] = np.array(a, dtype=np.float64).reshape(shape)
        if kinds[i] not in _KINDS:
            raise ValueError(f"{path}: case {i} has an unknown kind {kinds[i]!r}")
        value = decode(kinds[i], orders[i], data)
        out.append(StoredCase(key, json.loads(inputs[i]), value, errors[i], messages[i]))
    return out


class Store:
    """An open store of a streamed sweep: what it holds (read when opened) and the writer of
    new parts."""

    def __init__(self, path: str | os.PathLike[str], reduce: str, version: str) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise FileExistsError(f"sweep(out={os.fspath(path)!r}): exists and is not a folder (a sweep's store "
                                  "is a folder of netCDF parts)")
        self.path.mkdir(parents=True, exist_ok=True)
        meta = self.path / _META
        if meta.exists():
            info = json.loads(meta.read_text(encoding="utf-8"))
            if [info.get("format"), info.get("version")] != list(FORMAT):
                raise ValueError(f"sweep(out={os.fspath(path)!r}): {meta} is not a pipeflow sweep store of "
                                 f"version {FORMAT[1]}")
            if info.get("reduce") != reduce:
                raise ValueError(f"sweep(out={os.fspath(path)!r}): the store holds the values of reduce="
                                 f"{info.get('reduce')!r}, not of {reduce!r}: give that reduce, or another store")
        else:
            atomic_write_text(meta, json.dumps({"format": FORMAT[0], "version": FORMAT[1], "reduce": reduce,
                                                "pipeflow_version": version}, indent=1) + "\n")
        self.done: dict[str, StoredCase] = {}
        for part in sorted(self.path.iterdir()):
            if _PART.match(part.name):
                for c in read_part(part):
                    self.done[c.key] = c

    def write(self, entries: Sequence[tuple[str, str, Any, str, str]]) -> None:
        """Write finished cases (key, inputs JSON, value, error_type, message) as one part."""
        todo = list({e[0]: e for e in entries if e[0] not in self.done}.values())  # a case given twice: once
        if not todo:
            return
        name = f"part-{_key(''.join(e[0] for e in todo))[:16]}.nc"
        write_part(self.path / name, todo)
        for key, inputs, value, error_type, message in todo:
            self.done[key] = StoredCase(key, json.loads(inputs), value, error_type, message)


def load_sweep(path: str | os.PathLike[str]) -> list[StoredCase]:
    """Every case in the store of a streamed sweep (``pipeflow.sweep(..., out=path)``).

    Parameters
    ----------
    path : str or os.PathLike
        The store (a folder).

    Returns
    -------
    list of StoredCase
        One per stored case (in the order of the part files, each in its order of
        completion): its key, its inputs (``pipeflow.Simulation.from_dict(c.inputs)``
        rebuilds the case), the reduced value (numbers as float, arrays as float64) or the
        error of a failed case.

    Raises
    ------
    FileNotFoundError
        `path` holds no ``sweep.json``.
    """
    p = Path(path)
    meta = p / _META
    if not meta.is_file():
        raise FileNotFoundError(f"{os.fspath(path)!r} is not a pipeflow sweep store (no {_META})")
    out: list[StoredCase] = []
    for part in sorted(p.iterdir()):
        if _PART.match(part.name):
            out.extend(read_part(part))
    return out
