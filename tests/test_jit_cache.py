"""Content-keyed compile caches: a function's key covers the sources of its call tree, a
redefined dependency gets a new key, and one simulation computes each key at most once
(later requests only check that the tree is unchanged)."""

from __future__ import annotations

import collections

import spheroid as sp
from spheroid.radial.solvers import _jit


def _define(ns: dict, path, source: str) -> None:
    """Run ``source`` into the namespace ``ns`` from a file (as a notebook cell: the
    functions' sources are readable, the namespace is kept)."""
    path.write_text(source)
    exec(compile(source, str(path), "exec"), ns)


def test_a_redefined_dependency_gets_a_new_key(tmp_path):
    ns = {"__name__": "user_cells"}
    _define(ns, tmp_path / "cell1.py", "def g(x):\n    return x + 1.0\n\n\n"
                                       "def f(x):\n    return 2.0 * g(x)\n")
    f = ns["f"]
    k1 = _jit.content_key(f)
    assert _jit.content_key(f) == k1
    _define(ns, tmp_path / "cell2.py", "def g(x):\n    return x + 2.0\n")  # only g again
    assert ns["f"] is f
    k2 = _jit.content_key(f)
    assert k2 != k1
    _define(ns, tmp_path / "cell3.py", "def g(x):\n    return x + 1.0\n")  # as before
    assert _jit.content_key(f) == k1  # keyed by content, not by object
    f.__code__ = compile("def f(x):\n    return 3.0 * g(x)\n", str(tmp_path / "cell1.py"),
                         "exec").co_consts[0]
    assert _jit.content_key(f) not in (k1, k2)


def test_one_simulation_computes_each_key_once(monkeypatch):
    par = sp.parameter_set("table1-incompressible").parameters
    options = sp.SolverOptions(N=16)
    sp.simulate(par, sp.Free(), 50.0, 1.0, options=options)  # compiled (or loaded)
    calls = collections.Counter()
    real = _jit._compute_tree_digest

    def counted(root, bindings):
        calls[(id(root), tuple(sorted(bindings)))] += 1
        return real(root, bindings)

    monkeypatch.setattr(_jit, "_compute_tree_digest", counted)
    monkeypatch.setattr(_jit, "_TREE_DIGESTS", {})  # forget every key
    sp.simulate(par, sp.Gel(0.2), 50.0, 2.0, options=options)
    assert calls and max(calls.values()) == 1, calls
    calls.clear()
    sp.simulate(par, sp.Free(), 60.0, 2.0, options=options)
    assert not calls, calls  # all remembered, the trees unchanged
