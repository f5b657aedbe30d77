"""The ``[growth]`` table of run configurations: parsing, validation, refusal, round trip."""

from __future__ import annotations

import pytest

from spheroid.cli import main
from spheroid.core.errors import ConfigError
from spheroid.io.config import GROWTH_KEYS, load_config

BASE = """
model = "{model}"
parameter_set = "table1-{model}"
[initial]
R0 = 75.0
[load]
kind = "free"
[time]
t_end = 2.0
[solver]
N = 20
"""


def _cfg(tmp_path, growth: str, model: str = "incompressible", name: str = "c.toml"):
    path = tmp_path / name
    path.write_text(BASE.format(model=model) + growth)
    return path


def test_growth_table_sets_law_and_fills_defaults(tmp_path):
    cfg = load_config(_cfg(tmp_path, '[growth]\nlaw = "garcia2017"\ng0 = 0.05\n'))
    assert cfg.growth == "garcia2017"
    assert cfg.growth_parameters == {"g0": 0.05, "g_sigma": 0.5}  # g_sigma: the default
    assert cfg.growth_law.name == "garcia2017"
    again = load_config(_cfg(tmp_path, "", name="x.toml").parent / "x.toml")
    assert again.growth == "paper" and again.growth_parameters == {}
    # the resolved configuration round-trips, [growth] included
    (tmp_path / "rt.toml").write_text(cfg.to_toml())
    assert load_config(tmp_path / "rt.toml") == cfg
    assert "law" in GROWTH_KEYS


def test_paper_law_is_the_config_without_growth(tmp_path):
    with_table = load_config(_cfg(tmp_path, '[growth]\nlaw = "paper"\n'))
    without = load_config(_cfg(tmp_path, "", name="plain.toml"))
    assert with_table == without


@pytest.mark.parametrize("growth, match", [
    ('[growth]\nlaw = "garcia"\n', "did you mean 'garcia2017'"),
    ('[growth]\nlaw = "garcia2017"\ng_0 = 0.1\n', "unknown key in \\[growth\\].*'g_0'.*g0"),
    ('[growth]\nlaw = "garcia2017"\ng0 = -1.0\n', "'g0' = -1.0 is not allowed"),
    ('[growth]\nlaw = 3\n', "'law' must be a string"),
    ('[growth]\nlaw = "budday2015"\n', "not to model = 'incompressible'.*J_e - 1"),
    ('[growth]\nlaw = "nosuchmodule_abc:LAW"\n', "does not run code unless you allow"),
])
def test_bad_growth_tables_are_refused_with_the_reason(tmp_path, growth, match):
    with pytest.raises(ConfigError, match=match):
        load_config(_cfg(tmp_path, growth))


def test_refusal_through_the_cli_is_exit_2_without_traceback(tmp_path, capsys):
    path = _cfg(tmp_path, '[growth]\nlaw = "budday2015"\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "budday2015" in err and "compressible" in err
    assert not (tmp_path / "out").exists()


def test_budday2015_is_accepted_for_the_compressible_model(tmp_path):
    cfg = load_config(_cfg(tmp_path, '[growth]\nlaw = "budday2015"\nG_w = 0.5\n',
                           model="compressible"))
    assert cfg.growth_parameters == {"G_w": 0.5, "J_crit": 1.0, "one_sided": 0.0}
