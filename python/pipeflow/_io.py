"""Atomic file output.

Every file that ``pipeflow`` writes (figures, result archives, reports) goes
through this module. The data is written to a temporary file in the
target's own directory, flushed to disk with :func:`os.fsync`, and then
moved onto the target with :func:`os.replace`. That rename is atomic on
POSIX and on Windows. An interrupted or failing run therefore leaves
either the old file or the complete new one, never a half-written file.

What a user sees of the target is kept:

* a **symbolic link** is followed: the file it points to is replaced and
  the link stays a link (a dangling link creates its target);
* an existing file **keeps its permission bits** (and, where the process
  may set them, its owner and group); a new file gets the usual
  ``0o666 & ~umask``;
* **errors name the target**, never the hidden temporary file: a folder
  that does not exist or cannot be written is reported before the body of
  the block runs, as an :class:`OSError` whose ``filename`` is the target.

The temporary file is named ``.<stem>.tmp-<random><suffix>`` (for
``fig6.png``: ``.fig6.tmp-1a2b3c4d5e6f.png``). It lives in the same
directory as the (resolved) target, because :func:`os.replace` cannot move
a file across file systems, and it keeps the target's suffix, so writers
that guess the format from the file name (matplotlib, Pillow) still work::

    with atomic_path("fig6.png") as tmp:
        fig.savefig(tmp)

A hard link to the target is not updated (the name gets a new file): an
atomic replacement cannot write through a hard link.

This module is pure Python and does not need the compiled extension.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "publish", "resolve_target"]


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


def resolve_target(path: str | os.PathLike[str], name: str = "path") -> Path:
    """The file that writing `path` replaces: `path` with every symbolic link resolved.

    Raises
    ------
    ValueError
        `path` is empty (it would name the current folder), naming the argument `name`.
    TypeError
        `path` is not a str or os.PathLike.
    IsADirectoryError
        `path` is an existing folder.
    FileNotFoundError
        The folder that would hold the file does not exist.
    NotADirectoryError
        A component of that folder is not a folder.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"`{name}` = {path!r} is invalid: expected a file path (str or os.PathLike)")
    raw = os.fsdecode(os.fspath(path))  # a bytes path too
    if raw == "":
        raise ValueError(f"`{name}` = '' is invalid: expected a file name")
    target = Path(os.path.realpath(raw))
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, expected a file name", raw)
    parent = target.parent
    if not parent.exists():
        raise FileNotFoundError(errno.ENOENT, f"the folder {str(parent)!r} does not exist", raw)
    if not parent.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, f"{str(parent)!r} is not a folder", raw)
    return target


def _named(exc: OSError, tmp: Path, shown: str) -> OSError:
    """`exc` re-raised against the target `shown` when it names the temporary file."""
    if exc.filename is not None and os.fsdecode(exc.filename) == str(tmp):
        return type(exc)(exc.errno, exc.strerror or str(exc), shown)
    return exc


def _keep_metadata(tmp: Path, old: os.stat_result | None) -> None:
    """Give the new file the permission bits (and owner, where allowed) of the old one."""
    if old is None:
        return
    os.chmod(tmp, stat.S_IMODE(old.st_mode))
    if hasattr(os, "chown"):
        with contextlib.suppress(OSError):
            st = os.stat(tmp)
            if (st.st_uid, st.st_gid) != (old.st_uid, old.st_gid):
                os.chown(tmp, old.st_uid, old.st_gid)


def _probe(target: Path, tmp: Path, shown: str) -> None:
    """Fail now, naming the target, if the temporary file cannot be created."""
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        raise _named(exc, tmp, shown) from None
    os.close(fd)
    os.unlink(tmp)


def publish(src: str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """Move the complete file `src` onto `path` as :func:`atomic_path` does: fsynced,
    with the permission bits of the file it replaces, through a symbolic link, atomically.

    `src` must be on the file system of the resolved `path` (e.g. in a temporary folder
    beside it). Errors name `path`.
    """
    shown = os.fsdecode(os.fspath(path))
    target = resolve_target(path)
    try:
        old: os.stat_result | None = os.stat(target)
    except FileNotFoundError:
        old = None
    src = Path(src)
    try:
        _fsync_file(src)
        _keep_metadata(src, old)
        os.replace(src, target)
    except OSError as exc:
        renamed = _named(exc, src, shown)
        if renamed is exc:
            raise
        raise renamed from exc
    _fsync_directory(target.parent)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path that replaces `path` when the block succeeds.

    The body of the ``with`` block must create the yielded file. When the
    block exits normally, the file is fsynced, given the permission bits of
    the file it replaces, and moved onto `path` with :func:`os.replace`.
    When the block raises, including on :class:`KeyboardInterrupt`, the
    temporary file is removed, `path` is left as it was, and the exception
    propagates.

    Parameters
    ----------
    path : str or os.PathLike
        Final destination. Its parent directory must already exist. A
        symbolic link is followed (the file it points to is replaced).

    Yields
    ------
    tmp : pathlib.Path
        A path in the same directory as the resolved `path`, named
        ``.<stem>.tmp-<random hex><suffix>``. It does not exist when yielded.

    Raises
    ------
    ValueError
        `path` is empty.
    OSError
        The target cannot be written (its folder is missing or read-only, or
        it is a folder); ``filename`` is `path`, never the temporary file.
        Raised before the body runs.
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
    shown = os.fsdecode(os.fspath(path)) if isinstance(path, (str, bytes, os.PathLike)) else str(path)
    target = resolve_target(path)
    tmp = _temporary_name(target)
    try:
        old: os.stat_result | None = os.stat(target)
    except FileNotFoundError:
        old = None
    _probe(target, tmp, shown)
    try:
        try:
            yield tmp
            if not tmp.exists():
                raise FileNotFoundError(
                    f"the body of `atomic_path({shown!r})` did not create the "
                    f"temporary file {str(tmp)!r}; nothing was written"
                )
            _fsync_file(tmp)
            _keep_metadata(tmp, old)
            os.replace(tmp, target)
        except OSError as exc:
            renamed = _named(exc, tmp, shown)
            if renamed is exc:
                raise
            raise renamed from exc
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
