"""Running a call as root and as an unprivileged user (tests of permission rules).

CI runs the tests as root, where ``os.access`` says yes to every file: a rule about
permissions must be seen to hold for both. :func:`unprivileged` runs a function in a forked
child that has dropped to user and group ``nobody`` (65534) first, when the tests run as root
(and as the current user otherwise): the interpreter and the modules already imported are
used as they are (the virtual environment's interpreter may live where ``nobody`` cannot
read, as under /root), so import what the call needs before.
"""

from __future__ import annotations

import contextlib
import io
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any, Callable

NOBODY = 65534


def is_root() -> bool:
    return os.geteuid() == 0


def unprivileged(function: Callable[[], Any]) -> Any:
    """``function()`` in a child process as user nobody (when root); its return value, or its
    exception raised again here (as a RuntimeError naming it when it does not pickle)."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        try:
            os.close(read)
            if is_root():
                os.setgroups([])
                os.setgid(NOBODY)
                os.setuid(NOBODY)
            try:
                outcome = ("value", function())
            except BaseException as err:  # noqa: BLE001 -- sent to the parent
                outcome = ("error", err)
            try:
                data = pickle.dumps(outcome)
            except Exception:  # noqa: BLE001
                data = pickle.dumps(("error", RuntimeError(repr(outcome[1]))))
            with os.fdopen(write, "wb") as stream:
                stream.write(data)
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as stream:
        data = stream.read()
    os.waitpid(pid, 0)
    kind, value = pickle.loads(data)
    if kind == "error":
        raise value
    return value


def main_output(main: Callable[[list[str]], int], argv: list[str]) -> tuple[int, str]:
    """``main(argv)``'s exit status and stderr (for calls in a child of :func:`unprivileged`)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue()


@contextlib.contextmanager
def shared_folder() -> Any:
    """A new folder every user may write (pytest's tmp_path is root's alone), removed after."""
    folder = Path(tempfile.mkdtemp(prefix="limit-check-shared-"))
    os.chmod(folder, 0o777)
    try:
        yield folder
    finally:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)
