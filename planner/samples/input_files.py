"""The input-file budgets: what a trajectory, waypoint or bag file must be before it is read.

Input files must be regular files (a FIFO or ``/dev/zero`` would block or never end) of at most
``MAX_INPUT_BYTES``; an NPZ/NPY file's arrays are checked from their headers before anything is
loaded (a header claiming 745 GiB, a compressed bomb), and an archive has at most
``MAX_NPZ_MEMBERS`` members. Every message names the file and the value.
"""

from __future__ import annotations

import os
import stat
import zipfile
from typing import IO

import numpy as np

from .._validate import InputError

__all__ = ["MAX_INPUT_BYTES", "MAX_NPZ_MEMBERS", "require_array_budget", "require_input_file"]

#: the largest input file read [bytes] (a CSV's size; an NPZ's or NPY's size and the sum of
#: the array sizes its headers declare): 2 GiB, 268 M float64 values, e.g. 3.6 M samples of
#: 12 joints with q and 5 derivatives. The CSV reader needs about 6 times the file's size.
MAX_INPUT_BYTES = 2 * 1024**3
#: the most members an NPZ archive may have (an export has nine)
MAX_NPZ_MEMBERS = 10_000


def require_input_file(path: str | os.PathLike, kind: str) -> int:
    """``path`` must be an existing regular file of at most MAX_INPUT_BYTES; returns its size.
    ``kind`` names it ("trajectory", "waypoint"). Nothing is opened: a FIFO or a device is
    refused as "not a regular file" (reading it could block or never end)."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise FileNotFoundError(f"{kind} file '{path}' is a symbolic link to '{os.readlink(path)}', "
                                    f"which does not exist") from None
        raise FileNotFoundError(f"{kind} file '{path}' not found") from None
    except OSError as err:
        raise OSError(f"{kind} file '{path}' cannot be read: {err.strerror or err}") from None
    if stat.S_ISDIR(info.st_mode):
        raise IsADirectoryError(f"{kind} file '{path}' is a directory")
    if not stat.S_ISREG(info.st_mode):
        what = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device" if
                stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode) else "a special file")
        raise InputError(f"{kind} file '{path}' is not a regular file ({what}); give a file on disk")
    if info.st_size > MAX_INPUT_BYTES:
        raise InputError(f"{kind} file '{path}' has {_size(info.st_size)}, more than the "
                         f"{_size(MAX_INPUT_BYTES)} an input file may have (MAX_INPUT_BYTES)")
    return int(info.st_size)


def _size(count: int) -> str:
    for unit, scale in (("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{count} bytes"


def _declared(stream: IO[bytes], label: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype an NPY header declares, read without loading the data."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(stream)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, _, dtype = fmt.read_array_header_2_0(stream)
        else:
            raise ValueError(f"NPY format version {version[0]}.{version[1]} is not supported")
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, SyntaxError) as err:
        raise InputError(f"{label}: not a readable NPY array ({err})") from None
    return tuple(int(n) for n in shape), np.dtype(dtype)


def _array_bytes(shape: tuple[int, ...], dtype: np.dtype) -> int:
    count = 1
    for n in shape:
        count *= n
    return count * dtype.itemsize


def require_array_budget(path: str | os.PathLike) -> None:
    """Read the headers of an NPZ archive's (or an NPY file's) arrays, without loading them:
    every member must be an NPY array (numpy reads any member that starts like one as an
    array, whatever its name, and hands out the others as raw bytes); arrays of Python objects
    are refused, and so are declared sizes whose sum exceeds MAX_INPUT_BYTES (a huge header, a
    compressed bomb), naming the array and its size."""
    total, members = 0, []
    try:
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as archive:
                infos = archive.infolist()
                if len(infos) > MAX_NPZ_MEMBERS:
                    raise InputError(f"{path}: an NPZ archive of {len(infos):,} members, more than the "
                                     f"{MAX_NPZ_MEMBERS:,} an input file may have")
                for info in infos:
                    key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                    with archive.open(info) as stream:
                        if stream.read(len(np.lib.format.MAGIC_PREFIX)) != np.lib.format.MAGIC_PREFIX:
                            raise InputError(f"{path}: member '{key[:80]}' is not an NPY array (raw bytes); "
                                             f"an NPZ input holds arrays only (np.savez)")
                    with archive.open(info) as stream:
                        shape, dtype = _declared(stream, f"{path}: array '{key[:80]}'")
                    members.append((key, shape, dtype, _array_bytes(shape, dtype)))
        else:
            with open(path, "rb") as stream:
                shape, dtype = _declared(stream, str(path))
            members.append(("the array", shape, dtype, _array_bytes(shape, dtype)))
    except (OSError, zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError, NotImplementedError) as err:
        if isinstance(err, InputError):
            raise
        raise InputError(f"{path}: not a readable NPZ/NPY file ({err})") from None
    for key, shape, dtype, size in members:
        if dtype.hasobject:
            raise InputError(f"{path}: array '{key[:80]}' holds Python objects; arrays must be numbers "
                             f"(joint_names: strings)")
        total += size
        if total > MAX_INPUT_BYTES:
            raise InputError(f"{path}: array '{key[:80]}' declares shape {shape} of {dtype}, {_size(size)}; "
                             f"the arrays of an input file may hold at most {_size(MAX_INPUT_BYTES)} "
                             f"(MAX_INPUT_BYTES): not loaded")
