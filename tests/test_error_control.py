"""Error control of the automatic step (``SolverOptions(rtol=...)``) and the batched saved
fields of the compressible model."""

import numpy as np
import pytest

import spheroid as sp
from spheroid import ParameterError, SolverOptions
from spheroid.radial.solvers.compressible import CompressibleModel

T1 = sp.parameter_set("table1-incompressible").parameters
T1C = sp.parameter_set("table1-compressible").parameters


def test_global_error_falls_linearly_with_rtol():
    """ARS(2,2,2) kept, Euler's local error ~ C dt^2 held at rtol: dt ~ rtol^(1/2), so the
    global error of R (second order in dt) falls like rtol^1. Observed order fitted over
    rtol = 1e-2 ... 3e-4 against a fine uniform-step run on the same grid."""
    ref = sp.simulate(T1, sp.Free(), 75.0, 20.0, options=SolverOptions(N=30, dt_max=0.002))
    rtols = np.array([1e-2, 3e-3, 1e-3, 3e-4])
    errs, steps = [], []
    for rt in rtols:
        sol = sp.simulate(T1, sp.Free(), 75.0, 20.0,
                          options=SolverOptions(N=30, dt_max=1.0, rtol=float(rt)))
        assert sol.ok
        errs.append(np.max(np.abs(sol.R / ref.R - 1.0)))
        steps.append(sol.stats["n_steps"])
    order = np.polyfit(np.log(rtols), np.log(errs), 1)[0]
    assert 0.8 < order < 1.4, (order, errs)
    step_order = np.polyfit(np.log(rtols), np.log(steps), 1)[0]
    assert -0.65 < step_order < -0.35, (step_order, steps)  # steps ~ rtol^(-1/2)
    assert errs[-1] < 1e-4


def test_steps_are_small_in_the_nutrient_transient_and_large_later():
    sol = sp.simulate(T1C, sp.Free(), 75.0, 30.0,
                      options=SolverOptions(N=20, dt_max=0.5, rtol=3e-4))
    dt = np.diff(sol.trace_t)
    early = dt[sol.trace_t[1:] < 0.1]
    late = dt[sol.trace_t[1:] > 20.0]
    assert early.max() < 0.2 * late.min()


@pytest.mark.parametrize("model", ["incompressible", "compressible"])
def test_error_control_same_on_both_backends(model):
    P = T1 if model == "incompressible" else T1C
    load = sp.Protocol.release(sp.Gel(0.32), 3.0)
    # the compressible model's two paths are those of the damped scheme
    sols = [sp.simulate(P, load, 60.0, 6.0, model=model,
                        options=SolverOptions(N=16, dt_max=0.5, rtol=1e-3, backend=b,
                                              mechanics="damped"))
            for b in ("numpy", "numba")]
    a, b = sols
    assert a.stats["backend"] == "numpy" and b.stats["backend"] == "numba"
    assert a.stats["n_steps"] == b.stats["n_steps"]
    assert a.stats["n_rejected"] == b.stats["n_rejected"] > 0
    np.testing.assert_allclose(a.trace_R, b.trace_R, rtol=1e-10)
    np.testing.assert_allclose(a.R, b.R, rtol=1e-10)


def test_rtol_refused_where_it_does_not_apply():
    with pytest.raises(ParameterError, match="'rtol'.*fixed dt"):
        SolverOptions(rtol=1e-3, dt=0.01)
    with pytest.raises(ParameterError, match="'rtol'.*euler"):
        SolverOptions(rtol=1e-3, scheme="euler")
    with pytest.raises(ParameterError, match="'rtol' must be a number in"):
        SolverOptions(rtol=0.5)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("load", [sp.Gel(0.32, R_ref=60.0), sp.Pressure(P_ext=0.5)])
def test_saved_fields_equal_the_models_own_kinematics(backend, load):
    """The saved fields (``output_fields_batch``, all saved times at once) agree with what
    the model computes for one state at a time: ``evaluate`` (γ and the velocity of the
    damped force balance) and its stresses. The damped scheme's fields (the quasi-static
    default interpolates its material grid to ξ: test_quasistatic.py)."""
    import spheroid.model.constitutive as cm

    opts = SolverOptions(N=16, backend=backend, mechanics="damped")
    sol = sp.simulate(T1C, load, 60.0, 3.0, options=opts)
    m = CompressibleModel(T1C, 16, opts)
    for j in range(sol.t.size):  # the state, rebuilt from the saved fields
        y = np.empty(m.size)
        for nm in ("fe_r", "fe_theta", "c", "g_r", "g_theta"):
            y[m.slices[nm]] = sol.fields[nm][j]
        y[-1] = sol.R[j]
        e = m.evaluate(y, load)
        s_rr, s_tt = m.stresses(e["fe_r"], e["fe_theta"])
        J = cm.elastic_jacobian(e["fe_r"], e["fe_theta"])
        expect = {"gamma": e["gamma"], "v": e["v"], "sigma_rr": s_rr, "sigma_tt": s_tt,
                  "J_e": J, "rho": 1.0 / J,
                  "W": cm.strain_energy_compressible(e["fe_r"], e["fe_theta"], T1C.K)}
        for name, val in expect.items():
            np.testing.assert_allclose(sol.fields[name][j], val, rtol=1e-12, atol=1e-14,
                                       err_msg=name)
