"""The generated configuration reference lists exactly the keys the TOML readers accept.

The accepted keys are probed from the readers' behaviour, not from their constants: a
configuration with an unknown key in a table is refused with a message that lists the
allowed keys; that list must equal the documented keys of that table, and every
documented key must appear in the rendered page with a meaning.
"""

from __future__ import annotations

import copy
import re

import pytest

from spheroid.cli._config_reference import UNDOCUMENTED, reference_markdown, reference_tables
from spheroid.core.errors import ConfigError

BAD = "zz_not_a_key"

RUN = {"model": "incompressible", "parameter_set": "table1-incompressible",
       "parameters": {"eta": 0.8}, "initial": {"R0": 50.0},
       "load": {"kind": "gel", "c_H": 0.32}, "time": {"t_end": 1.0}, "solver": {"N": 20}}
FIT = {"model": "incompressible", "parameter_set": "table1-incompressible",
       "solver": {"N": 20},
       "stage": [{"name": "s", "parameters": {"c_H": {"low": 0.1, "high": 1.0}},
                  "search": {"method": "grid"},
                  "curves": [{"dataset": "helmlinger1997-fig1a", "condition": "gel-0.7%",
                              "load": {"kind": "gel", "c_H": "c_H"}}]}]}


def _allowed(exc: Exception) -> set[str]:
    """The key names a reader's 'unknown key' message lists as allowed."""
    m = re.search(r"(?:Valid|allowed): (.*)$|or \{(.*)\}$", str(exc))
    assert m, f"message does not list the allowed keys: {exc}"
    return {k.strip().strip("'\"") for k in (m.group(1) or m.group(2)).split(",")}


def _documented(reader: str, name: str) -> set[str]:
    tables = [t for t in reference_tables() if t.reader == reader and t.name == name]
    assert len(tables) == 1, (reader, name)
    return set(tables[0].keys)


def _probe(read, config, *path):
    """Insert BAD at ``path`` of ``config``; return the keys the reader says it allows."""
    cfg = copy.deepcopy(config)
    table = cfg
    for p in path:
        table = table[p]
    table[BAD] = 1.0
    with pytest.raises(ConfigError) as info:
        read(cfg)
    return _allowed(info.value)


def _run(cfg):
    from spheroid.io.config import load_config

    return load_config(cfg)


@pytest.mark.parametrize("name, path", [
    ("", ()),
    ("parameters", ("parameters",)),
    ("initial", ("initial",)),
    ("time", ("time",)),
    ("solver", ("solver",)),
])
def test_run_tables_document_exactly_the_accepted_keys(name, path):
    assert _probe(_run, RUN, *path) == _documented("run", name)


def test_run_load_and_protocol_keys_are_documented():
    documented = _documented("run", "load")
    accepted: set[str] = set()
    for kind, extra in (("free", {}), ("pressure", {"P_ext": 0.1}), ("gel", {"c_H": 0.3})):
        cfg = dict(RUN, load={"kind": kind, **extra})
        accepted |= _probe(_run, cfg, "load")
    accepted |= _probe(_run, dict(RUN, load={"condition": "gel-1%"}), "load")
    assert accepted == documented
    steps = _documented("run", "protocol")
    assert steps == (documented - {"removed_at", "applied_at"}) | {"t"}
    # a protocol step accepts exactly those keys
    cfg = dict(RUN)
    del cfg["load"]
    for kind, extra in (("free", {}), ("pressure", {"P_ext": 0.1}), ("gel", {"c_H": 0.3})):
        cfg["protocol"] = [{"t": 0.0, "kind": kind, **extra}]
        assert _probe(_run, cfg, "protocol", 0) - {"removed_at", "applied_at"} <= steps


def test_run_growth_tables_document_every_law_parameter():
    from spheroid.model.growth import growth_law, growth_laws

    assert _probe(_run, dict(RUN, growth={"law": "paper"}), "growth") >= {"law"}
    for name in growth_laws():
        model = "compressible" if "incompressible" not in growth_law(name).models \
            else "incompressible"
        cfg = dict(RUN, model=model, growth={"law": name})
        if model == "compressible":
            cfg["parameters"] = {"K": 10.0}
        accepted = _probe(_run, cfg, "growth")
        assert accepted == {"law"} | _documented("run", f"growth.{name}"), name
    assert _documented("run", "growth") == {"law"}


def _fit(cfg):
    from spheroid.calibration.config import load_fit_config

    return load_fit_config(cfg)


@pytest.mark.parametrize("name, path", [
    ("", ()),
    ("solver", ("solver",)),
    ("stage", ("stage", 0)),
    ("stage.parameters.NAME", ("stage", 0, "parameters", "c_H")),
    ("stage.curves", ("stage", 0, "curves", 0)),
])
def test_fit_tables_document_exactly_the_accepted_keys(name, path):
    assert _probe(_fit, FIT, *path) == _documented("fit", name)


def test_fit_search_and_load_keys_are_documented():
    documented = _documented("fit", "stage.search")
    assert _probe(_fit, FIT, "stage", 0, "search") == documented
    from spheroid.calibration.problem import LoadSpec
    from spheroid.io.config import SWITCH_KEYS

    load = {"kind"} | {k for ks in LoadSpec._KEYS.values() for k in ks}
    load |= {k for ks in LoadSpec._OPTIONAL.values() for k in ks} | set(SWITCH_KEYS)
    assert load == _documented("fit", "stage.curves.load")


def _equilibrium(cfg):
    from spheroid.cli.equilibrium import read_config

    return read_config(cfg)


def test_equilibrium_tables_document_exactly_the_accepted_keys():
    base = dict(RUN, equilibrium={"N": 200}, grid={"k": [2.5], "c_H": [0.3]})
    base.pop("time")
    base.pop("solver")
    assert _probe(_equilibrium, base, "equilibrium") == _documented("equilibrium",
                                                                    "equilibrium")
    assert _probe(_equilibrium, base, "grid") == _documented("equilibrium", "grid")


def test_sweep_tables_document_exactly_the_accepted_keys():
    from spheroid.sweeps import design_from_config

    sweep = {"design": "grid", "parameters": {"k": {"min": 1.0, "max": 2.0, "num": 2}}}
    assert _probe(design_from_config, sweep) == _documented("sweep", "sweep")
    got = _probe(design_from_config, sweep, "parameters", "k")
    assert got == _documented("sweep", "sweep.parameters.NAME")


def test_every_key_has_a_meaning_and_appears_on_the_page():
    page = reference_markdown()
    for t in reference_tables():
        for key, doc in t.keys.items():
            assert doc.meaning and doc.meaning != UNDOCUMENTED, (t.reader, t.title, key)
            assert f"| `{key}` |" in page, (t.reader, t.title, key)


def test_probe_catches_an_undocumented_key(monkeypatch):
    """The comparison can fail: a key the reader accepts but the page lacks is caught."""
    import spheroid.io.config as config

    monkeypatch.setattr(config, "_INITIAL_KEYS", (*config._INITIAL_KEYS, "R_new"))
    assert _probe(_run, RUN, "initial") != {"R0"}


def test_scheduler_table_documents_exactly_the_accepted_keys():
    from spheroid.sweeps.cluster import scheduler_from_config

    table = {"kind": "slurm", "memory": "4GB"}
    assert _probe(scheduler_from_config, table) == _documented("scheduler", "scheduler")
