"""The compiled kernels ahead of time: numba's kernels built into a C extension by the warm step.

A kernel file (``dynamics/kernel.py``, ``planner/trajectories/kernels.py``,
``planner/samples/spline_kernels.py``, ``planner/samples/jump_kernels.py``) decorates its
compiled functions with :func:`njit` from here, not numba's. When the file's ahead-of-time (AOT)
build is present and current, the kernels it exports are functions of that C extension (it needs
numpy only: importing it takes about a millisecond, where ``import numba`` and loading numba's
cached kernels took about 0.7 s); else every function is numba's JIT dispatcher, exactly as
``numba.njit`` gives it (its on-disk cache as before). The build is one cache more, like
numba's: invisible and always valid.

* **Built** by :func:`build`, which ``python -m planner.warm`` (run by ``make`` after the
  install) calls after running the commands with the JIT kernels: every signature the commands
  compiled is compiled again by ``numba.pycc`` (C compiler: gcc), with each function's own numba
  options (``nogil``, ``error_model``, ``fastmath``; :data:`HOLDS_GIL` would build them holding
  the GIL) for this machine's CPU, into ``__pycache__/<file>_aot_<key>`` beside the kernel
  file, with a JSON list of the exported signatures.
* **Current** when its key matches: a hash of the kernel file, of ``dynamics/taylor.py``
  (whose ``NEWTON_STEPS`` the kernels freeze), of numpy's version and of this CPU's features. An
  edited kernel file has another key: its kernels are the JIT ones until the next warm step.
* **Called** through :class:`NativeKernel`, which checks the arguments' types (dtype, dimensions,
  layout, read-only) against the signatures built; any other call goes to the JIT twin of the
  function (the kernel file run again with numba's decorator, :func:`jit_twin`), so that no call
  can reach compiled code of other types. ``ELASTIC_MOTION_JIT=1`` in the environment (or
  :func:`use_jit`) makes every kernel numba's.

numba 0.68's ``numba.pycc`` is deprecated (pyproject pins the numba versions that have it);
without it, or without a C compiler, :func:`build` reports why and the JIT kernels stay.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import json
import os
import shutil
import sys
import tempfile
import threading
import types
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["HOLDS_GIL", "NativeKernel", "build", "concurrent", "jit_twin", "njit", "native_modules", "use_jit"]

ENV = "ELASTIC_MOTION_JIT"
#: Whether the AOT functions hold the GIL while they run (built without ``nogil``). They release
#: it, as the JIT kernels do: the one abort it was blamed for (2026-12-25, a clean-clone run: the
#: GC in a kernel thread) was Drake's ``Meshcat`` destroyed off the main thread by a collection
#: that an allocation on a kernel thread started; ``compiled.split_over_threads`` pauses the
#: collector while its threads run. The recipe is in every build key.
HOLDS_GIL = False
#: hashed into every key: the file whose constants the kernels freeze (taylor.NEWTON_STEPS)
SHARED = Path(__file__).with_name("taylor.py")

_JIT_ONLY = [False]
_NATIVE: dict[str, types.ModuleType | None] = {}  # kernel module -> its AOT extension (None: JIT)
_SIGNATURES: dict[str, dict[str, list[tuple[tuple, str]]]] = {}  # kernel module -> name -> (spec, symbol)
_TWINS: dict[str, types.ModuleType] = {}
_FORCED: set[str] = set()  # kernel modules being run as JIT twins
_TWIN_LOCK = threading.Lock()  # a kernel's threads may ask for the twin at once


def use_jit(jit: bool = True) -> None:
    """Make the kernel files imported from now on use numba's JIT kernels (or not)."""
    _JIT_ONLY[0] = bool(jit)


def __getattr__(name: str) -> Any:
    if name == "literally":  # numba.literally, for a JIT kernel (resolved when numba compiles it)
        import numba
        return numba.literally
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------------------------------
# keys and files
# ---------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _cpu() -> str:
    """This CPU's feature flags (the build targets them), as /proc/cpuinfo lists them."""
    try:
        with open("/proc/cpuinfo") as info:
            return next((line for line in info if line.startswith(("flags", "Features"))), "")
    except OSError:
        import platform
        return platform.processor()


def _recipe() -> bytes:
    """How the extension is built, in its key: an extension built by another recipe (holding
    the GIL or not, :data:`HOLDS_GIL`; or before the recipe was keyed) has another key and is
    never loaded."""
    return b"aot: GIL held" if HOLDS_GIL else b"aot: nogil"


def key(source: Path) -> str:
    """The build key of a kernel file: 16 hex digits."""
    digest = hashlib.sha256()
    for part in (source.read_bytes(), SHARED.read_bytes(), np.__version__.encode(), _cpu().encode(), _recipe()):
        digest.update(hashlib.sha256(part).digest())
    return digest.hexdigest()[:16]


def _files(source: Path) -> tuple[str, Path, Path]:
    """The extension's module name, its file and its signature list, for the current key."""
    name = f"{source.stem}_aot_{key(source)}"
    folder = source.parent / "__pycache__"
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return name, folder / f"{name}{suffix}", folder / f"{name}.json"


def _load(module: str) -> types.ModuleType | None:
    """The current AOT extension of kernel module ``module`` (already importing), or None."""
    if module in _NATIVE:
        return _NATIVE[module]
    found = None
    if not (_JIT_ONLY[0] or os.environ.get(ENV, "") not in ("", "0")):
        source = Path(sys.modules[module].__file__)
        name, library, listing = _files(source)
        if library.exists() and listing.exists():
            try:
                spec = importlib.util.spec_from_file_location(name, library)
                found = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(found)
                signatures = json.loads(listing.read_text())["functions"]
                _SIGNATURES[module] = {fn: [(_parse(types_), symbol) for types_, symbol in entries]
                                       for fn, entries in signatures.items()}
            except (ImportError, OSError, ValueError, KeyError, TypeError):  # a damaged build: JIT
                found = None
            else:
                sys.modules[name] = found
    _NATIVE[module] = found
    return found


def concurrent() -> bool:
    """Whether the kernels may run on several threads at once: always while the AOT build
    releases the GIL as numba's JIT kernels do; with :data:`HOLDS_GIL`, only while no AOT
    extension is in use."""
    return not (HOLDS_GIL and any(_NATIVE.values()))


def native_modules() -> dict[str, str]:
    """The kernel modules imported so far that use an AOT extension: module -> extension name."""
    return {module: native.__name__ for module, native in _NATIVE.items() if native is not None}


# ---------------------------------------------------------------------------------------------
# argument types: numba's typeof, spelled without numba
# ---------------------------------------------------------------------------------------------


def _spec(value: Any) -> Any:
    """An argument's type as numba would type it: arrays (dtype, ndim, layout, read-only),
    scalars by their numpy dtype, tuples element by element."""
    if isinstance(value, np.ndarray):
        flags = value.flags
        layout = "C" if flags.c_contiguous else "F" if flags.f_contiguous else "A"
        return (value.dtype.str, value.ndim, layout, not flags.writeable)
    if isinstance(value, tuple):
        return tuple(_spec(item) for item in value)
    if isinstance(value, (bool, np.bool_)):
        return "|b1"
    return np.asarray(value).dtype.str if isinstance(value, (int, float, np.number)) else type(value).__name__


def _parse(spec: Any) -> Any:
    """A spec read back from JSON (lists) as :func:`_spec` gives it (tuples)."""
    if isinstance(spec, dict):
        return (spec["dtype"], spec["ndim"], spec["layout"], spec["readonly"])
    if isinstance(spec, list):
        return tuple(_parse(item) for item in spec)
    return spec


def _numba_spec(ty: Any) -> Any:
    """The JSON form of :func:`_spec` for a numba type (None: one the extension cannot take)."""
    from numba.core import types as nt
    if isinstance(ty, nt.Literal) or isinstance(ty, nt.Omitted):
        return None
    if isinstance(ty, nt.Array):
        return {"dtype": np.dtype(str(ty.dtype)).str, "ndim": ty.ndim, "layout": ty.layout,
                "readonly": not ty.mutable}
    if isinstance(ty, nt.BaseTuple):
        items = [_numba_spec(item) for item in ty.types]
        return None if any(item is None for item in items) else items
    if isinstance(ty, (nt.Boolean, nt.Integer, nt.Float)):
        return np.dtype(str(ty)).str
    return None


# ---------------------------------------------------------------------------------------------
# the decorator and the AOT function
# ---------------------------------------------------------------------------------------------


class NativeKernel:
    """A kernel of an AOT extension: called with the argument types it was built for, the
    compiled function; with any others, the JIT twin's (``jit``)."""

    def __init__(self, function: Callable, entries: list[tuple[tuple, Callable]]) -> None:
        self.py_func, self._entries, self._jit = function, entries, None
        self.__name__, self.__doc__ = function.__name__, function.__doc__

    def __call__(self, *args):
        if self._entries:
            spec = tuple(_spec(value) for value in args)
            for types_, compiled in self._entries:
                if types_ == spec:
                    return compiled(*args)
        return (self._jit or self.jit)(*args)

    @property
    def jit(self) -> Callable:
        """numba's JIT dispatcher of this function (compiled, or loaded from numba's cache, now)."""
        if self._jit is None:
            self._jit = getattr(jit_twin(self.py_func.__module__), self.__name__)
        return self._jit

    def __repr__(self) -> str:
        return f"NativeKernel({self.__name__}, {len(self._entries)} signatures)"


def njit(**options) -> Callable[[Callable], Any]:
    """``numba.njit(**options)`` for a kernel file: the AOT function where the file's build is
    current and has it, else numba's dispatcher (numba is imported only then)."""
    def decorate(function: Callable) -> Any:
        module = function.__module__
        native = None if module in _FORCED else _load(module)
        if native is None:
            import numba
            return numba.njit(**options)(function)
        entries = [(spec, getattr(native, symbol)) for spec, symbol in
                   _SIGNATURES[module].get(function.__name__, [])]
        return NativeKernel(function, entries)
    return decorate


def jit_twin(module: str) -> types.ModuleType:
    """Kernel module ``module`` run once more with numba's JIT decorator (its functions have the
    same module name and file, so numba's on-disk cache serves them): the fallback of a
    :class:`NativeKernel`, and the reference the AOT build is tested against."""
    original = sys.modules[module]
    if _NATIVE.get(module) is None:  # the module is the JIT one already
        return original
    with _TWIN_LOCK:
        twin = _TWINS.get(module)
        if twin is None:
            twin = types.ModuleType(module, original.__doc__)
            twin.__file__, twin.__package__ = original.__file__, original.__package__
            code = compile(Path(original.__file__).read_text(), original.__file__, "exec")
            _FORCED.add(module)
            try:
                exec(code, vars(twin))
            finally:
                _FORCED.discard(module)
            _TWINS[module] = twin
    return twin


# ---------------------------------------------------------------------------------------------
# the build
# ---------------------------------------------------------------------------------------------


def _compile_with_own_options(dispatchers: dict) -> Callable:
    """pycc's ``compile_extra`` with each function's numba options (pycc compiles every export
    with default flags: Python's error model, no ``fastmath``, the GIL held); without ``nogil``
    where :data:`HOLDS_GIL`."""
    from numba.pycc import compiler as pycc_compiler
    original = pycc_compiler.compile_extra

    def compile_extra(typing, target, function, args, return_type, flags, **kwargs):
        dispatcher = dispatchers[function]
        options = {name: value for name, value in dispatcher.targetoptions.items()
                   if not (HOLDS_GIL and name == "nogil")}
        flags = dispatcher.targetdescr.options.parse_as_flags(flags.copy(), options)
        flags.release_gil = flags.release_gil and not HOLDS_GIL
        return original(typing, target, function, args, return_type, flags, **kwargs)

    return original, compile_extra


def _install(built: Path, library: Path, listing: Path, signatures: str) -> None:
    """The built extension and its signature list into place, each by an atomic rename, the list
    last (a process that finds the list finds the whole extension); older builds removed."""
    library.parent.mkdir(exist_ok=True)
    for old in library.parent.glob(f"{library.name.split('_aot_')[0]}_aot_*"):
        old.unlink()
    partial = library.parent / f".{library.name}.partial"
    shutil.copyfile(built, partial)
    os.replace(partial, library)
    partial.write_text(signatures)
    os.replace(partial, listing)


def build(modules: tuple[str, ...]) -> list[str]:
    """Compile the signatures each of the (imported, JIT) kernel ``modules`` has compiled so far
    into its AOT extension (``__pycache__/<file>_aot_<key>``, older builds of the file removed).
    Returns one line per module: what was built, or why not."""
    import numba
    from numba.core.registry import CPUDispatcher
    try:
        from numba.pycc import CC, compiler as pycc_compiler
    except ImportError as error:  # a numba without pycc
        return [f"{module}: no AOT build ({error}); the JIT kernels are used" for module in modules]
    report = []
    for module in modules:
        source = Path(sys.modules[module].__file__)
        name, library, listing = _files(source)
        exports, dispatchers = {}, {}
        for fn, value in sorted(vars(sys.modules[module]).items()):
            if not isinstance(value, CPUDispatcher):
                continue
            for signature in value.signatures:
                spec = [_numba_spec(ty) for ty in signature]
                if any(item is None for item in spec):
                    continue
                symbol = f"{fn}__{len(exports.setdefault(fn, []))}"
                exports[fn].append((spec, symbol, signature))
                dispatchers[value.py_func] = value
        if not exports:
            report.append(f"{module}: nothing compiled by the commands, no AOT build")
            continue
        listed = {fn: [[spec, symbol] for spec, symbol, _ in entries] for fn, entries in exports.items()}
        if library.exists() and listing.exists() and json.loads(listing.read_text())["functions"] == listed:
            report.append(f"{module}: {library.name} is current")
            continue
        original, patched = _compile_with_own_options(dispatchers)
        with tempfile.TemporaryDirectory(prefix="elastic-aot-") as folder:
            cc = CC(name, source_module=module)
            cc.output_dir, cc.target_cpu, cc.verbose = folder, "host", False
            for fn, entries in exports.items():
                function = getattr(sys.modules[module], fn)
                for _, symbol, signature in entries:
                    cres = function.overloads[signature]
                    cc.export(symbol, cres.signature)(function.py_func)
            pycc_compiler.compile_extra = patched
            try:
                cc.compile()
            except Exception as error:  # no C compiler, a pycc limitation: the JIT kernels stay
                report.append(f"{module}: AOT build failed ({type(error).__name__}: {error}); the JIT "
                              f"kernels are used")
                continue
            finally:
                pycc_compiler.compile_extra = original
            try:
                _install(next(Path(folder).glob(f"{name}*")), library, listing, json.dumps(
                    {"module": module, "numba": numba.__version__, "functions": listed}, indent=1))
            except OSError as error:  # a read-only installation: the JIT kernels stay
                report.append(f"{module}: AOT build not installed ({error}); the JIT kernels are used")
                continue
        report.append(f"{module}: {sum(map(len, exports.values()))} signatures into {library.name}")
    return report
