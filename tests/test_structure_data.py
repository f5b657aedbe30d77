"""Structure data readers: long format and Browning format, replicates, dropped rows
reported, bad data refused naming line and column; the bundled 983b dataset."""

from __future__ import annotations

import numpy as np
import pytest

from spheroid.core.errors import DataError
from spheroid.io.data.structure import (
    list_structure_datasets,
    load_browning,
    load_long_csv,
    load_structure_dataset,
    structure_dataset_info,
)


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


LONG = """time,observable,value,condition,replicate,unit
1,radius,100,a,s1,um
1,radius,104,a,s2,um
1,inhibited_fraction,0.2,a,s1,1
1,necrotic_fraction,0.1,a,s1,1
2,radius,120,a,s1,um
2,radius,0,a,s2,um
2,radius,,a,s3,um
3,radius,140,b,s1,um
"""


def test_long_format_keeps_replicates_and_reports_dropped_rows(tmp_path):
    ds = load_long_csv(_write(tmp_path, "d.csv", LONG))
    assert ds.conditions == ["a", "b"]
    r = ds.get("a", "radius")
    assert r.n == 3 and list(r.t) == [1, 1, 2]          # two spheroids at t = 1
    assert list(r.t_unique) == [1, 2] and list(r.inverse) == [0, 0, 1]
    assert r.R0 == pytest.approx(102.0)                  # median at the first time
    assert ds.get("a", "inhibited_fraction").values[0] == 0.2
    reasons = {d["reason"]: d["count"] for d in ds.dropped}
    assert reasons == {"radius = 0 (no spheroid detected)": 1, "radius: value missing": 1}
    with pytest.raises(DataError, match="not the radius: give the initial radius R0"):
        _ = ds.get("a", "necrotic_fraction").R0


@pytest.mark.parametrize("bad, match", [
    (LONG.replace("0.2,a,s1,1", "1.2,a,s1,1"),
     r"line 4, column 'value': inhibited_fraction = 1.2 is outside \[0, 1\]"),
    (LONG.replace("0.1,a,s1,1", "0.3,a,s1,1"),
     r"line 5, column 'value': the necrotic core .* R_n > R_i"),
    (LONG.replace("time,observable", "t,observable"), r"line 1: missing column 'time'"),
    (LONG.replace("2,radius,120,a,s1,um", "2,radius,0.12,a,s1,mm"),
     r"line 6, column 'unit': 'mm' is not the unit of radius"),
    (LONG.replace("2,radius,120,a,s1,um", "2,radius,120,a,s1,micron"),
     r"line 6, column 'unit': mixed units for radius: 'micron' here, 'um' on line 2"),
    (LONG.replace("1,radius,104", "1,radius,abc"), r"line 3, column 'value': not a number"),
    (LONG.replace("3,radius,140,b", "3,radiuss,140,b"),
     r"line 9, column 'observable': unknown observable 'radiuss'.*did you mean 'radius'"),
    (LONG + "3,inhibited_radius,50,b,s1,um\n3,necrotic_radius,60,b,s1,um\n",
     r"line 11, column 'value': the necrotic core \(necrotic_radius = 60\) is larger than "
     r"the inhibited region \(inhibited_radius = 50, line 10, column 'value'\).*R_n > R_i"),
    (LONG.replace("observable,value,", "observable,val,"), r"line 1: missing column 'value'"),
])
def test_long_format_bad_data_name_line_and_column(tmp_path, bad, match):
    with pytest.raises(DataError, match=match):
        load_long_csv(_write(tmp_path, "bad.csv", bad))


BROWNING = """CellLine,InitialCondition,Day,R,ϕ,η
983b,2500,1,50,0,0
983b,2500,3,150,0.1,0.0
983b,2500,3,160,0.2,0.05
983b,2500,4,0,0,0
983b,5000,3,NaN,0.1,0
983b,5000,3,200,0.5,0.2
"""


def test_browning_format_reads_structure_and_drops_forming_aggregates(tmp_path):
    ds = load_browning(_write(tmp_path, "c.csv", BROWNING))
    assert ds.conditions == ["2500", "5000"]
    assert set(ds.observables) == {"radius", "inhibited_fraction", "necrotic_fraction"}
    assert ds.get("2500", "radius").n == 2
    assert list(ds.get("2500", "necrotic_fraction").values) == [0.0, 0.05]
    reasons = {d["reason"]: (d["count"], d["lines"]) for d in ds.dropped}
    assert reasons["day < 2 (aggregate still forming)"] == (1, [2])
    assert reasons["R = 0 (no spheroid detected)"] == (1, [5])
    assert reasons["R missing (not measured)"] == (1, [6])


@pytest.mark.parametrize("bad, match", [
    (BROWNING.replace("150,0.1,0.0", "150,1.1,0.0"),
     r"line 3, column 'ϕ': inhibited_fraction = 1.1 is outside \[0, 1\]"),
    (BROWNING.replace("160,0.2,0.05", "160,0.2,0.3"),
     r"line 4, column 'η': η = 0.3 exceeds ϕ = 0.2 .*R_n > R_i"),
    (BROWNING.replace(",Day,", ",Time,"), r"line 1: missing column 'Day'"),
    (BROWNING.replace("983b,5000,3,200", "793b,5000,3,200"),
     r"line 7, column 'CellLine': cell line '793b'"),
    (BROWNING.replace("150,0.1", "-150,0.1"), r"line 3, column 'R': a radius must be >= 0"),
    (BROWNING.replace("200,0.5,0.2", "200,0.5,-0.2"),
     r"line 7, column 'η': necrotic_fraction = -0.2 is outside \[0, 1\]"),
    (BROWNING.replace(",R,", ",Radius,"), r"line 1: missing column 'R'"),
    (BROWNING.replace("160,0.2,0.05", "160,abc,0.05"), r"line 4, column 'ϕ': not a number"),
])
def test_browning_format_bad_data_name_line_and_column(tmp_path, bad, match):
    with pytest.raises(DataError, match=match):
        load_browning(_write(tmp_path, "bad.csv", bad))


def test_bundled_983b_dataset_with_provenance():
    assert list_structure_datasets() == ["browning2021-983b-incucyte",
                                         "browning2021-983b-confocal"]
    inc = load_structure_dataset("browning2021-983b-incucyte")
    assert inc.conditions == ["1250", "2500", "5000", "10000"]
    drops = {d["reason"]: d["count"] for d in inc.dropped}
    # 7367 rows = kept + dropped, every row accounted for
    assert inc.n + sum(drops.values()) == 7367
    assert drops["R = 0 (no spheroid detected)"] == 2   # two more are before day 2
    con = load_structure_dataset("browning2021-983b-confocal")
    assert con.n == 3 * 456 and con.dropped == ()
    phi = con.get("10000", "inhibited_fraction")
    eta = con.get("10000", "necrotic_fraction")
    assert np.all(eta.values <= phi.values)
    info = structure_dataset_info("browning2021-983b-confocal")
    assert "CC BY 4.0" in info["licence"] and "eLife" in info["citation"]
    with pytest.raises(DataError, match="did you mean"):
        load_structure_dataset("browning2021-983b-confokal")


def test_bad_data_in_a_fit_configuration_names_file_line_and_column(tmp_path):
    """Through ``spheroid fit``'s reader: the same error, with the file named."""
    from spheroid.calibration.config import load_fit_config
    from spheroid.core.errors import ConfigError

    _write(tmp_path, "conf.csv", BROWNING.replace("150,0.1,0.0", "150,1.1,0.0"))
    cfg = _write(tmp_path, "fit.toml", """name = "bad"
model = "incompressible"
[fixed]
beta = 0.0
[[stage]]
name = "s"
[stage.parameters]
eta = { low = 0.1, high = 1.0 }
[[stage.curves]]
file = "conf.csv"
format = "browning"
condition = "2500"
observable = "inhibited_fraction"
R0 = 100.0
t_start = 2.0
""")
    with pytest.raises((DataError, ConfigError),
                       match=r"conf\.csv, line 3, column 'ϕ': inhibited_fraction = 1\.1 is "
                             r"outside \[0, 1\]"):
        load_fit_config(cfg)
