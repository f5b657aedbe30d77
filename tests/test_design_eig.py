"""Expected information gain: the linear-Gaussian model, where the EIG is known exactly,
recovered within the estimator's standard error; the bound EIG <= log M."""

from __future__ import annotations

import math

import numpy as np

from spheroid.calibration.eig import information_gain, loglik_matrix, synthetic_data


def _linear_case(M, seed, sigma=0.5):
    rng = np.random.default_rng(seed)
    Sp = np.array([[1.0, 0.6], [0.6, 0.8]])
    J = np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0], [1.0, -1.0]])
    theta = rng.multivariate_normal([0.0, 0.0], Sp, size=M)
    G = 100.0 + theta @ J.T
    Sn = sigma ** 2 * np.eye(J.shape[0])
    exact = 0.5 * np.linalg.slogdet(np.eye(2) + Sp @ J.T @ np.linalg.inv(Sn) @ J)[1]
    post = np.linalg.inv(np.linalg.inv(Sp) + J.T @ J / sigma ** 2)
    return rng, theta, G, np.full(M, sigma), exact, Sp, post


def test_linear_gaussian_eig_is_recovered_within_its_error():
    rng, theta, G, sig, exact, Sp, post = _linear_case(3000, 0)
    Y = synthetic_data(G, sig, "absolute", 1, rng)
    L = loglik_matrix(Y, G, sig, "absolute", 1)
    res = information_gain(L, theta)
    # nested MC with reuse: a lower bound whose O(1/M) bias is far below its error here
    assert abs(res["eig"] - exact) < 3 * res["eig_se"], (res["eig"], exact, res["eig_se"])
    assert 0.01 < res["eig_se"] < 0.1 and not res["saturated"]
    # interest = both parameters: the Gaussian estimate is exact for a linear model
    assert abs(res["eig_interest"] - exact) < max(3 * res["eig_interest_se"], 0.05)
    # 90 % widths shrink by sqrt(posterior / prior variance)
    ratio = np.sqrt(np.diag(post) / np.diag(Sp))
    assert np.allclose(res["width_ratio"], ratio, rtol=0.1), (res["width_ratio"], ratio)
    # a linear-Gaussian posterior's width does not depend on the data: the ratio one
    # experiment gives scatters only by the importance weights' Monte-Carlo noise
    sd = np.asarray(res["width_ratio_sd"])
    assert np.all(sd > 0) and np.all(sd < 0.15 * ratio), (sd, ratio)


def test_replicates_add_information_as_a_smaller_noise():
    """r replicates of noise sigma carry the information of one of sigma / sqrt(r)."""
    rng, theta, G, sig, _, Sp, _ = _linear_case(2000, 1)
    J = np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0], [1.0, -1.0]])
    exact4 = 0.5 * np.linalg.slogdet(np.eye(2) + Sp @ J.T @ J * 4 / 0.5 ** 2)[1]
    Y = synthetic_data(G, sig, "absolute", 4, rng)
    res = information_gain(loglik_matrix(Y, G, sig, "absolute", 4))
    assert abs(res["eig"] - exact4) < 3 * res["eig_se"] + 0.05, (res["eig"], exact4)


def test_the_estimate_never_exceeds_log_m():
    rng, theta, G, sig, exact, _, _ = _linear_case(200, 2, sigma=1e-3)
    Y = synthetic_data(G, sig, "absolute", 1, rng)
    res = information_gain(loglik_matrix(Y, G, sig, "absolute", 1))
    assert exact > math.log(200) + 2          # the true EIG is far above log M ...
    assert res["eig"] <= math.log(200) + 1e-12 and res["saturated"]   # ... and it says so


def test_relative_noise_likelihood_is_the_normal_density():
    from scipy.stats import norm

    G = np.array([[100.0, 200.0], [110.0, 190.0]])
    sig = np.array([0.05, 0.1])
    Y = np.array([[102.0, 195.0]])
    L = loglik_matrix(Y, G, sig, "relative", 1)
    for k in range(2):
        want = np.sum(norm.logpdf(Y[0], G[k], sig[k] * G[k]))
        assert math.isclose(L[0, k], want, rel_tol=1e-12)
