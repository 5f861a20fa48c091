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
* **only regular files are written**: a target that exists and is anything
  else (a FIFO, a socket, a device) is refused, not replaced (the rename
  would put a regular file in its place), as a :class:`FileExistsError`
  naming it;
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

Several files that belong together (a report and its figures) are made in a **staging
folder** and published together (:func:`staged_folder`): a hidden folder
``<prefix><pid>-<random>`` inside the output folder takes every file; only when all are
complete are they moved into place, each by :func:`publish`, in the order given (the file
that describes the others last). Leaving the block in any other way (an exception,
Ctrl-C, SIGTERM or SIGHUP, which raise :class:`SystemExit` while the block runs) removes
the staging folder and leaves the output folder as it was; a signal always ends the block
with its own exception, even when the code it interrupted lost it (native code can turn a
KeyboardInterrupt into a TypeError: :class:`TerminationSignals`). A staging folder left by a
process killed beyond catching (SIGKILL) is removed by the next :func:`staged_folder` on
that folder: its maker holds a lock on it (:func:`fcntl.flock`, which the system releases
when the process dies), so a free lock with no process of its PID alive, or a free lock on
a folder older than 10 s (its PID reused, as in a container), marks it stale.

This module is pure Python and does not need the compiled extension.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import stat
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal

__all__ = ["StagedFolder", "TerminationSignals", "atomic_path", "atomic_write_bytes", "atomic_write_text", "publish",
           "raise_if_signalled", "remove_stale_staging", "resolve_target", "staged_folder"]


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


#: What a target that is not a regular file is, by the test of :mod:`stat` that finds it.
_SPECIAL_FILES = (("S_ISFIFO", "a FIFO (named pipe)"), ("S_ISSOCK", "a socket"), ("S_ISCHR", "a character device"),
                  ("S_ISBLK", "a block device"), ("S_ISDOOR", "a door"), ("S_ISPORT", "an event port"),
                  ("S_ISWHT", "a whiteout"))


def _refuse_special(target: Path, shown: str) -> None:
    """Raise FileExistsError naming `shown` when `target` exists and is not a regular file
    or a folder (a folder is :func:`resolve_target`'s IsADirectoryError)."""
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return
    except OSError:
        return  # an unreadable target: the write itself reports it, naming the target
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return
    kind = next((what for test, what in _SPECIAL_FILES if getattr(stat, test)(mode)), "not a regular file")
    raise FileExistsError(errno.EEXIST, f"is {kind}, not a regular file: pipeflow writes only regular files and "
                                        f"does not replace it (choose another file name)", shown)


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
    FileExistsError
        `path` exists and is not a regular file (a FIFO, a socket, a device): it is never
        replaced.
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
    _refuse_special(target, raw)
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
        _refuse_special(target, shown)  # made meanwhile: still never replaced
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
        it is a folder, or it exists and is not a regular file: a
        :class:`FileExistsError`); ``filename`` is `path`, never the temporary
        file. Raised before the body runs.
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
            _refuse_special(target, shown)  # made while the body ran: still never replaced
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


# --------------------------------------------------------------------------------------
# Files that belong together: a staging folder, published at once
# --------------------------------------------------------------------------------------


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


#: A staging folder younger than this [s] whose lock is free may be one whose process
#: has made it and is about to lock it: it is left alone (unless its PID is gone).
_FRESH_STAGING = 10.0


def _lock_staging(staging: Path) -> int | None:
    """Hold an exclusive :func:`fcntl.flock` on the folder `staging` for as long as the
    returned descriptor is open: the system releases it when the process ends, however it
    ends (SIGKILL too), so a free lock means that its maker is gone even when another
    process has its PID meanwhile. None where locks are not available (Windows, some
    network file systems)."""
    try:
        import fcntl
    except ImportError:
        return None
    try:
        fd = os.open(staging, os.O_RDONLY)
    except OSError:
        return None
    try:
        # blocking: another process's probe (:func:`_lock_held`) holds it only a moment
        fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError:
        os.close(fd)
        return None
    return fd


def _lock_held(folder: Path) -> bool | None:
    """Whether a live process holds the :func:`_lock_staging` lock of `folder` (None: not
    known, locks being unavailable there)."""
    try:
        import fcntl
    except ImportError:
        return None
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return None
    finally:
        os.close(fd)  # also releases the lock just taken
    return False


def _staging_is_stale(folder: Path, pid: int) -> bool:
    """Whether the process that made the staging folder `folder` (PID `pid`) is gone: its
    lock is free and its PID is not alive, or its lock is free and the folder is older than
    :data:`_FRESH_STAGING` (the PID was reused: in a container every run may have the same
    one). A held lock is a live run, never stale; where locks are unavailable, the PID
    alone decides."""
    held = _lock_held(folder)
    if held:
        return False
    if pid != os.getpid() and not _pid_alive(pid):
        return True
    if held is None:
        return False
    try:
        age = time.time() - folder.stat().st_mtime
    except OSError:
        return False
    return age > _FRESH_STAGING


def remove_stale_staging(out: Path, prefix: str) -> None:
    """Remove the staging folders ``<prefix><pid>-…`` in `out` whose process is gone (runs
    killed beyond catching, SIGKILL, leave them behind); those of live processes stay.

    A process is gone when the lock that :func:`staged_folder` holds on its folder is free
    and either no process has its PID or the folder is older than 10 s (another process
    has its PID now); where locks are unavailable, when no process has its PID.
    """
    for d in out.glob(f"{prefix}*"):
        pid = d.name[len(prefix):].split("-", 1)[0]
        if d.is_dir() and not d.is_symlink() and pid.isdigit() and _staging_is_stale(d, int(pid)):
            shutil.rmtree(d, ignore_errors=True)


class TerminationSignals:
    """While active (main thread only), SIGTERM and SIGHUP raise SystemExit(128 + signal)
    instead of killing the process, so that ``finally`` blocks remove temporary files; and
    every signal it handles (SIGINT too, which still raises KeyboardInterrupt) is recorded,
    so that it is raised again (:meth:`raise_if_received`) even when the code it interrupted
    lost its exception.

    Third-party native code can lose a Ctrl-C: the exception that a signal handler raises in
    a Python function called from C is that function's error, and C code that tries other
    ways on an error turns it into one of its own (pybind11's argument conversion in
    matplotlib's ``_path.affine_transform``: a KeyboardInterrupt raised in the ``__array__``
    of a ``Bbox`` becomes ``TypeError: incompatible function arguments``), which a caller
    that tolerates failures (one figure of :func:`pipeflow.paper.reproduce.reproduce`) then
    takes for an ordinary error. The block therefore never ends normally, nor with another
    exception, after a signal: leaving it raises the signal's exception (chained to the
    exception it replaces), and :meth:`raise_if_received` (called by the code that commits
    work, e.g. :meth:`StagedFolder.publish`) raises it at once.

    A handler set by the program (anything but the default; for SIGINT, anything but
    :func:`signal.default_int_handler`) is left alone, and SIGINT ignored stays ignored.
    """

    #: The active instances, innermost last (:func:`raise_if_signalled`).
    _active: ClassVar[list[TerminationSignals]] = []

    def __enter__(self) -> TerminationSignals:
        import signal
        import threading

        self.saved: dict[int, Any] = {}
        self.received: int | None = None
        self.main = threading.current_thread() is threading.main_thread()
        if not self.main:
            return self
        for name in ("SIGINT", "SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is None:
                continue
            default = signal.default_int_handler if sig == signal.SIGINT else signal.SIG_DFL
            try:
                if signal.getsignal(sig) is default:
                    self.saved[sig] = signal.signal(sig, self._record)
            except (OSError, ValueError):
                pass
        TerminationSignals._active.append(self)
        return self

    @staticmethod
    def _exception(signum: int) -> BaseException:
        """What signal `signum` raises: KeyboardInterrupt for SIGINT, else SystemExit(128 + signum)."""
        import signal

        return KeyboardInterrupt() if signum == signal.SIGINT else SystemExit(128 + signum)

    def _record(self, signum: int, frame: Any) -> None:
        if self.received is None:
            self.received = signum
        raise self._exception(signum)

    def _signal(self) -> int | None:
        """The first signal received while this one is active (by it, or by an enclosing one
        whose handlers stay installed), or None; always None off the main thread, which
        receives no signal."""
        if not self.main:
            return None
        for guard in (self, *TerminationSignals._active):
            if guard.received is not None:
                return guard.received
        return None

    def raise_if_received(self) -> None:
        """Raise the exception of the first signal received while active (KeyboardInterrupt
        for SIGINT, SystemExit(128 + signal) for SIGTERM and SIGHUP), whatever the code it
        interrupted did with it; nothing if none was."""
        signum = self._signal()
        if signum is not None:
            raise self._exception(signum)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: Any) -> Literal[False]:
        import signal

        signum = self._signal()
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
        if self in TerminationSignals._active:
            TerminationSignals._active.remove(self)
        if signum is not None and not isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise self._exception(signum) from exc
        return False


def raise_if_signalled() -> None:
    """Raise the exception of a signal that the innermost active :class:`TerminationSignals`
    received (KeyboardInterrupt for Ctrl-C), if any: for code that tolerates errors (``except
    Exception``), whose exception may be a Ctrl-C that native code turned into another one.
    Nothing off the main thread."""
    import threading

    if TerminationSignals._active and threading.current_thread() is threading.main_thread():
        TerminationSignals._active[-1].raise_if_received()


@dataclass(frozen=True)
class StagedFolder:
    """The output folder of :func:`staged_folder` and its hidden staging folder.

    Attributes
    ----------
    out : pathlib.Path
        The output folder.
    staging : pathlib.Path
        Where the files are made (inside `out`, so that a rename moves them).
    """

    out: Path
    staging: Path
    signals: TerminationSignals | None = None

    def path(self, name: str) -> Path:
        """Where to make the file `name` (a bare file name): inside the staging folder."""
        return self.staging / name

    def publish(self, *names: str) -> None:
        """Move the complete staged files `names` into the output folder, in this order, each
        atomically (:func:`publish`: fsynced, keeping the permissions of the file it replaces).

        Nothing is moved after a signal (:meth:`TerminationSignals.raise_if_received`): a
        Ctrl-C that the code before lost still raises KeyboardInterrupt here."""
        for name in names:
            if self.signals is not None:
                self.signals.raise_if_received()
            publish(self.staging / name, self.out / name)


def _output_folder(out_dir: str | os.PathLike[str], name: str) -> tuple[Path, str]:
    if not isinstance(out_dir, (str, os.PathLike)):
        raise TypeError(f"`{name}` = {out_dir!r} is invalid: expected a folder path")
    raw = os.fsdecode(os.fspath(out_dir))
    if raw == "":
        raise ValueError(f"`{name}` = '' is invalid: expected a folder name (\".\" for the current folder)")
    out = Path(raw)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "exists and is not a folder", raw)
    out.mkdir(parents=True, exist_ok=True)
    return out, raw


@contextlib.contextmanager
def staged_folder(out_dir: str | os.PathLike[str], files: Sequence[str], *, prefix: str,
                  name: str = "out_dir") -> Iterator[StagedFolder]:
    """A staging folder inside `out_dir` for files that are published together.

    Before the block runs, `out_dir` is created if missing, the stale staging folders of
    dead processes are removed, every file of `files` that will be replaced is checked (none
    may be a folder) and the staging folder ``<prefix><pid>-<random>`` is created: a folder
    that cannot be written fails now, naming `out_dir`. The block makes its files in
    :meth:`StagedFolder.path` and moves them in with :meth:`StagedFolder.publish`. Whatever
    the block does not publish is removed with the staging folder when it ends, however it
    ends; SIGTERM and SIGHUP raise :class:`SystemExit` meanwhile, and a signal (Ctrl-C too)
    always ends the block with its exception and publishes nothing more, even when the code
    it interrupted lost that exception (:class:`TerminationSignals`).

    Parameters
    ----------
    out_dir : str or os.PathLike
        The output folder.
    files : sequence of str
        The file names the block may publish.
    prefix : str
        Start of the staging folder's name (hidden: it should begin with ``"."``).
    name : str, default "out_dir"
        The argument's name in error messages.

    Yields
    ------
    StagedFolder
        The output and staging folders.

    Raises
    ------
    TypeError
        `out_dir` is not a path.
    ValueError
        `out_dir` is empty.
    NotADirectoryError
        `out_dir` exists and is not a folder.
    OSError
        A file of `files` is a folder, or `out_dir` cannot be created or written (the error
        names `out_dir` or the file).
    """
    out, raw = _output_folder(out_dir, name)
    remove_stale_staging(out, prefix)
    for file in files:
        resolve_target(out / file, name)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f"{prefix}{os.getpid()}-", dir=out))
    except OSError as exc:
        raise type(exc)(exc.errno, f"cannot write in the output folder: {exc.strerror}", raw) from None
    lock = _lock_staging(staging)  # released by the system if this process is killed
    try:
        with TerminationSignals() as signals:
            yield StagedFolder(out, staging, signals)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if lock is not None:
            os.close(lock)
