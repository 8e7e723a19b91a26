"""Safe outputs: every file the toolkit writes appears complete or not at all, and never over
one of the run's inputs.

* :func:`atomic_file` -- what every writer uses (the export, the plots, the motion page): a file
  object on a new temporary file in the target's own directory (``.<name>.<random>.partial``,
  created exclusively, mode 0666 minus the umask, or the mode of the file it replaces). When the
  ``with`` block ends normally the file is flushed, fsynced and renamed over the target
  (``os.replace``, atomic on POSIX); on any exception -- a full disk, a file-size limit
  (``EFBIG``), a KeyboardInterrupt -- it is removed and an existing target keeps its contents.
  A target that is a symbolic link is written through it: the link stays, the file it points
  to is replaced.
* :class:`Outputs` -- the outputs of one command-line run as one transaction: each writer writes
  (atomically) to a path :meth:`Outputs.stage` reserves beside its target, and
  :meth:`Outputs.commit` renames them all into place only after every one is complete (an
  existing target is kept as a hard link until all renames succeeded, and put back if one
  fails); leaving the ``with`` block without a commit removes every staged file.
* :func:`check_outputs` -- every output path validated before any work: its suffix, that its
  directory exists and is writable, that it is not a directory or another non-regular file
  (a FIFO, a device), and that it is neither one of the run's inputs nor another output of the
  same run; :func:`same_file` compares paths after resolving links and ``..``, and existing
  files by device and inode (hard links).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import stat
from pathlib import Path
from typing import IO, Any, Callable, Iterator, Mapping, Sequence

from .._validate import InputError

__all__ = ["Outputs", "atomic_file", "check_output", "check_outputs", "file_inputs", "refuse_inputs",
           "same_file"]

_PARTIAL = ".partial"


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Whether ``a`` and ``b`` name the same file: equal after resolving symbolic links and
    ``..`` (``os.path.realpath``), or, where both exist, the same device and inode (hard links,
    case-insensitive file systems)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        sa, sb = os.stat(a), os.stat(b)
    except (OSError, ValueError):
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def file_inputs(robot: Any = None, trajectory: Any = None) -> dict[str, Path]:
    """The files a result was read from: the robot's YAML (``source``) and URDF/SDF
    (``description``), a sampled trajectory's file (``source``)."""
    found = {}
    for label, owner, attribute in (("robot file", robot, "source"),
                                    ("robot description", robot, "description"),
                                    ("trajectory file", trajectory, "source")):
        value = getattr(owner, attribute, None) if owner is not None else None
        if isinstance(value, (str, os.PathLike)) and str(value):
            found[label] = Path(value)
    return found


def refuse_inputs(path: str | os.PathLike, inputs: Mapping[str, Any], what: str) -> None:
    """Raise :class:`InputError` if output ``path`` is one of ``inputs`` ({label: path})."""
    for label, source in inputs.items():
        if source is not None and same_file(path, source):
            raise InputError(f"{what} '{path}' is the {label} '{source}' (the same file): an output "
                             f"never overwrites an input; choose another path")


def check_output(path: str | os.PathLike, what: str) -> Path:
    """Validate one output path (``what`` names it in messages, e.g. "--export"): its
    directory exists and is writable (else FileNotFoundError, PermissionError), and the path
    is not a directory (IsADirectoryError), another non-regular file (InputError) or a
    read-only file (PermissionError). Returns
    the path the file will be written to (symbolic links resolved)."""
    target = Path(os.path.realpath(path))
    directory = target.parent
    if not directory.is_dir():
        raise FileNotFoundError(f"cannot write {what} '{path}': directory '{directory}' does not exist")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise PermissionError(f"cannot write {what} '{path}': directory '{directory}' is not writable")
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    except OSError as err:
        raise OSError(f"cannot write {what} '{path}': {err.strerror or err}") from None
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(f"cannot write {what} '{path}': it is a directory")
    if not stat.S_ISREG(mode):
        raise InputError(f"{what} '{path}' exists and is not a regular file ({_kind(mode)}); outputs "
                         f"are written as new files and renamed into place: choose another path")
    if not os.access(target, os.W_OK):  # a rename could replace it: keep read-only files
        raise PermissionError(f"cannot write {what} '{path}': the file is read-only")
    return target


def check_outputs(outputs: Sequence[tuple[str, Any, Sequence[str]]], inputs: Mapping[str, Any]) -> None:
    """Validate a run's outputs [(what, path or None, suffixes)] before any work: the suffix,
    :func:`check_output`, not one of ``inputs`` ({label: path}), no two the same file."""
    given = [(what, path, suffixes) for what, path, suffixes in outputs if path]
    for what, path, suffixes in given:
        if Path(path).suffix.lower() not in suffixes:
            raise InputError(f"{what} file '{path}' must end in {' or '.join(suffixes)}")
    for k, (what, path, _) in enumerate(given):
        check_output(path, what)
        refuse_inputs(path, inputs, what)
        for other, other_path, _ in given[:k]:
            if same_file(path, other_path):
                raise InputError(f"{other} '{other_path}' and {what} '{path}' are the same file: give "
                                 f"each output its own path")


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "a special file"


def _reserve(target: Path, tag: str, suffix: str = "") -> tuple[Path, int]:
    """A new, empty file ``.<name>.<random><tag><suffix>`` beside ``target``, created
    exclusively (mode 0666 minus the umask); returns its path and an open descriptor."""
    while True:
        candidate = target.with_name(f".{target.name}.{secrets.token_hex(6)}{tag}{suffix}")
        try:
            return candidate, os.open(candidate, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue


def _sync_directory(directory: Path) -> None:
    """Make a rename in ``directory`` durable (best effort: not every system allows it)."""
    with contextlib.suppress(OSError):
        descriptor = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(descriptor)
        finally:
            os.close(descriptor)


def _write_error(err: OSError, what: str, path: Any) -> OSError:
    """``err`` as an OSError whose message names the file (errno kept)."""
    reason = err.strerror or (os.strerror(err.errno) if err.errno else str(err) or type(err).__name__)
    if err.errno == errno.EFBIG:
        reason += " (the file-size limit, ulimit -f, is reached)"
    wrapped = OSError(f"cannot write {what} '{path}': {reason}")
    wrapped.errno = err.errno
    return wrapped


@contextlib.contextmanager
def atomic_file(path: str | os.PathLike, mode: str = "wb", *, what: str = "output file",
                encoding: str | None = None, newline: str | None = None) -> Iterator[IO[Any]]:
    """A file object that becomes ``path`` only when the ``with`` block completes (see the
    module docstring); ``mode`` "wb" or "w" (text: ``encoding``, ``newline``). An OSError while
    writing is raised as an OSError naming ``what`` and ``path``."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_file writes new files: mode 'w' or 'wb', not {mode!r}")
    target = Path(os.path.realpath(path))
    try:
        partial, descriptor = _reserve(target, _PARTIAL)
    except OSError as err:
        raise _write_error(err, what, path) from None
    try:
        stream = os.fdopen(descriptor, mode, encoding=encoding if mode == "w" else None,
                           newline=newline if mode == "w" else None)
        try:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
            stream.close()
        except OSError as err:
            raise _write_error(err, what, path) from None
        finally:
            if not stream.closed:  # after a failure: closing flushes again, and fails again
                with contextlib.suppress(OSError):
                    stream.close()
        with contextlib.suppress(OSError):  # replacing a file keeps its permissions
            os.chmod(partial, stat.S_IMODE(os.stat(target).st_mode))
        try:
            os.replace(partial, target)
        except OSError as err:
            raise _write_error(err, what, path) from None
        _sync_directory(target.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(partial)  # gone after a successful rename; else the partial file


class Outputs:
    """The outputs of one run, written all or none (see the module docstring)::

        with Outputs() as outputs:
            export_feedforward(outputs.stage("ff.npz"), ...)   # each writer: a staged path
            plot_report(report, outputs.stage("ff.png"))
            outputs.commit()                                   # all renamed into place

    Without :meth:`commit` (an exception, a KeyboardInterrupt) no target is touched and no
    staged file is left behind."""

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []  # (target, staged file)

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, *_: Any) -> None:
        self.discard()

    def stage(self, path: str | os.PathLike) -> Path:
        """A new file beside ``path`` (same suffix, so writers that choose the format by it
        work) for a writer to write; it becomes ``path`` on :meth:`commit`."""
        target = Path(os.path.realpath(path))
        staged, descriptor = _reserve(target, _PARTIAL, target.suffix)
        os.close(descriptor)
        self._staged.append((target, staged))
        return staged

    def write(self, path: str | os.PathLike, what: str, writer: Callable[[Path], Any]) -> Any:
        """``writer(staged)`` with ``staged`` = :meth:`stage` (``path``); an OSError is raised
        as one that names ``what`` and ``path``, not the staged file. Returns what the writer
        returns."""
        staged = self.stage(path)
        try:
            return writer(staged)
        except OSError as err:
            raise _write_error(err, what, path) from None

    def discard(self) -> None:
        """Remove every staged file not committed."""
        while self._staged:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self._staged.pop()[1])

    def commit(self) -> None:
        """Rename every staged file over its target. Existing targets are kept as hard links
        until all renames succeeded; if one fails the earlier ones are undone."""
        done: list[tuple[Path, Path | None]] = []  # (target, its previous contents or None)
        try:
            for target, staged in self._staged:
                previous = _keep(target)
                if previous is not None:  # the replaced file's permissions stay
                    with contextlib.suppress(OSError):
                        os.chmod(staged, stat.S_IMODE(os.stat(previous).st_mode))
                try:
                    os.replace(staged, target)
                except BaseException:
                    if previous is not None:
                        os.unlink(previous)
                    raise
                done.append((target, previous))
        except BaseException:
            for target, previous in reversed(done):
                with contextlib.suppress(OSError):
                    if previous is None:
                        os.unlink(target)
                    else:
                        os.replace(previous, target)
            raise
        finally:
            for _, previous in done:
                if previous is not None:
                    with contextlib.suppress(FileNotFoundError):
                        os.unlink(previous)
            self.discard()
        for directory in {target.parent for target, _ in done}:
            _sync_directory(directory)


def _keep(target: Path) -> Path | None:
    """A hard link to the existing ``target`` (None if there is none or the file system does
    not allow it), so that a failed commit can put it back."""
    if not target.exists():
        return None
    while True:
        link = target.with_name(f".{target.name}.{secrets.token_hex(6)}.previous")
        try:
            os.link(target, link)
            return link
        except FileExistsError:
            continue
        except OSError:
            return None
