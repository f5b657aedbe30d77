"""The bundled, cited datasets of the paper (Section 5.1, Figure 2, Table 3).

The files in ``datasets/`` are verbatim copies of the digitised curves published with the
paper's code; ``datasets/PROVENANCE.md`` records repository, commit, figure and the
conversions applied here (Montel 2011 Fig 1b values are diameters and are halved;
some files store the error bars as (upper, lower)).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from importlib import resources

from ...core.errors import DataError
from .curves import Curve, Dataset, load_csv

__all__ = ["load_dataset", "list_datasets", "dataset_info"]

_REPO = ("https://github.com/nolarano/FE-Incompressible-Radial @ "
         "15034ddb0044a57b8b32fc96d3bb393a5a1e3a20, folder data_as_diameter/ "
         "(digitised with WebPlotDigitizer)")
_HELMLINGER = ("Helmlinger, Netti, Lichtenbeld, Melder & Jain (1997), Solid stress inhibits "
               "the growth of multicellular tumor spheroids, Nat. Biotechnol. 15:778-783")
_MONTEL = ("Montel, Delarue, Elgeti, Malaquin, Basan, Risler, Cabane, Vignjevic, Prost, "
           "Cappello & Joanny (2011), Stress clamp experiments on multicellular tumor "
           "spheroids, Phys. Rev. Lett. 107:188102")


@dataclass(frozen=True)
class _CurveEntry:
    condition: str
    file: str          # olaranont__<mat>__<var>.csv
    description: str
    kind: str = "radius"
    error_order: str = "lower-upper"


@dataclass(frozen=True)
class _DatasetEntry:
    name: str
    citation: str
    figure: str
    description: str
    curves: tuple[_CurveEntry, ...]
    note: str = ""


_H1A = "helminger_fig1a"
_H1B = "helminger_fig1b"
_DATASETS: dict[str, _DatasetEntry] = {e.name: e for e in [
    _DatasetEntry(
        "helmlinger1997-fig1a", _HELMLINGER, "Fig 1A",
        "LS174T spheroid radius in free suspension and in 0.3-1.0 % agarose gels "
        "(paper Fig 2A; fitting group free, 0.7 %, 1 %, n = 28)",
        (_CurveEntry("free", f"olaranont__{_H1A}__f0.csv", "free suspension"),
         _CurveEntry("gel-0.3%", f"olaranont__{_H1A}__f03.csv", "0.3 % agarose"),
         _CurveEntry("gel-0.5%", f"olaranont__{_H1A}__f05.csv", "0.5 % agarose"),
         _CurveEntry("gel-0.7%", f"olaranont__{_H1A}__f07.csv", "0.7 % agarose"),
         _CurveEntry("gel-0.8%", f"olaranont__{_H1A}__f08.csv",
                     "0.8 % agarose (no error bars digitised)"),
         _CurveEntry("gel-0.9%", f"olaranont__{_H1A}__f09.csv", "0.9 % agarose"),
         _CurveEntry("gel-1%", f"olaranont__{_H1A}__f10.csv", "1.0 % agarose")),
        note="values are radii [um], used as is"),
    _DatasetEntry(
        "helmlinger1997-fig1b", _HELMLINGER, "Fig 1B",
        "LS174T spheroid radius: free control and grown in 0.7 % / 1.0 % agarose, then the "
        "gel removed (paper Fig 2B; growth restarts after day ~30-32 (0.7 %) and ~29-32 "
        "(1 %))",
        (_CurveEntry("free", f"olaranont__{_H1B}__f0.csv", "free control"),
         _CurveEntry("gel-0.7%", f"olaranont__{_H1B}__f07.csv", "0.7 % agarose, removed"),
         _CurveEntry("gel-1%", f"olaranont__{_H1B}__f10.csv", "1.0 % agarose, removed")),
        note="values are radii [um], used as is"),
    _DatasetEntry(
        "montel2011-fig1b", _MONTEL, "Fig 1b",
        "HT29 spheroids under 0, 500, 2000 and 5000 Pa osmotic stress (paper Fig 2C, "
        "n = 44)",
        (_CurveEntry("free", "olaranont__prl_fig1b__f0.csv", "0 Pa", kind="diameter"),
         _CurveEntry("500Pa", "olaranont__prl_fig1b_500pa__f0.csv", "500 Pa",
                     kind="diameter"),
         _CurveEntry("2000Pa", "olaranont__prl_fig1b_2000pa__f0.csv", "2000 Pa",
                     kind="diameter"),
         _CurveEntry("5000Pa", "olaranont__prl_fig1b_5000pa__f0.csv", "5000 Pa",
                     kind="diameter")),
        note="values are diameters [um] (start 200 um), halved to radii (R0 = 100 um) as "
             "the paper's code does; probably digitised on a log axis"),
    _DatasetEntry(
        "montel2011-fig1a", _MONTEL, "Fig 1a",
        "HT29 spheroids free and under 500 Pa, released at day ~13 (not used by the paper)",
        (_CurveEntry("free", "olaranont__prl_fig1as__f0.csv", "0 Pa",
                     error_order="upper-lower"),
         _CurveEntry("500Pa-release", "olaranont__prl_fig1a_500pa_releases__f0.csv",
                     "500 Pa, released (last point after release)",
                     error_order="upper-lower")),
        note="half-scale (radius) versions of the source files; error bars stored as "
             "(upper, lower)"),
]}


def list_datasets() -> list[str]:
    """Names of the bundled datasets."""
    return list(_DATASETS)


def _entry(name: str) -> _DatasetEntry:
    try:
        return _DATASETS[name]
    except KeyError:
        close = difflib.get_close_matches(name, list(_DATASETS), n=3)
        hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        raise DataError(f"unknown dataset {name!r}{hint} Available: "
                        f"{', '.join(_DATASETS)}") from None


def dataset_info(name: str) -> dict:
    """Citation, figure, description and per-curve files of a bundled dataset."""
    e = _entry(name)
    return {"name": e.name, "citation": e.citation, "figure": e.figure,
            "description": e.description, "note": e.note, "source": _REPO,
            "curves": [{"condition": c.condition, "file": c.file, "kind": c.kind,
                        "error_order": c.error_order, "description": c.description}
                       for c in e.curves]}


def load_dataset(name: str) -> Dataset:
    """Load a bundled dataset by name (see :func:`list_datasets`).

    Returns
    -------
    Dataset
        Curves with radii [µm] against day of the experiment, error bars as
        (lower, upper), each with its provenance.

    Examples
    --------
    >>> ds = load_dataset("montel2011-fig1b")
    >>> round(ds["500Pa"].R0, 9)  # diameter 200 um halved
    100.0
    """
    e = _entry(name)
    folder = resources.files("spheroid.io.data") / "datasets"
    curves: list[Curve] = []
    for c in e.curves:
        with resources.as_file(folder / c.file) as path:
            prov = (f"{e.citation}, {e.figure}, {c.description}; file {c.file} from "
                    f"{_REPO}; {e.note}.")
            curves.append(load_csv(path, kind=c.kind, error_order=c.error_order,
                                   condition=c.condition, name=f"{e.name}/{c.condition}",
                                   description=c.description, provenance=prov))
    return Dataset(name=e.name, curves=tuple(curves), description=e.description,
                   provenance=f"{e.citation}, {e.figure}; {_REPO}", citation=e.citation)
