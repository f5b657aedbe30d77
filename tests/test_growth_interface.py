"""The growth-law interface: registry, parameter validation, the paper law."""

import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model import constitutive as cm
from spheroid.model.growth import GrowthLaw, LawParameter, growth_law, growth_laws, tumour_array


def test_paper_law_is_the_constitutive_formula_for_both_models():
    law = growth_law("paper")
    fe_t = np.linspace(0.8, 1.1, 7)
    c = np.linspace(0.2, 1.0, 7)
    p = np.linspace(-0.3, 0.9, 7)
    inc = sp.parameter_set("table1-incompressible").parameters
    fe_r = cm.fe_r_incompressible(fe_t)
    g, G_rr, G_tt = law.rates(c, 1.0, 1.0, fe_r, fe_t, 0 * c, 0 * c, p, 1.0, 0 * c, 80.0,
                              tumour_array(inc.replace(beta=0.3)), law.theta())
    np.testing.assert_array_equal(g, cm.growth_rate_incompressible(c, p, fe_r, fe_t,
                                                                    inc.eta, inc.k))
    np.testing.assert_allclose(G_rr + 2 * G_tt, 0.0, atol=1e-15)
    assert np.any(G_rr != 0.0)
    comp = sp.parameter_set("table1-compressible").parameters
    fe_r = np.linspace(1.05, 0.9, 7)
    g, _, _ = law.rates(c, fe_r * fe_t**2, 1.0, fe_r, fe_t, 0 * c, 0 * c, p, 1.0, 0 * c, 80.0,
                        tumour_array(comp), law.theta())
    np.testing.assert_array_equal(g, cm.growth_rate_compressible(c, fe_r, fe_t, comp.eta,
                                                                  comp.k, comp.K))


def test_registry_names_unknown_laws_and_suggests():
    assert "paper" in growth_laws()
    with pytest.raises(ParameterError, match="did you mean 'paper'"):
        growth_law("papr")


def test_law_parameters_are_validated_by_name_and_range():
    law = GrowthLaw(name="const-test", rates=lambda *a: (0.0, 0.0, 0.0),
                    parameters=(LawParameter("g0", "1/day", "rate", 0.1, (0.0, 1.0)),),
                    models=("compressible",), refusal="it needs J_e")
    np.testing.assert_array_equal(law.theta({"g0": 0.5}), [0.5])
    np.testing.assert_array_equal(law.theta(), [0.1])
    with pytest.raises(ParameterError, match="'g0' = 2"):
        law.theta({"g0": 2})
    with pytest.raises(ParameterError, match="no parameter 'g1'"):
        law.theta({"g1": 0.2})
    with pytest.raises(ParameterError, match="not to model = 'incompressible': it needs J_e"):
        law.require_model("incompressible")
    assert law.ignored() == ()  # uses eta, k, beta (the default); K is never ignored
    assert math.isnan(tumour_array(sp.parameter_set("table1-incompressible").parameters)[5])
