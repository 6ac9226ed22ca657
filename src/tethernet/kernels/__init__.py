"""Compiled kernels (numba): floats and arrays in SI units, no I/O, no allocation.

Every kernel is cached on disk (:data:`CACHE`) in one folder per *fingerprint* of the kernels'
sources: the SHA-256 of every ``kernels/**/*.py`` with numba's and numpy's versions. An edited
kernel, or an edited callee in another file (which numba's own cache, keyed on each function's
own file, would miss), starts a new folder, so a stale entry is never loaded; numba's index
key adds the CPU (its name and features) and each entry's argument types. The folder lies
under ``$TETHERNET_CACHE_DIR``, else ``$NUMBA_CACHE_DIR``, else the user's cache directory
(``$XDG_CACHE_HOME`` or ``~/.cache``)``/tethernet``: the first of these that can be written.
It does not depend on where the package is installed (a read-only site-packages is fine) and
is shared by every process of the user on the machine (a campaign's workers compile once).
Where none can be written, kernels compile in every process and ``CACHE.path`` is None
(``CACHE.hint`` says what to set).

Method variants are compile-time switches: a kernel argument that is ``None`` or not (numba
prunes the branch ``if x is None`` before typing), so a run compiles only its method's code.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import shutil
import sys
import tempfile
from importlib.metadata import version
from pathlib import Path
from typing import NamedTuple

KERNELS_DIR = Path(__file__).resolve().parent
# fingerprint folders kept beside the current one (other checkouts, earlier versions)
KEPT_FOLDERS = 3


def source_fingerprint(folder: Path = KERNELS_DIR, versions: bool = True) -> str:
    """SHA-256 (hex) of the kernels' sources (every ``*.py`` under ``folder``, by relative
    path) and, unless ``versions`` is False, of the numba, numpy and Python versions that
    compile them."""
    h = hashlib.sha256()
    for path in sorted(folder.rglob("*.py")):
        h.update(path.relative_to(folder).as_posix().encode())
        h.update(path.read_bytes())
    if versions:
        # the versions from the packages' metadata: locating the cache imports no numba, so
        # that the command line can say at once whether it will compile
        h.update(f"numba {version('numba')} numpy {version('numpy')} {sys.version}".encode())
    return h.hexdigest()


class KernelCache(NamedTuple):
    fingerprint: str
    path: str | None     # the folder of this fingerprint's entries, None if not cached
    hint: str            # why not cached, and what to set ("" when cached)


def _candidate_roots() -> list[Path]:
    roots = [os.environ.get(k) for k in ("TETHERNET_CACHE_DIR", "NUMBA_CACHE_DIR")]
    user = os.environ.get("XDG_CACHE_HOME") or (Path.home() / ".cache")
    return [Path(r) for r in roots if r] + [Path(user) / "tethernet"]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def _prune(root: Path, keep: Path) -> None:
    """Remove all but the ``KEPT_FOLDERS`` newest fingerprint folders beside ``keep``."""
    try:
        folders = sorted((p for p in root.glob("kernels-*") if p.is_dir() and p != keep),
                         key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in folders[KEPT_FOLDERS:]:
        shutil.rmtree(old, ignore_errors=True)


def locate_cache() -> KernelCache:
    """The cache folder of this fingerprint: ``<root>/kernels-<fingerprint[:16]>`` under the
    first writable root (module docstring)."""
    fingerprint = source_fingerprint()
    roots = _candidate_roots()
    for root in roots:
        folder = root / f"kernels-{fingerprint[:16]}"
        fresh = not folder.exists()
        if _writable(folder):
            if fresh:
                _prune(root, folder)
            return KernelCache(fingerprint, str(folder), "")
    tried = ", ".join(str(r) for r in roots)
    return KernelCache(fingerprint, None,
                       f"no writable cache folder ({tried}): the kernels compile in every "
                       "process; set NUMBA_CACHE_DIR (or TETHERNET_CACHE_DIR) to a writable "
                       "folder")


CACHE = locate_cache()


def compiled_marker(variant: str) -> Path | None:
    """The file that says the kernels of ``variant`` (a method's name) are all in the cache
    (written by ``drivers.compiled.compile_kernels``); None where nothing is cached."""
    return None if CACHE.path is None else Path(CACHE.path) / f"compiled-{variant}"


@functools.cache
def _function_cache_class():
    """numba's function cache with one locator: every kernel in :data:`CACHE`'s folder,
    stamped with the fingerprint."""
    from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator

    class KernelLocator(_CacheLocator):
        def __init__(self, py_func):
            self._lineno = py_func.__code__.co_firstlineno
            self._py_file = py_func.__code__.co_filename  # numba's warnings name it

        def ensure_cache_path(self):
            os.makedirs(CACHE.path, exist_ok=True)

        def get_cache_path(self):
            return CACHE.path

        def get_source_stamp(self):
            return CACHE.fingerprint

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            return cls(py_func)

    class KernelCacheImpl(CompileResultCacheImpl):
        _locator_classes = [KernelLocator]

    class KernelFunctionCache(FunctionCache):
        _impl_class = KernelCacheImpl

        def __init__(self, py_func):
            super().__init__(py_func)
            self._cache_file = _shared_cache_file_class()(
                cache_path=self._cache_path, filename_base=self._impl.filename_base,
                source_stamp=self._impl.locator.get_source_stamp())

    return KernelFunctionCache


@functools.cache
def _shared_cache_file_class():
    """numba's index and data files of one kernel, safe for processes that save at once.

    numba's own ``save`` reads the kernel's index, takes the first free number for the new
    entry's data file (``<kernel>.<n>.nbc``) and writes the index back: two processes that
    compile two signatures of one kernel at once (a planned compile's workers, a campaign's)
    both take number n, and the index can then name, for one signature, the code compiled for
    the other, which a later process links (an unresolved symbol: LLVM aborts) or runs.
    Here a data file is named by the digest of its entry's key (the signature, the CPU, the
    bytecode), written before the index names it, and the index is read, updated and written
    under a lock on the cache folder (``fcntl.flock``; where there is none, an entry another
    process saved at the same instant may be dropped from the index and compiled again, never
    confused with another).
    """
    from numba.core.caching import IndexDataCacheFile

    class SharedCacheFile(IndexDataCacheFile):
        def save(self, key, data):
            digest = hashlib.sha256(pickle.dumps(key, protocol=4)).hexdigest()[:20]
            name = f"{self._index_name[:-len('.nbi')]}.{digest}.nbc"
            self._save_data(name, data)
            with _folder_lock(self._cache_path):
                overloads = self._load_index()
                overloads[key] = name
                self._save_index(overloads)

    return SharedCacheFile


@contextlib.contextmanager
def _folder_lock(folder: str):
    """An exclusive lock on ``folder`` (its ``index.lock``) while the block runs, between the
    processes of the machine; none where the platform has no ``fcntl``."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(os.path.join(folder, "index.lock"), "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@functools.cache
def _internal_dispatcher_class():
    """numba's dispatcher for a kernel called from compiled code only: called from Python
    (where, without a wrapper, numba would crash) it raises a TypeError that says so."""
    from numba.core.registry import CPUDispatcher

    class InternalKernel(CPUDispatcher):
        def __call__(self, *args, **kwargs):
            raise TypeError(
                f"{self.py_func.__module__}.{self.py_func.__qualname__} takes the model's "
                "state tuples and is called from compiled code only (it has no Python "
                "wrapper); call an entry of tethernet.kernels.steppers.drive, or its .py_func")

    return InternalKernel


@functools.cache
def _entry_dispatcher_class():
    """numba's dispatcher for an entry (``entry=True``) that takes the model's state tuples:
    called with a tuple itself instead of a reference to it (``refs.reference``), it raises a
    TypeError naming the parameter, before numba would compile a variant by value."""
    from numba.core.registry import CPUDispatcher

    from .refs import Reference

    class EntryKernel(CPUDispatcher):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            code = self.py_func.__code__
            self.tuple_parameters = tuple(
                (index, name) for index, name in enumerate(code.co_varnames[:code.co_argcount])
                if name in MODEL_TUPLES)

        def __call__(self, *args, **kwargs):
            for index, name in self.tuple_parameters:
                value = args[index] if index < len(args) else kwargs.get(name)
                if not isinstance(value, Reference):
                    raise TypeError(
                        f"{self.py_func.__module__}.{self.py_func.__qualname__}: {name} must "
                        f"be a reference to the state tuple, tethernet.kernels.refs."
                        f"reference({name}), not {type(value).__name__}")
            return super().__call__(*args, **kwargs)

    return EntryKernel


# the parameter names of the model's state tuples (System, Memory, Work, Stepper, Samples,
# Damping): a kernel that takes one is called from compiled code only, unless it is an entry
MODEL_TUPLES = frozenset({"system", "mem", "work", "st", "smp", "damp"})


def kernel(fn=None, *, entry: bool = False, **options):
    """``numba.njit`` with the project's settings: cached on disk in :data:`CACHE`, no
    fastmath (results are reproducible), and without numba's reference counting
    (``_nrt=False``).

    Kernels allocate nothing (all scratch lives in ``Work`` and ``Stepper``), so they need no
    reference counting; with it, every array of ``System``, ``Memory`` and ``Work`` a function
    touches is counted up and down on each call, which cost about 3 us of the 3.3 us of a
    right-hand-side evaluation of the paper's net.

    A kernel that takes one of the model's state tuples (a parameter named as in
    :data:`MODEL_TUPLES`) receives them by reference (``refs.py``: one pointer each) and is
    called from compiled code only: numba builds it no Python or C wrapper. The few that
    Python calls say ``entry=True`` (``steppers/drive.py``) and are given
    ``refs.reference(tuple)``. Such kernels are compiled apart, not inlined: a call costs a
    few pointers, and numba would copy and type an inlined kernel's code at every call site
    (``inline="always"`` stays for small helpers: the laws of scalars in the inner loops, a
    body's pose, a few lines that read a tuple's fields). numba compiles every kernel into
    its own machine code and again into that of every kernel that calls it (docs/notes.md,
    "Compile time").
    """
    from numba import njit

    options = {"_nrt": False, **options, "cache": False}

    def decorate(f):
        parameters = set(f.__code__.co_varnames[:f.__code__.co_argcount])
        targetoptions = {"nopython": True, **{k: v for k, v in options.items() if k != "cache"}}
        if not MODEL_TUPLES & parameters:
            dispatcher = njit(**options)(f)
        elif entry:
            dispatcher = _entry_dispatcher_class()(py_func=f, locals={},
                                                   targetoptions=targetoptions)
        else:
            dispatcher = _internal_dispatcher_class()(py_func=f, locals={}, targetoptions={
                **targetoptions, "no_cpython_wrapper": True, "no_cfunc_wrapper": True})
        if CACHE.path is not None:
            dispatcher._cache = _function_cache_class()(dispatcher.py_func)
        return dispatcher

    return decorate if fn is None else decorate(fn)
