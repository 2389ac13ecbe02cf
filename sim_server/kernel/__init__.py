"""Which kernel steps the cores: the pure-Python reference or the same source compiled by numba.

`--kernel python|numba` (run, serve, replay) or the environment variable UDOFTT_KERNEL selects;
numba is the default when it is importable, and a missing numba falls back to the reference
with one line saying so. The compiled code is numba `@njit(cache=True)` without fastmath (so
without FMA contraction either): the same bits as the reference (docs/kernel.md).

Compiled code is cached on disk under a user cache directory keyed by a hash of the package's
sources (numba itself only notices edits to the file of the function it compiles, not to the
functions it calls), so a second start does not compile again and a changed source never runs
stale code; NUMBA_CACHE_DIR, when the user sets it, wins.
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from types import FunctionType

ENV = "UDOFTT_KERNEL"
KERNELS = ("python", "numba")
_PACKAGE_DIR = Path(__file__).resolve().parent.parent

_selected: str | None = None
_numba = None             # the numba module once imported
_entries: dict = {}       # entry_point's specialisations, by (dispatcher, argument types)


def source_hash() -> str:
    """A short hash of every .py file of the sim_server package (the compiled code's inputs)."""
    h = hashlib.sha256()
    for p in sorted(_PACKAGE_DIR.rglob("*.py")):
        h.update(str(p.relative_to(_PACKAGE_DIR)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "udoftt" / f"numba-{source_hash()}"


def _import_numba():
    """numba, with its cache directory set first; None when it is not installed."""
    global _numba
    if _numba is None:
        if "NUMBA_CACHE_DIR" not in os.environ and "numba" not in sys.modules:
            d = cache_dir()
            try:
                d.mkdir(parents=True, exist_ok=True)
                os.environ["NUMBA_CACHE_DIR"] = str(d)
            except OSError:
                pass     # numba then uses its own fallback (and warns if nothing is writable)
        try:
            import numba
        except ImportError:
            return None
        _numba = numba
    return _numba


def select(name: str | None = None, warn=None) -> str:
    """Choose the process's kernel: `name`, else $UDOFTT_KERNEL, else numba if importable.
    Raises ValueError for an unknown name. `warn(line)` hears the one fallback line."""
    global _selected
    want = name or os.environ.get(ENV) or ""
    if want and want not in KERNELS:
        raise ValueError(f"unknown kernel {want!r} (expected python or numba)")
    if want == "python":
        _selected = "python"
        return _selected
    if _import_numba() is None:
        _selected = "python"
        line = "numba is not installed; using the python reference kernel"
        (warn or (lambda s: print(f"udoftt: {s}", file=sys.stderr)))(line)
        return _selected
    _selected = "numba"
    return _selected


def active() -> str:
    """The selected kernel (selecting the default on first use)."""
    return _selected if _selected is not None else select()


def numba_version() -> str | None:
    return _numba.__version__ if _numba is not None else None


# ----- compiling one plain-Python source with numba -----------------------------------------
_compiled: dict = {}


# kernel functions numba inlines into their callers (its IR inlining: the callee's body in the
# caller's, before LLVM), so a derivative called several times a step keeps its rates in
# registers and takes no reference counts on its array arguments; the others stay called,
# because inlining them gained less than it cost in first compile. Inlining moves no
# arithmetic: the same bits. What each gained and cost: docs/kernel.md.
_INLINE = frozenset({("sim_server.dynamics.production", "production_terms"),
                     ("sim_server.boost.dynamics", "boost_terms")})


def _is_kernel_source(v) -> bool:
    return (v.__module__ or "").startswith("sim_server.")


def compile(fn):
    """The numba version of a plain-Python kernel function and of every kernel function it
    calls by a global name (recursively; `mathfns` supplies numba's fmod)."""
    numba = _import_numba()
    if numba is None:
        raise RuntimeError("numba is not installed")
    if not _compiled:
        from sim_server.kernel import mathfns
        _compiled.update(mathfns.numba_overrides())
    if fn in _compiled:
        return _compiled[fn]
    ns = dict(fn.__globals__)
    clone = FunctionType(fn.__code__, ns, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__
    clone.__module__ = fn.__module__
    # error_model="numpy": no per-division zero checks (a division by zero gives inf/nan where
    # CPython raises; the finite numbers are the same bits)
    inline = "always" if (fn.__module__, fn.__name__) in _INLINE else "never"
    disp = numba.njit(cache=True, error_model="numpy", inline=inline)(clone)
    _compiled[fn] = disp
    for name in fn.__code__.co_names:
        v = ns.get(name)
        if not isinstance(v, FunctionType):
            continue
        if v in _compiled:
            ns[name] = _compiled[v]
        elif _is_kernel_source(v):
            ns[name] = compile(v)
    return disp


def entry_point(disp, args):
    """The compiled specialisation of numba dispatcher `disp` for the types of `args` (loaded
    from the cache or compiled now), to be called directly with arguments of those types:
    the dispatcher types every argument of every call (about a microsecond for a few arrays,
    as much as a glider step), and a served frame's arrays keep their types for the flight."""
    numba = _import_numba()
    key = (disp, tuple(numba.typeof(a) for a in args))
    fn = _entries.get(key)
    if fn is None:
        # the dispatcher's own look-up of a specialisation it holds costs ~0.4 ms (its
        # compiler lock and signature handling): most of a core's set-up, paid by every run
        # of a Monte Carlo worker, which builds a core a run
        fn = _entries[key] = disp.compile(key[1])
    return fn
