"""Safe outputs: every file the toolkit writes appears complete or not at all, and never over
one of the run's inputs. One mechanism for every command (check, plan, batch, size, and any
added later) and every writer of the library.

* :class:`Outputs` -- the outputs of one run as one transaction. Declared when it is made
  (``Outputs([Output("--csv", path), ...], inputs)``), every output path is validated before any
  work (:func:`check_outputs`); :meth:`Outputs.refuse` refuses the inputs known only later (a
  robot's files, once it is loaded). Each writer writes to a path :meth:`Outputs.stage`
  reserves in a staging folder beside its target (or to the text stream of
  :meth:`Outputs.text`, for rows written as they arrive), and :meth:`Outputs.commit` renames
  them all into place only after every one is complete (an existing target is kept as a hard
  link until all renames succeeded, and put back if one fails); leaving the ``with`` block
  without a commit removes every staged file.
* :func:`atomic_file` -- what every writer uses (the export, the plots, the motion page): a file
  object on a new temporary file in the target's own directory (``.<name>.<random>.partial``,
  created exclusively, mode 0666 minus the umask, or the mode of the file it replaces). When the
  ``with`` block ends normally the file is flushed, fsynced and renamed over the target
  (``os.replace``, atomic on POSIX); on any exception -- a full disk, a file-size limit
  (``EFBIG``), a KeyboardInterrupt -- it is removed and an existing target keeps its contents.
  A target that is a symbolic link is written through it: the link stays, the file it points
  to is replaced.
* :func:`check_outputs` -- the rule for every output path: its suffix, that its directory exists
  and is writable, that it is not a directory, another non-regular file (a FIFO, a device) or a
  read-only file (by its permission bits: also when root runs the command), and that it is
  neither one of the run's inputs nor another output of the same run (``-``, standard output,
  at most once); :func:`same_file` compares paths after resolving links and ``..``, and
  existing files by device and inode (hard links).
* Staging entries (``.<name>.<random>.partial...``, ``.previous``) are locked (``flock``) while
  their run lives. A run killed outright (SIGKILL, a power cut) leaves them behind: the next
  run that writes the same output removes those no live run holds, and no command takes them
  for inputs (:func:`is_staging`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import stat
import sys
from pathlib import Path
from typing import IO, Any, Callable, Iterable, Iterator, Mapping, NamedTuple, Sequence

from .._validate import InputError

try:
    import fcntl
except ImportError:  # no flock (Windows): stale staging entries are not swept
    fcntl = None  # type: ignore[assignment]

__all__ = ["Output", "Outputs", "STDOUT", "atomic_file", "check_output", "check_outputs", "file_inputs",
           "is_staging", "refuse_inputs", "same_file"]

STDOUT = "-"  # the path that means standard output, for the outputs that allow it
_PARTIAL, _PREVIOUS = ".partial", ".previous"
_STAGING = re.compile(r"\..+\.[0-9a-f]{12}\.(partial|previous)(\..*)?")


class Output(NamedTuple):
    """One output of a command: the option that names it (``what``, e.g. "--export"), its
    ``path`` (None: not asked for), the ``suffixes`` it may end in (empty: any) and whether
    ``-`` (standard output) is allowed."""

    what: str
    path: str | os.PathLike | None
    suffixes: tuple[str, ...] = ()
    stdout: bool = False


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


def is_staging(name: str | os.PathLike) -> bool:
    """Whether a file name is one of the staging entries this module makes beside a target
    (``.<name>.<random>.partial...``, ``.<name>.<random>.previous``): never an input."""
    return _STAGING.fullmatch(Path(name).name) is not None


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


def _pairs(inputs: Mapping[str, Any] | Iterable[tuple[str, Any]]) -> list[tuple[str, Any]]:
    return list(inputs.items() if isinstance(inputs, Mapping) else inputs)


def refuse_inputs(path: str | os.PathLike, inputs: Mapping[str, Any] | Iterable[tuple[str, Any]],
                  what: str) -> None:
    """Raise :class:`InputError` if output ``path`` is one of ``inputs`` ({label: path}, or
    (label, path) pairs: a command with many input files)."""
    for label, source in _pairs(inputs):
        if source is not None and same_file(path, source):
            raise InputError(f"{what} '{path}' is the {label} '{source}' (the same file): an output "
                             f"never overwrites an input; choose another path")


def _read_only(path: str | os.PathLike, mode: int) -> bool:
    """No write permission: for this user (os.access), or for anyone (the permission bits: root
    passes os.access for every file, and a rename would replace a read-only one)."""
    return not os.access(path, os.W_OK) or not mode & 0o222


def check_output(path: str | os.PathLike, what: str) -> Path:
    """Validate one output path (``what`` names it in messages, e.g. "--export"): its
    directory exists and is writable (else FileNotFoundError, PermissionError), and the path
    is not a directory (IsADirectoryError), another non-regular file (InputError) or a
    read-only file (PermissionError; read-only by its permission bits whoever runs the
    command, root included). Returns the path the file will be written to (symbolic links
    resolved)."""
    target = Path(os.path.realpath(path))
    directory = target.parent
    if not directory.is_dir():
        raise FileNotFoundError(f"cannot write {what} '{path}': directory '{directory}' does not exist")
    if _read_only(directory, os.stat(directory).st_mode) or not os.access(directory, os.X_OK):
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
    if _read_only(target, mode):  # a rename could replace it: keep read-only files
        raise PermissionError(f"cannot write {what} '{path}': the file is read-only")
    return target


def check_outputs(outputs: Sequence[Output | tuple], inputs: Mapping[str, Any] | Iterable[tuple[str, Any]]
                  ) -> list[Output]:
    """Validate a run's outputs before any work: each :class:`Output` (or tuple (what, path,
    suffixes)) with a path its suffix and :func:`check_output`, none one of ``inputs``
    ({label: path} or (label, path) pairs), no two the same file (nor standard output twice).
    Returns the outputs asked for."""
    given = [Output(*o) for o in outputs if o[1] is not None and str(o[1]) != ""]
    inputs = _pairs(inputs)
    for what, path, suffixes, stdout in given:
        if str(path) == STDOUT and stdout:
            continue
        if suffixes and Path(path).suffix.lower() not in suffixes:
            raise InputError(f"{what} file '{path}' must end in {' or '.join(suffixes)}")
    for k, (what, path, _, stdout) in enumerate(given):
        if str(path) == STDOUT and stdout:
            clash = [other for other, other_path, _, _ in given[:k] if str(other_path) == STDOUT]
            if clash:
                raise InputError(f"{clash[0]} and {what} both print to standard output ('-'): "
                                 f"give one of them a file")
            continue
        check_output(path, what)
        refuse_inputs(path, inputs, what)
        for other, other_path, _, other_stdout in given[:k]:
            if not (str(other_path) == STDOUT and other_stdout) and same_file(path, other_path):
                raise InputError(f"{other} '{other_path}' and {what} '{path}' are the same file: give "
                                 f"each output its own path")
    return given


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "a special file"


# ---------------------------------------------------------------------------------------
# staging entries: locked while their run lives, swept when it is gone


def _lock(descriptor: int) -> bool:
    """Take the exclusive lock of an open entry without waiting: False if a live run holds it."""
    if fcntl is None:
        return True
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:  # held (EWOULDBLOCK), or a file system without locks: cannot tell, keep it
        return False
    return True


def _sweep(target: Path) -> None:
    """Remove the staging entries of ``target`` that a killed run left: those whose lock can be
    taken (no live run holds them). Symbolic links and special files are left alone."""
    if fcntl is None:
        return
    prefix = f".{target.name}."
    with contextlib.suppress(OSError):
        for entry in os.scandir(target.parent):
            if not (entry.name.startswith(prefix) and is_staging(entry.name)):
                continue
            with contextlib.suppress(OSError):
                if not (entry.is_file(follow_symlinks=False) or entry.is_dir(follow_symlinks=False)):
                    continue
                descriptor = os.open(entry.path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
                try:
                    if _lock(descriptor):
                        if entry.is_dir(follow_symlinks=False):
                            shutil.rmtree(entry.path, ignore_errors=True)
                        else:
                            os.unlink(entry.path)
                finally:
                    os.close(descriptor)


def _reserve(target: Path, tag: str) -> tuple[Path, int]:
    """A new, empty, locked file ``.<name>.<random><tag>`` beside ``target``, created
    exclusively (mode 0666 minus the umask), after the stale staging entries of ``target``
    are swept; returns its path and an open descriptor (which holds the lock)."""
    _sweep(target)
    while True:
        candidate = target.with_name(f".{target.name}.{os.urandom(6).hex()}{tag}")
        try:
            descriptor = os.open(candidate, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        _lock(descriptor)
        return candidate, descriptor


def _staging_folder(target: Path) -> tuple[Path, int]:
    """A new, locked folder ``.<name>.<random>.partial`` beside ``target`` (after the sweep);
    returns its path and the descriptor that holds the lock."""
    _sweep(target)
    while True:
        candidate = target.with_name(f".{target.name}.{os.urandom(6).hex()}{_PARTIAL}")
        try:
            os.mkdir(candidate)
        except FileExistsError:
            continue
        descriptor = os.open(candidate, os.O_RDONLY)
        _lock(descriptor)
        return candidate, descriptor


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
            with contextlib.suppress(OSError):  # replacing a file keeps its permissions
                os.chmod(partial, stat.S_IMODE(os.stat(target).st_mode))
            os.replace(partial, target)  # while the lock is held
            stream.close()
        except OSError as err:
            raise _write_error(err, what, path) from None
        finally:
            if not stream.closed:  # after a failure: closing flushes again, and fails again
                with contextlib.suppress(OSError):
                    stream.close()
        _sync_directory(target.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(partial)  # gone after a successful rename; else the partial file


class Outputs:
    """The outputs of one run, declared and checked before any work, written all or none::

        outputs = Outputs([Output("--export", args.export, (".csv", ".npz")),
                           Output("--json", args.json, stdout=True)], {"trajectory file": path})
        outputs.refuse(file_inputs(robot))                  # inputs known later, still before work
        with outputs:
            export_feedforward(outputs.stage(args.export), ...)   # a writer: a staged path
            stream = outputs.text(args.json, "--json")             # rows as they arrive
            outputs.commit()                                       # all renamed into place

    Without :meth:`commit` (an exception, a KeyboardInterrupt) no target is touched and no
    staged file is left behind (see the module docstring)."""

    def __init__(self, declared: Sequence[Output | tuple] = (),
                 inputs: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> None:
        try:
            self.declared = check_outputs(declared, inputs)
        except OSError as err:  # a path that cannot be written is bad input for a command
            raise InputError(str(err)) from None
        self._staged: list[tuple[Path, Path, int]] = []  # (target, staged file, lock of its folder)
        self._streams: list[IO[str]] = []

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, *_: Any) -> None:
        self.discard()

    def refuse(self, inputs: Mapping[str, Any] | Iterable[tuple[str, Any]]) -> None:
        """Refuse every declared output that is one of ``inputs`` (those known only after the
        declaration, e.g. ``file_inputs(robot)``)."""
        for what, path, _, stdout in self.declared:
            if not (stdout and str(path) == STDOUT):
                refuse_inputs(path, inputs, what)

    def stage(self, path: str | os.PathLike) -> Path:
        """A new path, with the target's own name, in a staging folder beside ``path``, for a
        writer to write; it becomes ``path`` on :meth:`commit`."""
        target = Path(os.path.realpath(path))
        folder, descriptor = _staging_folder(target)
        self._staged.append((target, folder / target.name, descriptor))
        return folder / target.name

    def write(self, path: str | os.PathLike, what: str, writer: Callable[[Path], Any]) -> Any:
        """``writer(staged)`` with ``staged`` = :meth:`stage` (``path``); an OSError is raised
        as one that names ``what`` and ``path``, not the staged file. Returns what the writer
        returns."""
        staged = self.stage(path)
        try:
            return writer(staged)
        except OSError as err:
            raise _write_error(err, what, path) from None

    def text(self, path: str | os.PathLike, what: str) -> IO[str]:
        """A text stream (UTF-8, no newline translation) on :meth:`stage` (``path``) for rows
        written as they arrive; standard output for ``-``. It is flushed, fsynced and closed
        by :meth:`commit`."""
        if str(path) == STDOUT:
            return sys.stdout
        staged = self.stage(path)
        try:
            stream = open(staged, "w", encoding="utf-8", newline="")
        except OSError as err:
            raise _write_error(err, what, path) from None
        self._streams.append(stream)
        return stream

    def discard(self) -> None:
        """Remove every staged file not committed."""
        for stream in self._streams:
            with contextlib.suppress(OSError):
                stream.close()
        self._streams.clear()
        while self._staged:
            _, staged, descriptor = self._staged.pop()
            shutil.rmtree(staged.parent, ignore_errors=True)
            os.close(descriptor)

    def commit(self) -> None:
        """Rename every staged file over its target. Existing targets are kept as hard links
        until all renames succeeded; if one fails the earlier ones are undone."""
        for stream in self._streams:
            stream.flush()
            os.fsync(stream.fileno())
            stream.close()
        self._streams.clear()
        done: list[tuple[Path, Path | None, int | None]] = []  # (target, previous contents, its lock)
        try:
            for target, staged, _ in self._staged:
                previous, lock = _keep(target)
                if previous is not None:  # the replaced file's permissions stay
                    with contextlib.suppress(OSError):
                        os.chmod(staged, stat.S_IMODE(os.stat(previous).st_mode))
                try:
                    os.replace(staged, target)
                except BaseException:
                    if previous is not None:
                        os.unlink(previous)
                        os.close(lock)
                    raise
                done.append((target, previous, lock))
        except BaseException:
            for target, previous, _ in reversed(done):
                with contextlib.suppress(OSError):
                    if previous is None:
                        os.unlink(target)
                    else:
                        os.replace(previous, target)
            raise
        finally:
            for _, previous, lock in done:
                if previous is not None:
                    with contextlib.suppress(FileNotFoundError):
                        os.unlink(previous)
                    os.close(lock)
            self.discard()
        for directory in {target.parent for target, _, _ in done}:
            _sync_directory(directory)


def _keep(target: Path) -> tuple[Path | None, int | None]:
    """A locked hard link to the existing ``target`` (None if there is none or the file system
    does not allow it), so that a failed commit can put it back; and the descriptor of its lock."""
    if not target.exists():
        return None, None
    while True:
        link = target.with_name(f".{target.name}.{os.urandom(6).hex()}{_PREVIOUS}")
        try:
            os.link(target, link)
        except FileExistsError:
            continue
        except OSError:
            return None, None
        descriptor = os.open(link, os.O_RDONLY | os.O_NONBLOCK)
        _lock(descriptor)
        return link, descriptor
