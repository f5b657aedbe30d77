"""Figures of a single :class:`~spheroid.Solution`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..radial.solution import FIELD_INFO, Solution

__all__ = ["plot_radius", "plot_profiles", "plot_solution", "load_label", "switch_times"]

_LABELS = {
    "gamma": r"growth rate $\gamma$ [1/day]",
    "sigma_N": r"normal stress average $\sigma_N$ [$\mu$]",
    "c": r"nutrient $c$ [$c_0$]",
    "fe_theta": r"hoop stretch $f_{e\theta}$ [-]",
    "fe_r": r"radial stretch $f_{er}$ [-]",
    "J_e": r"elastic volume ratio $J_e$ [-]",
    "v": r"velocity $v$ [µm/day]",
    "p": r"pressure $p$ [$\mu$]",
    "sigma_rr": r"$\sigma_{rr}$ [$\mu$]",
    "sigma_tt": r"$\sigma_{\theta\theta}$ [$\mu$]",
    "W": r"strain energy $W$ [$\mu$]",
    "J_g": r"growth volume ratio $J_g$ [-]",
}


def plot_radius(solutions: Solution | Sequence[Solution], labels: Sequence[str] | None = None,
                ax=None, **line_kw):
    """R(t) of one or several solutions (dense per-step trace; an elastic jump at a load
    switch of the compressible model shows as a vertical segment)."""
    from matplotlib.figure import Figure

    sols = [solutions] if isinstance(solutions, Solution) else list(solutions)
    fig = None
    if ax is None:
        fig = Figure(figsize=(5.0, 3.6), layout="constrained")
        ax = fig.add_subplot()
    for i, s in enumerate(sols):
        label = labels[i] if labels else None
        ls = line_kw.pop("linestyle", "-" if s.model == "incompressible" else "--")
        ax.plot(s.trace_t, s.trace_R, linestyle=ls, label=label, **line_kw)
    ax.set_xlabel("time [day]")
    ax.set_ylabel("radius R [µm]")
    if labels:
        ax.legend(fontsize="small")
    return fig if fig is not None else ax.figure


def plot_profiles(solution: Solution, name: str, times: Sequence[float] | None = None,
                  ax=None):
    """Profiles of field ``name`` against ξ = r/R at several saved times."""
    from matplotlib.figure import Figure

    fig = None
    if ax is None:
        fig = Figure(figsize=(5.0, 3.6), layout="constrained")
        ax = fig.add_subplot()
    if times is None:
        idx = np.unique(np.linspace(0, len(solution.t) - 1, 5).round().astype(int))
    else:
        # nearest saved time; at a load switch saved twice, the state after the jump
        idx = [int(np.flatnonzero(d == d.min())[-1])
               for d in (np.abs(solution.t - t) for t in times)]
    ls = "-" if solution.model == "incompressible" else "--"
    for i in idx:
        ax.plot(solution.xi, solution[name][i], ls, label=f"t = {solution.t[i]:g} d")
    ax.set_xlabel(r"normalised radius $\xi = r/R$")
    ax.set_ylabel(_LABELS.get(name, f"{name} [{FIELD_INFO.get(name, ('', ''))[1]}]"))
    ax.legend(fontsize="x-small")
    return fig if fig is not None else ax.figure


def load_label(load) -> str:
    """A short description of a load for titles, e.g. ``gel c_H = 0.32`` or
    ``gel c_H = 0.82 -> free at t = 26 d``."""
    from ..model.loads import Protocol

    def one(ld) -> str:
        d = ld.to_dict()
        kind = d.pop("kind")
        return kind + "".join(f" {k} = {v:g}" for k, v in d.items())

    if isinstance(load, Protocol):
        parts = [one(load.steps[0][1])]
        parts += [f"{one(ld)} at t = {t:g} d" for t, ld in load.steps[1:]]
        return " -> ".join(parts)
    return one(load)


def switch_times(load) -> list[float]:
    """Times [day] at which a load protocol switches (empty for a constant load)."""
    from ..model.loads import Protocol

    if isinstance(load, Protocol):
        return [float(t) for t, _ in load.steps[1:]]
    return []


def plot_solution(solution: Solution, *, parameter_set: str | None = None):
    """Overview: R(t) and the profiles of γ, σ_N, c and f_eθ (J_e if compressible).

    The title names the model, the load, the parameter set (``parameter_set``, else
    "explicit parameters") and R0; switch times of a load protocol are marked on every
    time axis; a failed run says so in red at the top, with its message.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 6.8), layout="constrained")
    axes = fig.subplots(2, 3)
    plot_radius(solution, ax=axes[0, 0])
    for i, t in enumerate(switch_times(solution.load)):
        axes[0, 0].axvline(t, color="0.4", linestyle=":", linewidth=1.0,
                           label="load switch" if i == 0 else None)
    if switch_times(solution.load):
        axes[0, 0].legend(fontsize="x-small")
    axes[0, 0].set_title(f"R(t): {solution.status}", fontsize="medium")
    names = ["gamma", "sigma_N", "c", "fe_theta",
             "J_e" if solution.model == "compressible" else "v"]
    for ax, name in zip(axes.flat[1:], names, strict=True):
        if name in solution.fields and len(solution.t):
            plot_profiles(solution, name, ax=ax)
        else:
            ax.set_axis_off()
    pset = parameter_set or "explicit parameters"
    title = (f"{solution.model} model, {load_label(solution.load)}, {pset}, "
             f"R0 = {solution.R0:g} um")
    if solution.ok:
        fig.suptitle(title, fontsize="medium")
    else:
        msg = " ".join(solution.message.split())
        if len(msg) > 150:
            msg = msg[:147] + "..."
        fig.suptitle(f"FAILED ({solution.status}): {title}\n{msg}", fontsize="medium",
                     color="firebrick")
    return fig
