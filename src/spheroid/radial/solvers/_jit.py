r"""Compiling plain-Python formulas and kernels with Numba, with names rebound.

The physics is written once, as plain-arithmetic Python functions (the formulas of
:mod:`spheroid.model.constitutive`, a growth law's ``rates``, the kernels and the time loop of
the solvers). :func:`specialise` compiles such a function *and every plain-Python
function it calls by name* with Numba, optionally with some global names rebound —
e.g. ``_rates`` to a growth law's rates function — so that one kernel source serves every
growth law and every model.

Cache. Numba keys its on-disk cache on the function's qualified name and source file
only; it does not see a change in a function the kernel calls from another file, nor a
different binding of a name. Every compiled clone is therefore named
``<qualname>__<digest>``, where the digest covers the source text of every function in the
call tree and the bindings: a changed formula or law, or another law, compiles anew, and
an unchanged one loads from the cache. A function whose source cannot be read (defined in
an interactive session or with ``exec``) or whose file has no cache location makes the
whole tree compile without a cache, every process.

Keys once per process. The digest of a call tree is computed once per (root, bindings)
and remembered with a snapshot of the tree: every function's code object and the objects
its global names resolve to. A later request only checks the snapshot (dictionary
look-ups, no source reading or hashing); a function redefined anywhere in the tree (a
notebook cell run again, a dependency rebound) fails the check and the digest is
computed anew, so a redefined function still gets a new key.
"""

from __future__ import annotations

import hashlib
import inspect
import types
from collections.abc import Callable, Mapping

import numba
from numba.core import cgutils
from numba.core import types as nbtypes
from numba.core.registry import CPUDispatcher
from numba.extending import intrinsic

__all__ = ["specialise", "jit_formula", "borrowed", "content_key", "FORMULA_OPTIONS",
           "KERNEL_OPTIONS"]

#: options of a compiled formula: inlined into the caller
FORMULA_OPTIONS = {"inline": "always", "error_model": "numpy"}
#: options of a compiled kernel. IEEE arithmetic (no fastmath: results agree with the
#: NumPy path to round-off); error_model="numpy": a division by zero gives inf/nan
#: (caught by the breakdown screen) instead of an exception
KERNEL_OPTIONS = {"fastmath": False, "nogil": True, "error_model": "numpy"}

_COMPILED: dict[tuple[int, str], CPUDispatcher] = {}
#: source digests by (code object, qualified name, module): a redefined function has a new
#: code object, so it is never served the digest of the function it replaced
_SOURCE_DIGESTS: dict[tuple, str | None] = {}
#: (root, bindings) -> (digest, snapshot of the tree) (:func:`_tree_digest`)
_TREE_DIGESTS: dict[tuple, tuple] = {}


@intrinsic
def borrowed(typingctx, arr):
    """``arr`` without reference counting: the same array (data, shape, strides) with no
    memory-info pointer, so that Numba's reference-count updates on it are no-ops.

    Numba increments and decrements (atomically) the count of every array it takes out of
    a tuple or passes on, per use; in a kernel called twice per time step with a dozen
    arrays from ``ctx`` that is about 1 µs per step. The caller must hold the owner for
    as long as the borrowed array is used — true of the kernels, which use the arrays of
    ``ctx`` only while the loop that holds ``ctx`` runs, and never store them.
    """
    if not isinstance(arr, nbtypes.Array):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(arr)(context, builder, value=args[0])
        ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
        ary.parent = cgutils.get_null_value(ary.parent.type)
        return ary._getvalue()

    return arr(arr), codegen


def _py_func(obj) -> types.FunctionType | None:
    if isinstance(obj, CPUDispatcher):
        return obj.py_func
    if isinstance(obj, types.FunctionType):
        return obj
    return None


def _compilable(func: types.FunctionType, root_module: str) -> bool:
    """Whether a global of a kernel is one of ours to compile (not a library function)."""
    mod = func.__module__ or ""
    return mod == root_module or mod == "__main__" or mod.split(".")[0] == "spheroid"


def _options(obj) -> dict:
    if isinstance(obj, CPUDispatcher):
        return {k: v for k, v in obj.targetoptions.items() if k not in ("cache", "nopython")}
    return dict(FORMULA_OPTIONS)


def _deps(func: types.FunctionType, bindings: Mapping[str, Callable]):
    """(name, object) of the functions ``func`` calls by global name."""
    glb = func.__globals__
    for name in func.__code__.co_names:
        if name in bindings:
            yield name, bindings[name]
            continue
        dep = glb.get(name)
        py = _py_func(dep)
        if py is not None and _compilable(py, func.__module__):
            yield name, dep


def _source_digest(func: types.FunctionType) -> str | None:
    key = (func.__code__, func.__qualname__, func.__module__)
    if key not in _SOURCE_DIGESTS:
        try:
            src = inspect.getsource(func)
        except (OSError, TypeError):
            src = None
        _SOURCE_DIGESTS[key] = None if src is None else hashlib.sha256(
            f"{func.__module__}.{func.__qualname__}\n{src}".encode()).hexdigest()
    return _SOURCE_DIGESTS[key]


def _tree(obj, bindings, seen: dict[int, types.FunctionType]) -> None:
    func = _py_func(obj)
    if func is None or id(func) in seen:
        return
    seen[id(func)] = func
    for _, dep in _deps(func, bindings):
        _tree(dep, bindings, seen)


def _snapshot(seen) -> tuple:
    """What a tree's digest depends on: each function, its code object and the objects
    its global names resolve to now."""
    return tuple((f, f.__code__, tuple(f.__globals__.get(n) for n in f.__code__.co_names))
                 for f in seen.values())


def _unchanged(snapshot) -> bool:
    for f, code, objs in snapshot:
        if f.__code__ is not code:
            return False
        glb = f.__globals__
        for n, o in zip(code.co_names, objs, strict=True):
            if glb.get(n) is not o:
                return False
    return True


def _tree_digest(root, bindings) -> str | None:
    """Digest of the sources of every function in the call tree (None if one is
    unreadable, so the tree cannot be cached safely); computed once per (root, bindings)
    while the tree is unchanged (see the module docstring)."""
    memo = (root, tuple(sorted(bindings.items(), key=lambda kv: kv[0])))
    try:
        hit = _TREE_DIGESTS.get(memo)
    except TypeError:  # an unhashable binding: no memo
        return _compute_tree_digest(root, bindings)[0]
    if hit is not None and _unchanged(hit[1]):
        return hit[0]
    digest, seen = _compute_tree_digest(root, bindings)
    _TREE_DIGESTS[memo] = (digest, _snapshot(seen))
    return digest


def _compute_tree_digest(root, bindings) -> tuple[str | None, dict]:
    """(digest, the functions of the tree) of :func:`_tree_digest`, computed."""
    seen: dict[int, types.FunctionType] = {}
    _tree(root, bindings, seen)
    parts = []
    for func in seen.values():
        d = _source_digest(func)
        if d is None:
            return None, seen
        parts.append(d)
    parts.append(repr(sorted((k, f"{_py_func(v).__module__}.{_py_func(v).__qualname__}")
                             for k, v in bindings.items() if _py_func(v) is not None)))
    return hashlib.sha256("\n".join(sorted(parts)).encode()).hexdigest()[:12], seen


def specialise(obj, bindings: Mapping[str, Callable] | None = None) -> CPUDispatcher:
    """Compile ``obj`` (a plain function or a Numba dispatcher) with its call tree.

    Every plain-Python function that ``obj`` (transitively) calls by global name — from a
    ``spheroid`` module, from ``obj``'s own module or from a script (``__main__``) — is
    compiled too, and a name in ``bindings`` is replaced, at every depth, by the given
    function. A function called as a module attribute (``cm.xxx``) is not seen: import
    formulas by name. Dispatchers keep their Numba options; plain functions are compiled
    with :data:`FORMULA_OPTIONS` (inlined). See the module docstring for the cache.
    """
    bindings = dict(bindings or {})
    digest = _tree_digest(obj, bindings)
    return _specialise(obj, bindings, digest)


def _specialise(obj, bindings, digest: str | None) -> CPUDispatcher:
    func = _py_func(obj)
    key = (id(func), digest or f"nocache-{id(bindings)}")
    if key in _COMPILED:
        return _COMPILED[key]
    glb = dict(func.__globals__)
    for name, dep in _deps(func, bindings):
        glb[name] = _specialise(dep, bindings, digest)
    clone = types.FunctionType(func.__code__, glb, func.__name__, func.__defaults__,
                               func.__closure__)
    clone.__module__ = func.__module__
    tag = digest or "nocache"
    clone.__qualname__ = f"{func.__qualname__}__{tag}"
    clone.__doc__ = func.__doc__
    opts = _options(obj)
    compiled = None
    if digest is not None:
        try:
            compiled = numba.njit(cache=True, **opts)(clone)
        except RuntimeError:  # no cache locator for the file (e.g. read-only, <string>)
            compiled = None
    if compiled is None:
        compiled = numba.njit(cache=False, **opts)(clone)
    _COMPILED[key] = compiled
    return compiled


def jit_formula(func) -> CPUDispatcher:
    """Compile a plain-arithmetic formula (and the formulas it calls) with Numba, inlined
    into its callers (:data:`FORMULA_OPTIONS`)."""
    return specialise(func)


def content_key(func) -> str:
    """A key of ``func`` by its content: the digest of the sources of its call tree (a
    changed or another function gets another key); ``id``-based only for a function
    whose source cannot be read (then it is compiled anew per object anyway)."""
    digest = _tree_digest(func, {})
    return digest if digest is not None else f"id-{id(func)}"
