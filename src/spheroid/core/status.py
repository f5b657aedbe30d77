"""The one status vocabulary of a run: what happened, whether it is a result, what to do.

Every outcome of a simulation — in a :class:`~spheroid.Solution`, a sweep point, a fit
or posterior evaluation, the command line — is one of the values of :class:`RunStatus`.
A status is stored and compared as its plain string (``sol.status == "success"``);
``RunStatus(sol.status)`` gives its meaning, its fix and :attr:`RunStatus.ok`.

``success`` and ``vanished`` are results (a tumour shrinking to zero radius is a
legitimate outcome); every other status is a failure whose message says when, where and
what to change, and each distinct failure has its own status.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["RunStatus", "OK_STATUSES", "status_info"]


class RunStatus(StrEnum):
    """Outcome of one run (a ``str`` enumeration: each member equals its value).

    Attributes
    ----------
    ok : bool
        True for the legitimate outcomes ``success`` and ``vanished``.
    meaning : str
        What the status says happened.
    fix : str
        What to change (empty for the legitimate outcomes).
    """

    SUCCESS = "success"
    VANISHED = "vanished"
    BREAKDOWN = "breakdown"
    SOLVE_FAILED = "solve_failed"
    CFL_VIOLATED = "cfl_violated"
    STIFFNESS_VIOLATED = "stiffness_violated"
    STEP_CHANGE_VIOLATED = "step_change_violated"
    MAX_STEPS = "max_steps"
    INVALID = "invalid"
    ERROR = "error"
    CRASHED = "crashed"
    PENDING = "pending"

    @property
    def ok(self) -> bool:
        return self in (RunStatus.SUCCESS, RunStatus.VANISHED)

    @property
    def meaning(self) -> str:
        return _INFO[self][0]

    @property
    def fix(self) -> str:
        return _INFO[self][1]


_INFO: dict[RunStatus, tuple[str, str]] = {
    RunStatus.SUCCESS: ("reached the end time", ""),
    RunStatus.VANISHED: ("the tumour shrank to (numerically) zero radius: a legitimate "
                         "outcome; R = 0 after the vanishing time", ""),
    RunStatus.BREAKDOWN: ("a field became non-finite or a stretch non-positive, and no "
                          "smaller time step passed", "check the units of the inputs "
                          "(stresses in units of mu), refine the grid (N) or lower dt_max"),
    RunStatus.SOLVE_FAILED: ("the model's stage solve failed (a singular velocity system, "
                             "or a force balance without an elastic equilibrium)",
                             "check the load against the tissue's moduli (e.g. a pressure "
                             "above what the tissue can bear), or refine the grid (N)"),
    RunStatus.CFL_VIOLATED: ("a fixed time step violates the advection (CFL) bound",
                             "use a smaller fixed dt or automatic steps (dt = None)"),
    RunStatus.STIFFNESS_VIOLATED: ("a fixed time step is above the stability bound of the "
                                   "stiff explicit terms",
                                   "use a smaller fixed dt, automatic steps (dt = None) or "
                                   "the stiff scheme"),
    RunStatus.STEP_CHANGE_VIOLATED: ("a fixed time step changes R or an elastic stretch "
                                     "by more than max_step_change",
                                     "use a smaller fixed dt or automatic steps (dt = None)"),
    RunStatus.MAX_STEPS: ("the step budget ran out before the end time",
                          "raise max_steps, or use automatic steps"),
    RunStatus.INVALID: ("the inputs were refused (a parameter, load or option out of "
                        "range); R is NaN", "correct the input the message names"),
    RunStatus.ERROR: ("an unexpected exception; R is NaN",
                      "report it with the message and the configuration"),
    RunStatus.CRASHED: ("the worker process running this point died repeatedly (a sweep "
                        "point; e.g. killed for its memory)", "look at the message; run the "
                        "point alone to see what kills the process"),
    RunStatus.PENDING: ("not run yet (a sweep point still to do)", "resume the sweep"),
}

#: the statuses that are results, not failures
OK_STATUSES = frozenset(s.value for s in RunStatus if s.ok)


def status_info(status: str) -> RunStatus:
    """The :class:`RunStatus` of a status string, with a clear error for an unknown one."""
    try:
        return RunStatus(str(status))
    except ValueError:
        from .errors import ParameterError

        raise ParameterError(f"unknown status {status!r}; one of "
                             f"{', '.join(s.value for s in RunStatus)}") from None
