"""Atomic file output: a temporary file in the target folder renamed into place, so a
failure never leaves a partial or corrupted file behind."""

from __future__ import annotations

import errno
import os
import re
import signal
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

if TYPE_CHECKING:
    from drakevia.errors import InputError

__all__ = ["atomic_write", "atomic_write_text", "check_output_dir", "check_output_file", "reading",
           "safe_name"]

#: The files the running command reads (``reading``): ``check_output_file`` never writes over one.
_INPUTS: list[Path] = []


def atomic_write(path: str | Path, write: Callable[[IO[Any]], object], binary: bool = False) -> Path:
    """Create ``path`` by calling ``write(file)`` on a temporary file, then renaming it.

    The file gets the usual permissions (0666 less the umask), not mkstemp's 0600. A device, FIFO
    or socket at ``path`` is refused (OSError), never replaced by the rename.
    """
    path = Path(path)
    if path.exists() and not (path.is_file() or path.is_dir()):  # the rename would replace /dev/full
        raise OSError(errno.EINVAL, "not a regular file (a device, FIFO or socket is never replaced)",
                      str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp: str | None = None
    try:
        with _sigint_deferred():  # Ctrl-C inside mkstemp left the temporary file behind, its name unknown
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        fh: IO[Any]
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8")) as fh:
            write(fh)
        mask = os.umask(0o022)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        try:
            os.replace(tmp, path)
        except OSError as exc:  # name the file asked for, not the temporary one (path is a folder, ...)
            raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold SIGINT back during the block (where the OS allows it): a Ctrl-C pressed in it takes
    effect as the block ends."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None:
        yield
        return
    before = block(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, before)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda fh: fh.write(text))


def safe_name(text: str, default: str = "kick") -> str:
    """A file name made from free text (an experiment name): letters, digits and ``-_.+'@`` stay
    (``1-a@0.3``, a re-plan at 0.3 s), anything else (``/``, ``..``, spaces, control characters)
    becomes ``_``; never empty, hidden or longer than 100 characters, so ``out / safe_name(x)``
    stays in ``out``."""
    name = re.sub(r"[^A-Za-z0-9_.+'@-]", "_", str(text))[:100].strip(".")
    return name if name and name not in (".", "..") else default


def _output_error(field: str, path: Path, why: str) -> InputError:
    from drakevia.errors import InputError

    return InputError(field, path, why)


@contextmanager
def reading(paths: Iterable[str | Path | None]) -> Iterator[None]:
    """While in the block, ``check_output_file`` refuses to write over any of the files ``paths``
    (a command's inputs: ``show plan.json --html plan.json`` replaced the plan by its HTML)."""
    saved = list(_INPUTS)
    _INPUTS[:] = [Path(p) for p in paths if p and Path(p).is_file()]
    try:
        yield
    finally:
        _INPUTS[:] = saved


def _input_at(path: Path) -> Path | None:
    """The input file (``reading``) that ``path`` is, by its inode (a link or another spelling too)."""
    for source in _INPUTS:
        try:
            if os.path.samefile(path, source):
                return source
        except OSError:  # either is gone, or path does not exist yet
            continue
    return None


def _printable(path: Path, field: str) -> None:
    """A path with a control character (a newline, an escape) is a typo or an injection: it would
    also break the one-line ``wrote PATH`` report."""
    from drakevia._coerce import has_control

    if has_control(str(path)):
        raise _output_error(field, path, "a path without control characters (newlines, tabs, escapes)")


def check_output_dir(path: str | Path, field: str = "--out") -> Path:
    """Check, before any work, that files can be created in the folder ``path`` (creating
    nothing that is not there already); raise InputError naming ``field`` if not."""
    path = Path(path)
    _printable(path, field)
    if path.exists() and not path.is_dir():
        raise _output_error(field, path, "a folder for the output files (this is a file)")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise _output_error(field, path, f"a folder that can be created ({probe} is a file)")
    try:
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".drakevia-probe-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise _output_error(field, path, f"a writable folder ({probe}: {exc.strerror or exc})") from None
    return path


def _kind(path: Path) -> str:
    """What is at ``path`` when it is neither a file nor a folder, for messages."""
    mode = path.stat().st_mode
    kinds = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
             (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))
    return next((name for test, name in kinds if test(mode)), "not a regular file")


def check_output_file(path: str | Path, field: str) -> Path:
    """Check, before any work, that the file ``path`` can be written (or replaced); a path that
    ends in a separator names a folder (``Path`` drops the separator, so the text is read)."""
    text, path = str(path), Path(path)
    _printable(path, field)
    if path.is_dir() or text.endswith(os.sep) or (os.altsep and text.endswith(os.altsep)):
        raise _output_error(field, path, "a file path (this is a folder)")
    if path.exists() and not path.is_file():  # a device, a FIFO, a socket: the rename would replace it
        raise _output_error(field, path, f"a regular file path (this is {_kind(path)})")
    source = _input_at(path)
    if source is not None:
        raise _output_error(field, path, f"a file other than the command's input {str(source)!r} "
                            "(writing there would replace what is being read)")
    if path.exists() and not os.access(path, os.W_OK):
        raise _output_error(field, path, "a file that can be replaced (it is not writable)")
    check_output_dir(path.parent if str(path.parent) else Path("."), field)
    return path
