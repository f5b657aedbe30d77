"""The convergence rule catches what one chain cannot see: independent runs that sample
different regions (split-R-hat across runs) and slow mixing along a ridge (tau on the
principal axes)."""

from __future__ import annotations

import numpy as np
import pytest

from spheroid.calibration.sampler import principal_axes, run_emcee, split_rhat_across_runs

pytest.importorskip("emcee")
pytest.importorskip("arviz")


class _TwoModes:
    """Two narrow Gaussians at x = -4 and x = +4 (sd 0.3): a walker ensemble started in
    one never visits the other, and each run passes the tau rule on its own."""

    ndim = 2

    def __call__(self, U):
        U = np.atleast_2d(U)
        a = -0.5 * np.sum((U - [4.0, 0.0]) ** 2, axis=1) / 0.09
        b = -0.5 * np.sum((U + [4.0, 0.0]) ** 2, axis=1) / 0.09
        return np.logaddexp(a, b)


def _run(tmp_path, name, centre, seed):
    rng = np.random.default_rng(seed)
    return run_emcee(_TwoModes(), lambda: np.asarray(centre) + 0.1 * rng.standard_normal(
        (12, 2)), walkers=12, seed=seed, checkpoint=tmp_path / f"{name}.npz", meta={},
        check_every=50, progress=False, moves="stretch", max_evaluations=60_000,
        tau_factor=20.0)


def test_runs_in_different_modes_are_not_converged(tmp_path):
    from spheroid.calibration.infer import _MultiRun

    a = _run(tmp_path, "a", [4.0, 0.0], 0)
    b = _run(tmp_path, "b", [-4.0, 0.0], 1)
    assert a.converged and b.converged          # each run alone looks converged ...
    multi = _MultiRun([a, b], 1.01, ["x", "y"])
    assert not multi.converged                  # ... together they disagree
    assert multi.rhat[0] > 1.5 and "split-R-hat" in multi.reason
    same = _MultiRun([a, _run(tmp_path, "c", [4.0, 0.0], 2)], 1.01, ["x", "y"])
    assert same.converged, same.reason
    assert np.all(same.rhat < 1.01)


def test_principal_axes_follow_a_ridge():
    rng = np.random.default_rng(0)
    # log eta + log k = const up to a small spread: the ridge eta k = const
    s = rng.standard_normal((4000, 1))
    chain = np.concatenate([s + 0.01 * rng.standard_normal((4000, 1)),
                            -s + 0.01 * rng.standard_normal((4000, 1))], axis=1)
    axes = principal_axes(chain.reshape(2000, 2, 2))
    long = axes[:, 0] / np.linalg.norm(axes[:, 0])
    assert abs(abs(long @ np.array([1.0, -1.0]) / np.sqrt(2)) - 1) < 1e-3


def test_split_rhat_of_identical_distributions_is_one():
    rng = np.random.default_rng(3)
    runs = [rng.standard_normal((8, 500, 2)) for _ in range(3)]
    assert np.all(split_rhat_across_runs(runs) < 1.01)
    runs[1] = runs[1] + 0.5
    assert split_rhat_across_runs(runs)[0] > 1.02     # half a standard deviation apart


def _iid_run(rng, shift, tau=1.0, steps=2000, walkers=32):
    from spheroid.calibration.sampler import SamplerRun

    chain = rng.standard_normal((steps, walkers, 2)) + [shift, 0.0]
    return SamplerRun(chain=chain, log_prob=np.zeros((steps, walkers)),
                      acceptance=np.full(walkers, 0.3), converged=True, reason="tau rule",
                      tau=np.full(2, tau), tau_history=[], discard=0, thin=1,
                      evaluations=steps * walkers, wall_s=1.0,
                      tau_principal=np.full(2, tau))


def test_runs_a_fifth_of_a_standard_deviation_apart_are_caught_by_their_medians():
    """Split-R-hat across two runs offset by 0.2 sd (as the paper's gel-fit chains were
    along the eta k ridge) stays below 1.01; their medians differ by ~9 Monte-Carlo
    standard errors (64,000 independent draws each): not converged."""
    from spheroid.calibration.infer import _MultiRun
    from spheroid.calibration.sampler import MEDIAN_Z_MAX, median_offsets

    rng = np.random.default_rng(5)
    a, b = _iid_run(rng, 0.0), _iid_run(rng, 0.2)
    multi = _MultiRun([a, b], 1.01, ["x", "y"])
    assert np.all(multi.rhat < 1.01)                # R-hat alone would pass them
    assert not multi.converged and "Monte-Carlo standard errors" in multi.reason
    assert multi.median_z[0] > 2 * MEDIAN_Z_MAX and multi.median_z[1] < MEDIAN_Z_MAX
    # the same offset is within the error a slowly mixing run claims (tau = 400)
    slow = median_offsets([_iid_run(rng, 0.0, tau=400.0), _iid_run(rng, 0.2, tau=400.0)])
    assert slow[0] < MEDIAN_Z_MAX
    same = _MultiRun([a, _iid_run(rng, 0.0)], 1.01, ["x", "y"])
    assert same.converged, same.reason


def test_a_resumed_run_whose_budget_ran_out_returns_the_stored_chain(tmp_path):
    """Re-running into the folder of a run stopped by its wall-time budget, with that
    budget, samples nothing and returns the stored chain with its tau and burn-in (it
    used to fail on the principal-axis tau, computed only inside the sampling loop)."""
    rng = np.random.default_rng(0)

    def run(max_wall_s):
        return run_emcee(_TwoModes(), lambda: np.array([4.0, 0.0]) + 0.1 * rng.standard_normal(
            (12, 2)), walkers=12, seed=0, checkpoint=tmp_path / "r.npz", meta={},
            check_every=50, progress=False, moves="stretch", max_evaluations=1200,
            max_wall_s=max_wall_s)

    first = run(np.inf)                     # stopped by the evaluation budget: 99 steps
    again = run(0.0)                        # resumed with no budget left: no new step
    assert again.chain.shape == first.chain.shape and not again.converged
    assert np.array_equal(again.chain, first.chain)
    assert np.all(np.isfinite(again.tau_principal)) and again.discard == first.discard
