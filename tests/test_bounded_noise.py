"""Bounded noise models for fractions (beta, logit-normal; censored at the detection
floor): normalisation, recovery of a known precision, and their configuration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from spheroid.calibration.infer_settings import inference_settings
from spheroid.calibration.likelihood import (
    BOUNDED_NOISE_MODELS,
    NoiseModel,
    bounded_draw,
    bounded_loglike,
)
from spheroid.calibration.priors import noise_prior
from spheroid.core.errors import ConfigError

FLOOR = 0.01


@pytest.mark.parametrize("kind,scale", [("beta", 3.0), ("beta", 40.0), ("beta", 800.0),
                                        ("logit_normal", 0.2), ("logit_normal", 1.5)])
@pytest.mark.parametrize("mu", [0.0, 0.003, 0.2, 0.5, 0.9, 1.0])
def test_density_plus_censored_masses_integrate_to_one(kind, scale, mu):
    def dens(y):
        return math.exp(bounded_loglike(kind, [y], [mu], scale, FLOOR)[0])

    inside, _ = integrate.quad(dens, FLOOR, 1 - FLOOR, limit=200, epsabs=1e-11,
                               points=[min(max(mu, 2 * FLOOR), 1 - 2 * FLOOR)])
    masses = np.exp(bounded_loglike(kind, [0.0, 1.0], [mu, mu], scale, FLOOR))
    assert inside + masses.sum() == pytest.approx(1.0, abs=1e-6)


def test_beta_mean_is_the_model_fraction_and_nonfinite_model_is_impossible():
    mu, kappa = 0.3, 25.0
    m, _ = integrate.quad(lambda y: y * math.exp(bounded_loglike("beta", [y], [mu], kappa,
                                                                 1e-9)[0]), 1e-9, 1 - 1e-9)
    assert m == pytest.approx(mu, rel=1e-6)
    assert bounded_loglike("beta", [0.5], [np.nan], kappa, FLOOR)[0] == -np.inf


@pytest.mark.parametrize("kind,truth", [("beta", 40.0), ("logit_normal", 0.5)])
def test_known_precision_is_recovered_from_synthetic_fractions(kind, truth):
    """Fractions drawn around a varying model fraction (with zeros below the floor, as
    in the data): the maximum-likelihood precision lies within 4 standard errors of the
    truth, and the standard error is below 10 %."""
    rng = np.random.default_rng(3)
    mu = np.tile(np.linspace(0.005, 0.8, 40), 50)
    y = bounded_draw(kind, mu, truth, FLOOR, rng)
    assert (y == 0).sum() > 20 and (y >= 0).all() and (y <= 1).all()

    def nll(u):
        return -float(np.sum(bounded_loglike(kind, y, mu, math.exp(u), FLOOR)))

    u = optimize.minimize_scalar(nll, bounds=(math.log(truth) - 3, math.log(truth) + 3),
                                 method="bounded", options={"xatol": 1e-8}).x
    h = 1e-3
    se = 1.0 / math.sqrt((nll(u + h) - 2 * nll(u) + nll(u - h)) / h ** 2)  # of log scale
    assert se < 0.1
    assert abs(u - math.log(truth)) < 4 * se, (math.exp(u), truth, se)


def _noise(bounded, **kw):
    y = np.array([300.0, 320.0, 0.4, 0.0, 0.6, 0.1, 0.0])
    obs = np.array(["radius", "radius", "inhibited_fraction", "inhibited_fraction",
                    "inhibited_fraction", "necrotic_fraction", "necrotic_fraction"])
    return NoiseModel("gaussian", y, observables=obs, relative=obs == "radius",
                      bounded=bounded, **kw)


def test_noise_model_uses_the_bounded_model_for_its_observable_only():
    plain = _noise(None)
    nm = _noise({"inhibited_fraction": "beta", "necrotic_fraction": "logit_normal"})
    assert nm.parameter_names == ["sigma", "kappa_inhibited_fraction",
                                  "s_logit_necrotic_fraction"]
    m = np.array([310.0, 310.0, 0.45, 0.05, 0.5, 0.12, 0.02])
    ll = nm.pointwise(m, [0.05, 30.0, 0.7])
    np.testing.assert_allclose(ll[:2], plain.pointwise(m, [0.05, 0.1, 0.1])[:2])
    np.testing.assert_allclose(ll[2:5], bounded_loglike("beta", nm.R_data[2:5], m[2:5],
                                                        30.0, FLOOR))
    np.testing.assert_allclose(ll[5:], bounded_loglike("logit_normal", nm.R_data[5:], m[5:],
                                                       0.7, FLOOR))
    rep = nm.replicate(m, [0.05, 30.0, 0.7], np.random.default_rng(0))
    assert ((rep[2:] >= 0) & (rep[2:] <= 1)).all()
    assert noise_prior("kappa_inhibited_fraction", {}).low == 1.0
    assert noise_prior("s_logit_necrotic_fraction", {}).high == 10.0


def test_bounded_noise_configuration_errors():
    with pytest.raises(ConfigError, match="needs a fraction"):
        _noise({"radius": "beta"})
    with pytest.raises(ConfigError, match="no curve measures 'necrotic_radius'"):
        _noise({"necrotic_radius": "beta"})
    with pytest.raises(ConfigError, match="allowed: beta, logit_normal"):
        _noise({"inhibited_fraction": "gamma"})
    with pytest.raises(ConfigError, match="fraction_floor"):
        _noise({"inhibited_fraction": "beta"}, floor=0.7)
    s = inference_settings({"noise_by_observable": {"inhibited_fraction": "beta"},
                            "fraction_floor": 0.02})
    assert s.noise_by_observable == {"inhibited_fraction": "beta"}
    assert s.fraction_floor == 0.02 and set(BOUNDED_NOISE_MODELS) == {"beta", "logit_normal"}
    with pytest.raises(ConfigError, match="noise_by_observable.necrotic_fraction"):
        inference_settings({"noise_by_observable": {"necrotic_fraction": "normal"}})
