r"""Loads compiled into the kernels: the plug-in's declaration is the code that runs.

A load is a :class:`spheroid.model.loads.LoadPlugin` (its traction
:math:`F_{ext}(R, t; \theta)` and optionally :math:`\partial F_{ext}/\partial R`, plain
arithmetic) and parameter values θ. The compiled kernels of every model evaluate a load
by its **slot** and θ (:func:`load_traction`, :func:`load_slope`): the time loop is
compiled with a plug-in's functions bound to the global names ``_traction_k`` and
``_slope_k`` of slot k, by the same mechanism that binds a growth law's ``rates``
(:func:`._jit.specialise`). The plug-ins of
:data:`spheroid.model.loads.SHIPPED_LOADS` (free, pressure, gel, capsule) hold the first
slots in every loop, so runs of any protocol of shipped loads share one compiled loop;
the other plug-ins of a run (a user's loads) take the next slots
(:func:`load_bindings`), and that loop is compiled once per set of their sources.

A plug-in without a declared derivative gets the central difference of its traction,
:func:`spheroid.model.loads.central_slope` compiled with the plug-in's traction bound.
"""

from __future__ import annotations

import weakref

import numpy as np

from ...core.errors import ParameterError
from ...model.loads import SHIPPED_LOADS, central_slope
from ._jit import content_key, jit_formula, specialise

__all__ = ["load_traction", "load_slope", "load_bindings", "load_slots", "kernel_functions",
           "LOAD_SLOTS", "MAX_LOAD_PARAMETERS"]

#: load kinds one run's compiled loop holds (the shipped ones and the run's further
#: plug-ins) and the parameters a load may have there
LOAD_SLOTS = 8
MAX_LOAD_PARAMETERS = 8


def load_slots(loads) -> tuple[np.ndarray, np.ndarray, list]:
    """The loop's view of a protocol's loads: per load its slot (a shipped plug-in's index
    in :data:`~spheroid.model.loads.SHIPPED_LOADS`, the run's other plug-ins the next
    slots in order of appearance), its parameters θ as rows of a table (zero-padded),
    and the run's further plug-ins in slot order."""
    shipped = {id(p): k for k, p in enumerate(SHIPPED_LOADS)}
    extra: list = []
    slots = []
    for ld in loads:
        plugin = ld.plugin
        if id(plugin) in shipped:
            slots.append(shipped[id(plugin)])
            continue
        if plugin not in extra:
            extra.append(plugin)
        slots.append(len(SHIPPED_LOADS) + extra.index(plugin))
    if len(SHIPPED_LOADS) + len(extra) > LOAD_SLOTS:
        raise ParameterError(
            f"a run's protocol may use at most {LOAD_SLOTS - len(SHIPPED_LOADS)} load "
            f"plug-ins beyond the shipped ones; it has {len(extra)}: "
            f"{', '.join(p.name for p in extra)}")
    thetas = [np.asarray(ld.theta, dtype=float).ravel() for ld in loads]
    for ld, th in zip(loads, thetas, strict=True):
        if th.size > MAX_LOAD_PARAMETERS:
            raise ParameterError(f"the load {ld.kind!r} has {th.size} parameters; the "
                                 f"compiled kernels take at most {MAX_LOAD_PARAMETERS}")
    table = np.zeros((len(loads), max([1] + [th.size for th in thetas])))
    for j, th in enumerate(thetas):
        table[j, :th.size] = th
    return np.array(slots, dtype=np.int64), table, extra


def _no_traction(R, t, theta):
    """An empty slot (never called)."""
    return 0.0


_SLOPES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def kernel_functions(plugin) -> tuple:
    """(traction, slope) of a plug-in as the kernels call them: its declared functions,
    the slope a compiled central difference of its traction when it declares none."""
    if plugin.traction_derivative is not None:
        return plugin.traction, plugin.traction_derivative
    if plugin not in _SLOPES:
        _SLOPES[plugin] = specialise(central_slope, {"_traction": plugin.traction})
    return plugin.traction, _SLOPES[plugin]


def _slot_defaults() -> list:
    fns = [kernel_functions(p) for p in SHIPPED_LOADS]
    fns += [(_no_traction, _no_traction)] * (LOAD_SLOTS - len(fns))
    return fns


(_traction_0, _slope_0), (_traction_1, _slope_1), (_traction_2, _slope_2), \
    (_traction_3, _slope_3), (_traction_4, _slope_4), (_traction_5, _slope_5), \
    (_traction_6, _slope_6), (_traction_7, _slope_7) = _slot_defaults()


def _load_traction(slot, theta, R, t):
    """F_ext(R, t; θ) [μ] of the load in ``slot``."""
    if slot == 0:
        return _traction_0(R, t, theta)
    if slot == 1:
        return _traction_1(R, t, theta)
    if slot == 2:
        return _traction_2(R, t, theta)
    if slot == 3:
        return _traction_3(R, t, theta)
    if slot == 4:
        return _traction_4(R, t, theta)
    if slot == 5:
        return _traction_5(R, t, theta)
    if slot == 6:
        return _traction_6(R, t, theta)
    return _traction_7(R, t, theta)


def _load_slope(slot, theta, R, t):
    """dF_ext/dR(R, t; θ) [μ/µm] of the load in ``slot``."""
    if slot == 0:
        return _slope_0(R, t, theta)
    if slot == 1:
        return _slope_1(R, t, theta)
    if slot == 2:
        return _slope_2(R, t, theta)
    if slot == 3:
        return _slope_3(R, t, theta)
    if slot == 4:
        return _slope_4(R, t, theta)
    if slot == 5:
        return _slope_5(R, t, theta)
    if slot == 6:
        return _slope_6(R, t, theta)
    return _slope_7(R, t, theta)


#: compiled (inlined into the kernels; rebound per run by :func:`load_bindings`)
load_traction = jit_formula(_load_traction)
load_slope = jit_formula(_load_slope)


def load_bindings(extra) -> tuple[tuple, tuple]:
    """(bindings, key) of a run's plug-ins beyond the shipped ones, ``extra`` (in slot
    order from ``len(SHIPPED_LOADS)``): the names ``_traction_k``/``_slope_k`` they are
    compiled under, and a key of their content (sources) for the cache of loops."""
    bindings, key = [], []
    for k, plugin in enumerate(extra, start=len(SHIPPED_LOADS)):
        traction, slope = kernel_functions(plugin)
        bindings += [(f"_traction_{k}", traction), (f"_slope_{k}", slope)]
        key.append((plugin.name, content_key(traction), content_key(slope)))
    return tuple(bindings), tuple(key)
