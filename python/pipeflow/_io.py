"""Atomic file output.

Every file that ``pipeflow`` writes (figures, result archives, reports) goes
through this module. The data is written to a temporary file in the
target's own directory, flushed to disk with :func:`os.fsync`, and then
moved onto the target with :func:`os.replace`. That rename is atomic on
POSIX and on Windows. An interrupted or failing run therefore leaves
either the old file or the complete new one, never a half-written file.

The temporary file is named ``.<stem>.tmp-<random><suffix>`` (for
``fig6.png``: ``.fig6.tmp-1a2b3c4d5e6f.png``). It lives in the same
directory as the target, because :func:`os.replace` cannot move a file
across file systems, and it keeps the target's suffix, so writers that
guess the format from the file name (matplotlib, Pillow) still work::

    with atomic_path("fig6.png") as tmp:
        fig.savefig(tmp)

This module is pure Python and does not need the compiled extension.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _temporary_name(path: Path) -> Path:
    """Return a hidden, randomly suffixed sibling of `path`."""
    return path.with_name(f".{path.stem}.tmp-{secrets.token_hex(6)}{path.suffix}")


def _fsync_file(path: Path) -> None:
    """Flush the contents of the file at `path` to stable storage."""
    # O_RDWR rather than O_RDONLY: on Windows, os.fsync (_commit) needs write access.
    fd = os.open(path, os.O_RDWR | getattr(os, "O_BINARY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_directory(directory: Path) -> None:
    """Persist a rename in `directory` (POSIX only; a no-op elsewhere)."""
    if os.name != "posix":
        return
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        # Some file systems (and some CI sandboxes) refuse fsync on directories.
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path that replaces `path` when the block succeeds.

    The body of the ``with`` block must create the yielded file. When the
    block exits normally, the file is fsynced and then moved onto `path`
    with :func:`os.replace`. When the block raises, including on
    :class:`KeyboardInterrupt`, the temporary file is removed, `path` is
    left as it was, and the exception propagates.

    Parameters
    ----------
    path : str or os.PathLike
        Final destination. Its parent directory must already exist.

    Yields
    ------
    tmp : pathlib.Path
        A path in the same directory as `path`, named
        ``.<stem>.tmp-<random hex><suffix>``. It does not exist when yielded.

    Raises
    ------
    FileNotFoundError
        If the body of the block did not create the temporary file.

    Notes
    -----
    The temporary file keeps the suffix of `path`, so writers that infer the
    format from the name (``fig.savefig(tmp)``, Pillow) work unchanged.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text()
    'done'
    """
    target = Path(path)
    tmp = _temporary_name(target)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(
                f"the body of `atomic_path({str(target)!r})` did not create the "
                f"temporary file {str(tmp)!r}; nothing was written"
            )
        _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_directory(target.parent)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write `data` to `path` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file. Its parent directory must already exist. An
        existing file is replaced only after the new contents are on disk.
    data : bytes-like
        The complete new contents.

    See Also
    --------
    atomic_path : the context manager this function is built on.
    """
    with atomic_path(path) as tmp, open(tmp, "xb") as fh:
        fh.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> None:
    """Write `text` to `path` atomically.

    The text is encoded as given and written byte for byte. Newlines are
    not translated, so the file is the same on every platform.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file. Its parent directory must already exist.
    text : str
        The complete new contents.
    encoding : str, default "utf-8"
        Text encoding.

    See Also
    --------
    atomic_write_bytes
    """
    atomic_write_bytes(path, text.encode(encoding))
