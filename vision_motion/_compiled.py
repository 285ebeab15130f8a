"""Lazy loading of the compiled kernels: the ahead-of-time build when it is present, else numba's JIT.

The kernel modules (:mod:`vision_motion.correspondence._kernel`,
:mod:`vision_motion.tracking._kernel`, :mod:`vision_motion.symmetry._kernel`,
and the exact solver of :mod:`vision_motion.weights`) are numba functions; the
stage modules load them through :func:`compiled` on first use, so importing
the package and ``vision-motion --help`` stay fast.

Ahead of time: ``python -m vision_motion._aot build`` (``make`` runs it)
compiles every kernel under the signatures the product path uses into one
extension module per kernel group; such a module needs only numpy at run
time, so a command whose kernels all come from it never imports numba (about
0.9 s of a classification's start-up, measured by
``scripts/bench_startup.py``). A build is found by its tag
(:func:`source_tag`: the hash of the group's kernel source, of the build
recipe, of the interpreter, numpy and CPU), in the package folder
(:data:`BUILD_SUBDIR`, an editable install) or else in the user cache
(:func:`aot_dirs`); a build of other sources (stale) is ignored with a debug
log. A call whose argument types are not among the built signatures runs on
the JIT (:class:`AheadOfTime`), so results are those of the JIT either way.
``VISION_MOTION_AOT=off`` ignores every build.

JIT: compiled code is cached on disk (``cache=True`` on every kernel) in
:func:`numba_cache_dir` -- a user folder beside the built-in model's cache,
so that a read-only install (site-packages) is compiled once per user, not
once per process -- unless the user set ``NUMBA_CACHE_DIR``. numba is a
dependency and the kernels are the only engine of their stage (their naive
references live in the tests), so a stage without numba and without a build
raises an ImportError on first use.
"""
from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.machinery
import importlib.util
import json
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._log import get_logger

log = get_logger(__name__)

CACHE_ENV: str = "VISION_MOTION_CACHE_DIR"
"""The package's cache folder (as :data:`vision_motion.model.CACHE_ENV`); ``off`` leaves numba's own default."""

AOT_ENV: str = "VISION_MOTION_AOT"
"""``off`` ignores the ahead-of-time build (every kernel runs on numba's JIT)."""

BUILD_SUBDIR: str = "_aot_build"
"""Folder of the ahead-of-time build inside the package (gitignored), searched before the user cache."""

PACKAGE_DIR: Path = Path(__file__).resolve().parent

GROUPS: dict[str, tuple[str, str | None]] = {
    "tracking._kernel": ("tracking/_kernel.py", None),
    "correspondence._kernel": ("correspondence/_kernel.py", None),
    "symmetry._kernel": ("symmetry/_kernel.py", None),
    "weights": ("weights.py", "_active_set_kernel"),
}
"""Kernel group (the module holding the kernels) -> (its source file in the package, the one function of it that is
the kernel, or None when the whole file is kernels): the text whose hash tags the group's build."""

STAMP: str = "stamp.json"


def numba_cache_dir() -> Path | None:
    """Folder of the compiled kernels: ``<cache>/numba`` with the model's cache base, or None when it is ``off``.

    ``$VISION_MOTION_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/vision_motion``
    or ``~/.cache/vision_motion`` (the base of
    :func:`vision_motion.model.default_model_cache_dir`).
    """
    base = _cache_base()
    return None if base is None else base / "numba"


def _cache_base() -> Path | None:
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "vision_motion"


def use_numba_cache_dir() -> None:
    """Point numba's disk cache at :func:`numba_cache_dir` before numba is first imported, unless ``NUMBA_CACHE_DIR`` is set.

    numba reads the variable once, when it is imported; afterwards (numba
    imported by the caller) its configuration is left alone.
    """
    if "numba" in sys.modules or os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = numba_cache_dir()
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(folder)


# ----------------------------------------------------------------------------- ahead-of-time build: where, which


def aot_dirs() -> list[Path]:
    """Folders searched for ahead-of-time builds, first match wins: the package's :data:`BUILD_SUBDIR`, then ``<cache>/aot``.

    The user cache (base as :func:`numba_cache_dir`) is where a read-only
    install (a wheel in site-packages) keeps its build; none when the cache is ``off``.
    """
    dirs = [PACKAGE_DIR / BUILD_SUBDIR]
    base = _cache_base()
    if base is not None:
        dirs.append(base / "aot")
    return dirs


def cpu_identity() -> str:
    """The CPU's model and feature flags (``/proc/cpuinfo`` on Linux), read without llvmlite: part of a build's tag.

    The build is compiled for the host CPU, as the JIT (so that it gives the
    JIT's results, fused multiply-adds included); a user cache shared by
    machines of other CPUs thus keeps one build per CPU. Elsewhere than
    Linux only the machine type is known, so a build is specific to its folder.
    """
    keys = ("vendor_id", "cpu family", "model", "model name", "flags", "features", "cpu implementer", "cpu part")
    try:
        lines = []
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if not line.strip():
                    break  # the first processor's block
                key, _, value = line.partition(":")
                if key.strip().lower() in keys:
                    lines.append(f"{key.strip().lower()}:{' '.join(value.split())}")
        if lines:
            return "\n".join(lines)
    except OSError:
        pass
    import platform

    return platform.machine()


def _group_source(group: str) -> str:
    rel, func = GROUPS[group]
    text = (PACKAGE_DIR / rel).read_text(encoding="utf-8")
    if func is None:
        return text
    # the function's text: from its def to the next top-level statement (decorators and comments end it too)
    match = re.search(rf"^def {re.escape(func)}\(.*?(?=^[^\s#)])", text, flags=re.S | re.M)
    if match is None:
        raise LookupError(f"{func} not found in {rel}")
    return match.group(0)


def _numba_version() -> str:
    """Text of the ``numba/_version.py`` first on ``sys.path`` (the numba an import would load, not imported), or ""."""
    for entry in sys.path:
        try:
            return (Path(entry or ".") / "numba" / "_version.py").read_text(encoding="utf-8")
        except OSError:
            continue
    return ""


@functools.lru_cache(maxsize=None)
def source_tag(group: str) -> str:
    """Tag of the build of ``group`` that fits this installation (16 hex digits).

    The hash of the group's kernel source (:data:`GROUPS`), of the build
    recipe and its signature list (``_aot.py``), of the interpreter's
    extension ABI, of numpy's version (major.minor), of numba's (the JIT
    whose code the build is) and of the CPU (:func:`cpu_identity`): a change
    of any of them leaves a build unused (stale).
    """
    h = hashlib.sha256()
    for part in (group, _group_source(group), (PACKAGE_DIR / "_aot.py").read_text(encoding="utf-8"),
                 sys.implementation.cache_tag, importlib.machinery.EXTENSION_SUFFIXES[0],
                 ".".join(np.__version__.split(".")[:2]), _numba_version(), cpu_identity()):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()[:16]


def build_folder_name(group: str, tag: str) -> str:
    """Folder of one group's build: ``<group with _ for .>-<tag>``, holding the extension and :data:`STAMP`."""
    return f"{extension_name(group)}-{tag}"


def extension_name(group: str) -> str:
    """Module name of the group's extension (``tracking._kernel`` -> ``vm_tracking_kernel``)."""
    return "vm_" + group.replace("._", "_").replace(".", "_")


# ----------------------------------------------------------------------------- argument types as the JIT sees them


_WRITEABLE, _ALIGNED = 0x400, 0x100  # numpy's NPY_ARRAY_WRITEABLE, NPY_ARRAY_ALIGNED (ndarray.flags.num)
_F8, _B1, _I8 = np.dtype("<f8"), np.dtype("|b1"), np.dtype("<i8")


def arg_key(value: Any) -> Any:
    """Key of ``value``'s numba type (as ``numba.typeof``), without numba: what an exported signature must match.

    Arrays: (dtype, ndim, layout C/F/A, its writeable and aligned flag bits);
    scalars: their dtype; tuples: ("tuple" or the named tuple's class, the
    items' keys). None for anything else (which no signature matches). Built
    from few attribute reads: it runs on every call of a kernel.
    """
    t = type(value)
    if t is np.ndarray:
        n = value.flags.num
        return (value.dtype, value.ndim, "C" if n & 1 else "F" if n & 2 else "A", n & (_WRITEABLE | _ALIGNED))
    if t is float:
        return _F8
    if t is bool:
        return _B1
    if t is int:
        return _I8 if -(2 ** 63) <= value < 2 ** 63 else None
    if isinstance(value, np.generic):
        return value.dtype
    if isinstance(value, tuple):
        kind = "tuple" if t is tuple else f"{t.__module__}.{t.__qualname__}"
        return (kind, tuple(arg_key(v) for v in value))
    return None


def stamp_key(obj: Any) -> Any:
    """:func:`arg_key` of a stamp's argument (JSON): ``[dtype str, ndim, layout, writeable, aligned]``, a dtype str, or ``[kind, [items]]``."""
    if isinstance(obj, str):
        return np.dtype(obj)
    if len(obj) == 5:
        dtype, ndim, layout, writeable, aligned = obj
        return (np.dtype(dtype), ndim, layout, _WRITEABLE * bool(writeable) + _ALIGNED * bool(aligned))
    kind, items = obj
    return (kind, tuple(stamp_key(x) for x in items))


class AheadOfTime:
    """A kernel of the ahead-of-time build: its exported signatures, the JIT for other argument types.

    Parameters
    ----------
    name : str
        ``<group>.<function>``, for the log.
    by_key : dict
        :func:`arg_key` of the positional arguments -> the exported function.
    jit : callable
        Returns the JIT-compiled kernel (imports numba), called on the first
        call that no exported signature matches.
    signatures : list of str
        The exported signatures in numba's notation (as a dispatcher's ``signatures``: what is compiled).
    """

    __slots__ = ("name", "by_key", "signatures", "_jit", "_jit_fn")

    def __init__(self, name: str, by_key: dict[tuple, Callable[..., Any]], jit: Callable[[], Any],
                 signatures: list[str] | None = None) -> None:
        self.name = name
        self.by_key = by_key
        self.signatures = list(signatures or [])
        self._jit = jit
        self._jit_fn: Any = None

    def __call__(self, *args: Any) -> Any:
        fn = self.by_key.get(tuple(map(arg_key, args)))
        if fn is not None:
            return fn(*args)
        if self._jit_fn is None:
            log.debug("%s: argument types %s are not in the ahead-of-time build; numba's JIT runs it",
                      self.name, [arg_key(a) for a in args])
        return self.jit_kernel()(*args)

    def jit_kernel(self) -> Any:
        """numba's JIT of this kernel (imported on first use), for argument types the build does not have."""
        if self._jit_fn is None:
            self._jit_fn = self._jit()
            if self._jit_fn is None:  # pragma: no cover - numba is a dependency
                raise ImportError(f"{self.name}: not built for these argument types and numba is unavailable")
        return self._jit_fn

    def bind(self, fixed: tuple[Any, ...], head: int) -> Callable[..., Any]:
        """``f(*args)`` = ``self(*args[:head], *fixed, *args[head:])``, the types of ``fixed`` keyed once (see :func:`bind`)."""
        fixed = tuple(fixed)
        fixed_keys = tuple(map(arg_key, fixed))
        chosen: dict[tuple, Callable[..., Any]] = {}

        def call(*args: Any) -> Any:
            keys = tuple(map(arg_key, args))
            fn = chosen.get(keys)
            if fn is None:
                fn = self.by_key.get(keys[:head] + fixed_keys + keys[head:])
                if fn is None:
                    log.debug("%s: argument types are not in the ahead-of-time build; numba's JIT runs it", self.name)
                    fn = self.jit_kernel()
                chosen[keys] = fn
            return fn(*args[:head], *fixed, *args[head:])

        return call

    def __repr__(self) -> str:
        return f"<ahead-of-time kernel {self.name}: {len(self.by_key)} signature(s)>"


def bind(kernel: Any, fixed: tuple[Any, ...], head: int = 0) -> Callable[..., Any]:
    """``kernel`` with the arguments ``fixed`` inserted after the first ``head`` of every call.

    For a kernel called many times with the same long tail of prepared
    arguments (the correspondence's reference inputs): an
    :class:`AheadOfTime` kernel then keys only the arguments that vary on each
    call (the per-call type check of the build, :func:`arg_key`, would
    otherwise cost about as much as the kernel; ``scripts/bench_correspondence.py``).
    The fixed arguments must not change type (e.g. read-only arrays built once).

    Parameters
    ----------
    kernel : callable
        From :func:`compiled` (an :class:`AheadOfTime` or a numba dispatcher).
    fixed : tuple
        The arguments that every call shares.
    head : int
        How many of a call's own arguments come before ``fixed``.

    Returns
    -------
    callable
        ``f(*args)`` = ``kernel(*args[:head], *fixed, *args[head:])``.
    """
    if isinstance(kernel, AheadOfTime):
        return kernel.bind(fixed, head)
    fixed = tuple(fixed)

    def call(*args: Any) -> Any:
        return kernel(*args[:head], *fixed, *args[head:])

    return call


def find_build(group: str) -> Path | None:
    """Folder of the build of ``group`` that fits this installation (:func:`source_tag`), or None (debug log why)."""
    if os.environ.get(AOT_ENV, "").strip().lower() in ("off", "0", "no", "false"):
        return None
    try:
        tag = source_tag(group)
    except (OSError, LookupError) as exc:  # pragma: no cover - a broken install
        log.debug("no ahead-of-time tag for %s (%s)", group, exc)
        return None
    name = build_folder_name(group, tag)
    for folder in aot_dirs():
        if (folder / name / STAMP).is_file():
            return folder / name
    stale = [str(p) for folder in aot_dirs() if folder.is_dir() for p in folder.glob(f"{extension_name(group)}-*")]
    if stale:
        log.debug("ahead-of-time build of %s is stale (its kernel source, numba, numpy or the CPU changed; tag %s): %s; "
                  "numba's JIT runs it (rebuild: python -m vision_motion._aot build)", group, tag, stale)
    else:
        log.debug("no ahead-of-time build of %s (tag %s); numba's JIT runs it", group, tag)
    return None


@functools.lru_cache(maxsize=None)
def _load_build(group: str) -> tuple[Any, dict[str, list]] | None:
    """(extension module, its stamp's functions) of the group's build, or None (no build, or it fails to load: a warning)."""
    folder = find_build(group)
    if folder is None:
        return None
    try:
        stamp = json.loads((folder / STAMP).read_text(encoding="utf-8"))
        spec = importlib.util.spec_from_file_location(stamp["module"], folder / stamp["file"])
        if spec is None or spec.loader is None:
            raise ImportError(f"cannot load {folder / stamp['file']}")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module, stamp["functions"]
    except Exception as exc:  # noqa: BLE001 - any broken build: the JIT instead, never a crash
        log.warning("the ahead-of-time build in %s does not load (%s: %s); numba's JIT runs %s", folder,
                    type(exc).__name__, exc, group)
        return None


def _jit_kernel(module: str, name: str) -> Any:
    use_numba_cache_dir()
    try:
        mod = importlib.import_module(f"{__package__}.{module}")
    except ImportError as exc:  # pragma: no cover - numba is a dependency
        log.info("numba unavailable (%s): %s runs on its numpy implementation", exc, module)
        return None
    return getattr(mod, name)


_JIT_GETTERS: dict[tuple[str, str], Callable[[], Any]] = {}


def compiled(module: str, name: str, jit: Callable[[], Any] | None = None) -> Any:
    """Function ``name`` of the kernel group ``vision_motion.<module>``: ahead-of-time built, else numba's JIT.

    Parameters
    ----------
    module, name : str
        The kernel: ``vision_motion.<module>.<name>``.
    jit : callable, optional
        Returns the JIT-compiled kernel; default: the attribute ``name`` of
        the module (a numba dispatcher).

    Returns
    -------
    callable or None
        An :class:`AheadOfTime` when the group's build is present and has the
        function, else the JIT kernel; None when neither is available (no build, no numba).
        Loaded once per ``(module, name)``; the first ``jit`` given for it is kept.
    """
    if jit is not None:
        _JIT_GETTERS.setdefault((module, name), jit)
    return _kernel(module, name)


def clear_caches() -> None:
    """Forget the loaded kernels and builds (for tests that switch the build on or off)."""
    _kernel.cache_clear()
    _load_build.cache_clear()
    source_tag.cache_clear()


@functools.lru_cache(maxsize=None)
def _kernel(module: str, name: str) -> Any:
    use_numba_cache_dir()  # before any JIT fallback imports numba
    get_jit = _JIT_GETTERS.get((module, name)) or functools.partial(_jit_kernel, module, name)
    built = _load_build(module) if module in GROUPS else None
    if built is not None:
        ext, functions = built
        exports = functions.get(name, [])
        if exports:
            by_key = {tuple(map(stamp_key, entry["args"])): getattr(ext, entry["export"]) for entry in exports}
            return AheadOfTime(f"{module}.{name}", by_key, get_jit, [entry.get("signature", "") for entry in exports])
        log.debug("the ahead-of-time build of %s has no %s; numba's JIT runs it", module, name)
    return get_jit()
