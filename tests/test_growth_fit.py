"""Growth laws in fit configurations and the model-comparison machinery."""

from __future__ import annotations

import math

import pytest

from spheroid.calibration.compare_laws import GROUPS, akaike_weights, comparison_names
from spheroid.calibration.config import load_fit_config, paper_fit_path
from spheroid.calibration.fit import stage_problem
from spheroid.core.errors import ConfigError
from spheroid.model.growth import SHIPPED_LAWS, growth_law

FIT = """
model = "{model}"
parameter_set = "table1-{model}"
[growth]
law = "{law}"
[[stage]]
name = "fit"
[stage.parameters]
{free}
[[stage.curves]]
dataset = "helmlinger1997-fig1a"
condition = "free"
"""


def test_every_law_has_a_comparison_config_per_group():
    names = comparison_names()
    for g in GROUPS:
        for law in SHIPPED_LAWS:
            cfg = load_fit_config(paper_fit_path(names[(g, law)]))
            assert cfg.growth == law
            problem = stage_problem(cfg, cfg.stages[0], {})
            assert problem.growth == law
            fitted = set(problem.names)
            own = set(growth_law(law).parameter_names)
            assert own & fitted or law == "paper"
            # every law parameter is fitted or fixed, so the fit is fully specified
            assert own <= fitted | set(problem.fixed)
            assert problem.n == (28 if g == "gel" else 44)


def test_law_parameters_are_fitted_like_any_other(tmp_path):
    path = tmp_path / "f.toml"
    path.write_text(FIT.format(model="incompressible", law="garcia2017",
                               free="g0 = { low = 0.01, high = 0.5 }\ng_sigma = 0.2"))
    cfg = load_fit_config(path)
    problem = stage_problem(cfg, cfg.stages[0], {})
    assert problem.names == ["g0"]
    values = problem.values([0.07])
    assert problem.growth_parameters(values) == {"g0": 0.07, "g_sigma": 0.2}
    # the law is part of the cache fingerprint
    other = stage_problem(load_fit_config(_plain(tmp_path)), cfg.stages[0], {})
    assert other.fingerprint() != problem.fingerprint()


def _plain(tmp_path):
    p = tmp_path / "plain.toml"
    p.write_text(FIT.format(model="incompressible", law="paper",
                            free="eta = { low = 0.1, high = 2.0 }"))
    return p


@pytest.mark.parametrize("law, model, free, match", [
    ("garcia2017", "incompressible", "g0 = { low = -1.0, high = 0.5, scale = \"linear\" }",
     "leave the range"),
    ("budday2015", "incompressible", "G_w = { low = 0.1, high = 2.0 }",
     "not to model = 'incompressible'"),
    ("nope", "incompressible", "eta = { low = 0.1, high = 2.0 }", "is unknown"),
])
def test_bad_growth_in_fit_configs_is_refused(tmp_path, law, model, free, match):
    path = tmp_path / "f.toml"
    path.write_text(FIT.format(model=model, law=law, free=free))
    with pytest.raises(ConfigError, match=match):
        load_fit_config(path)


def test_akaike_weights_hand_values():
    delta, w = akaike_weights([10.0, 12.0, math.inf, None])
    assert delta[:2] == [0.0, 2.0] and math.isinf(delta[2])
    e = math.exp(-1.0)
    assert w[0] == pytest.approx(1 / (1 + e), rel=1e-14)
    assert w[1] == pytest.approx(e / (1 + e), rel=1e-14)
    assert w[2] == 0.0 and w[3] == 0.0
    assert sum(w) == pytest.approx(1.0, abs=1e-15)


def test_comparison_end_to_end_on_a_tiny_budget(tmp_path):
    """Two laws on the pressure group with a tiny search: table, weights, fate, figure."""
    from spheroid.calibration.compare_laws import run_comparison

    rows = run_comparison(tmp_path, groups=("pressure",), laws=("garcia2017", "paper"),
                          search={"starts": 0, "max_nfev": 1, "polish": False},
                          t_long=20.0)
    assert [r["law"] for r in rows] == ["garcia2017", "paper"]
    assert sum(r["weight"] for r in rows) == pytest.approx(1.0)
    assert min(r["dAICc"] for r in rows) == 0.0
    by = {r["law"]: r for r in rows}
    assert by["paper"]["AICc"] < by["garcia2017"]["AICc"]  # seeded at the paper's values
    assert by["garcia2017"]["free_growth"] == "grows"
    text = (tmp_path / "comparison.md").read_text()
    assert "garcia2017" in text and "ΔAICc" in text
    assert (tmp_path / "fits_pressure.png").stat().st_size > 0
    assert (tmp_path / "pressure" / "paper" / "summary.json").is_file()
