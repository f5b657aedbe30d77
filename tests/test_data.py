"""Bundled datasets and the user CSV reader (spheroid.io.data)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import spheroid as sp
from spheroid import DataError
from spheroid.io.data import list_datasets, load_csv, load_dataset

# the optional read-only source beside the repository (../shared), present in CI
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "raw" / "csv"


def test_list_and_unknown_name():
    names = list_datasets()
    for n in ("helmlinger1997-fig1a", "helmlinger1997-fig1b", "montel2011-fig1b"):
        assert n in names
    with pytest.raises(DataError, match="did you mean .*'helmlinger1997-fig1a'"):
        load_dataset("helmlinger1997-fig1")


def test_helmlinger_fig1a_values_are_radii_with_lower_upper_bars():
    ds = load_dataset("helmlinger1997-fig1a")
    assert ds.conditions == ["free", "gel-0.3%", "gel-0.5%", "gel-0.7%", "gel-0.8%",
                             "gel-0.9%", "gel-1%"]
    free = ds["free"]
    # first and last rows of helminger_fig1a.mat f0 (radius, um): 4,75,65,85 / 34,450,431,468.5
    assert free.t[0] == 4 and free.R[0] == 75 and free.R_lower[0] == 65 \
        and free.R_upper[0] == 85
    assert free.t[-1] == 34 and free.R[-1] == 450 and free.R_upper[-1] == 468.5
    # paper's fitting group has n = 28 points (free 12, 0.7 % 8, 1 % 8)
    assert free.n + ds["gel-0.7%"].n + ds["gel-1%"].n == 28
    assert (ds["gel-0.7%"].t0, ds["gel-0.7%"].R0) == (9.0, 50.0)
    assert (ds["gel-1%"].t0, ds["gel-1%"].R0) == (5.0, 17.5)
    assert not ds["gel-0.8%"].has_error_bars
    for c in ds:
        if c.has_error_bars:
            assert np.all(c.R_lower <= c.R) and np.all(c.R <= c.R_upper)
        assert "Helmlinger" in c.provenance and "FE-Incompressible-Radial" in c.provenance


def test_montel_fig1b_diameters_are_halved():
    ds = load_dataset("montel2011-fig1b")
    assert ds.n == 44
    # prl_fig1b.mat f0 last row: 12, 767.4430278809981 (diameter)
    assert ds["free"].R[-1] == pytest.approx(767.4430278809981 / 2, rel=1e-15)
    for c in ds:
        assert c.R0 == pytest.approx(100.0, rel=1e-12)
        assert "halved" in c.provenance


def test_montel_fig1a_upper_lower_order_is_swapped():
    c = load_dataset("montel2011-fig1a")["free"]
    # prl_fig1as row 2: 3, 224.10, errbar_a 229.31 (upper), errbar_b 218.63 (lower)
    assert c.R_upper[1] == pytest.approx(229.31487199327844)
    assert c.R_lower[1] == pytest.approx(218.6332710557434)


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared data not present")
def test_bundled_copies_match_shared_raw_files():
    folder = Path(__file__).resolve().parents[1] / "src" / "spheroid" / "io" / "data" / "datasets"
    for f in folder.glob("olaranont__*.csv"):
        assert f.read_bytes() == (SHARED / f.name).read_bytes(), f.name
    raw = np.loadtxt(SHARED / "olaranont__prl_fig1b_5000pa__f0.csv", delimiter=",",
                     skiprows=1)
    c = load_dataset("montel2011-fig1b")["5000Pa"]
    assert np.array_equal(c.t, raw[:, 0]) and np.array_equal(c.R, raw[:, 1] / 2)
    raw = np.loadtxt(SHARED / "olaranont__helminger_fig1a__f07.csv", delimiter=",",
                     skiprows=1)
    c = load_dataset("helmlinger1997-fig1a")["gel-0.7%"]
    assert np.array_equal(c.R, raw[:, 1]) and np.array_equal(c.R_lower, raw[:, 2]) \
        and np.array_equal(c.R_upper, raw[:, 3])


def _write(tmp_path, text, name="c.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_load_csv_diameter_header_comments_and_symmetric_error(tmp_path):
    p = _write(tmp_path, "# my spheroid\ntime,diameter,err\n0,200,10\n2,300,20\n\n5,410,0\n")
    c = load_csv(p, kind="diameter")
    assert c.t.tolist() == [0, 2, 5]
    assert c.R.tolist() == [100, 150, 205]
    assert c.R_lower.tolist() == [95, 140, 205] and c.R_upper.tolist() == [105, 160, 205]
    assert c.condition == "c"


def test_load_csv_two_columns_no_bars(tmp_path):
    c = load_csv(_write(tmp_path, "t,R\n1,10\n2,11\n"))
    assert not c.has_error_bars and c.n == 2


@pytest.mark.parametrize("text, line, what", [
    ("t,R\n0,10\n1\n", 3, "has 1 columns but the header names 2"),
    ("t,R\n0,10\n1,abc\n", 3, "not a number"),
    ("t,R\n0,10\n1,-5\n", 3, ">= 0"),
    ("t,R\n0,10\n-1,5\n", 3, ">= 0"),
    ("t,R\n0,10\n2,12\n1,13\n", 4, "unsorted"),
    ("t,R\n0,10\n2,12\n2,13\n", 4, "duplicate"),
    ("t,R,lower,upper\n0,10,9,11\n1,12\n", 3, "header names 4"),
    ("t,R,lower,upper\n0,10,9,11\n1,12,13,14\n", 3, "does not enclose"),
    ("t,R\n0,10\n1,nan\n", 3, "finite"),
    ("t,R\n0,10\n1,0\n", 3, "> 0"),
    ("0,10\n1,11\n", 1, "no header line"),
    ("t_dya,raduis_um\n0,10\n", 1, "unit 'dya' is not a time unit"),
    ("t_day,raduis_um\n0,10\n", 1, "did you mean 'radius_um'"),
    ("t,R,R_mm\n0,10,0.01\n", 1, "both give 'radius'"),
    ("t,R,sd,lower\n0,10,1,9\n", 1, "do not fit together"),
    ("t;R\n0;10\n", 1, "semicolons"),
    ("time,err\n0,1\n", 1, "exactly one of radius, diameter or value"),
])
def test_load_csv_errors_name_the_line(tmp_path, text, line, what):
    p = _write(tmp_path, text)
    with pytest.raises(DataError) as exc:
        load_csv(p)
    msg = str(exc.value)
    assert f"line {line}" in msg and what in msg and str(p) in msg


@pytest.mark.parametrize("header, scale_t, scale_R", [
    ("t,radius", 1.0, 1.0), ("Time (days),R [um]", 1.0, 1.0), ("day,r_µm", 1.0, 1.0),
    ("t_h,radius_um", 1 / 24, 1.0), ("time/h,radius/mm", 1 / 24, 1000.0),
    ("t_day,diameter_um", 1.0, 0.5), ("T,D (mm)", 1.0, 500.0), ("t,value", 1.0, 1.0),
])
def test_load_csv_reads_columns_by_name_with_units(tmp_path, header, scale_t, scale_R):
    p = _write(tmp_path, f"{header},sd\n0,10,1\n24,12,2\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = load_csv(p)
    np.testing.assert_allclose(c.t, np.array([0, 24]) * scale_t)
    np.testing.assert_allclose(c.R, np.array([10, 12]) * scale_R)
    err = np.array([1, 2]) * (0.5 if scale_R in (0.5, 500.0) else 1.0)
    np.testing.assert_allclose(c.R_upper - c.R, err)
    text = " ".join(str(w.message) for w in caught)
    assert ("halved" in text) == (scale_R in (0.5, 500.0))
    assert ("converted" in text) == (scale_t != 1.0 or scale_R in (1000.0, 500.0))


def test_load_csv_columns_in_any_order_and_explicit_columns(tmp_path):
    c = load_csv(_write(tmp_path, "upper,radius_um,t,lower\n11,10,0,9\n14,12,1,11\n"))
    assert c.R.tolist() == [10, 12] and c.R_lower.tolist() == [9, 11]
    assert c.R_upper.tolist() == [11, 14]
    p = _write(tmp_path, "0,20\n1,24\n", "headless.csv")
    with pytest.warns(sp.SpheroidWarning, match="halved"):
        c = load_csv(p, columns=["t_day", "diameter_um"])
    assert c.R.tolist() == [10, 12]
    with pytest.raises(DataError, match="kind = 'radius'"):
        load_csv(_write(tmp_path, "t,diameter\n0,20\n", "d.csv"), kind="radius")
    assert load_csv(_write(tmp_path, "t,value\n0,20\n", "v.csv"), kind="diameter").R0 == 10


def test_load_csv_binary_and_undecodable_files_name_file_and_line(tmp_path):
    p = tmp_path / "random.csv"
    p.write_bytes(b"t,R\n0,10\n\x00\xb7\xff" + bytes(range(256)) * 4)
    with pytest.raises(DataError, match=r"random.csv, line 3: not a text file"):
        load_csv(p)
    p.write_bytes("t,R\n0,10\n1,12 µm\n".encode("latin-1"))
    with pytest.raises(DataError, match=r"random.csv, line 3: not UTF-8 text \(byte 0xb5"):
        load_csv(p)


def test_load_csv_missing_file_and_bad_kind(tmp_path):
    with pytest.raises(DataError, match="does not exist"):
        load_csv(tmp_path / "nope.csv")
    with pytest.raises(DataError, match="'kind'"):
        load_csv(_write(tmp_path, "0,1\n"), kind="volume")
    with pytest.raises(DataError, match="no data lines"):
        load_csv(_write(tmp_path, "# only a comment\nt,R\n"))
