r"""Compare models fitted to the same data: AICc, PSIS-LOO and the evidence side by side.

Each run is a folder with a ``summary.json`` of ``spheroid infer`` (keys ``model``,
``growth_law`` (optional), ``n_data``, ``n_params``, ``ERR_best``, ``AICc``,
``elpd_loo``, ``elpd_loo_se``, ``log_evidence`` (null if not computed), ``converged``)
or of ``spheroid fit`` (``model``, ``n``, ``m``, ``ERR``, ``AICc``: only the AICc columns
are filled). For the runs of one table:

* :math:`\Delta\mathrm{AICc}_i = \mathrm{AICc}_i - \min_j \mathrm{AICc}_j` and the Akaike
  weights :math:`w_i = e^{-\Delta_i/2} / \sum_j e^{-\Delta_j/2}` (Burnham & Anderson 2002,
  Sec. 2.9);
* :math:`\Delta\mathrm{elpd}_i = \mathrm{elpd}_i - \max_j \mathrm{elpd}_j` (≤ 0) with its
  standard error: the paired one, :math:`\sqrt{n\,\mathrm{Var}_k(\ell_{ik} - \ell_{bk})}`
  over the pointwise LOO values, when every run has a ``posterior.nc`` with a
  ``log_likelihood`` group (:func:`arviz.compare`); otherwise the unpaired
  :math:`\sqrt{\mathrm{se}_i^2 + \mathrm{se}_b^2}` (larger than the paired one; stated in
  the ``d_elpd_se_kind`` column);
* :math:`\Delta\log Z_i = \log Z_i - \max_j \log Z_j` (log Bayes factor against the best)
  with its error :math:`\sqrt{\epsilon_i^2 + \epsilon_b^2}` from the runs'
  ``log_evidence_err`` (independent runs), and the Bayes factor
  :math:`B_i = Z_i / Z_b = e^{\Delta\log Z_i}` (≤ 1; 1/B is the odds of the best model
  against run i at equal prior model probabilities). The evidence is filled by
  ``[inference] sampler = "nested"`` (:mod:`.nested`).

A model with a larger elpd (smaller AICc, larger log Z) is favoured. The table refuses
runs on different numbers of data points (their criteria are not comparable).

*Where AICc is evaluated* (column ``AICc_at``): ``spheroid fit`` at the best point of its
search (``search-best``: the smallest objective, by default the relative error ERR),
``spheroid infer`` at the smallest RSS among its initial fit and its posterior draws
(``min-RSS``). The two are different points of the same model, so a fit and an infer run
of one model and data differ in AICc by how much smaller the RSS is there; when a table
mixes them, :func:`run_compare` says so under the table.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError, DataError

__all__ = ["read_run", "compare_runs", "format_table", "run_compare", "COLUMNS"]

#: columns of the comparison table, in order
COLUMNS = ("run", "model", "growth_law", "n_data", "n_params", "ERR_best", "AICc",
           "AICc_at", "dAICc", "akaike_weight", "elpd_loo", "elpd_loo_se", "d_elpd",
           "d_elpd_se", "d_elpd_se_kind", "log_evidence", "log_evidence_err",
           "d_log_evidence", "d_log_evidence_err", "bayes_factor", "converged")


def _num(v) -> float | None:
    if v is None or isinstance(v, bool):
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def read_run(path: str | Path) -> dict[str, Any]:
    """The comparison fields of one run folder (or its ``summary.json``).

    Raises
    ------
    DataError
        When the folder has no readable ``summary.json`` or it lacks ``n_data``/``n``.
    """
    p = Path(path)
    f = p / "summary.json" if p.is_dir() else p
    if not f.is_file():
        raise DataError(f"run {str(path)!r}: no summary.json (expected the output folder "
                        "of 'spheroid infer' or 'spheroid fit')")
    try:
        s = json.loads(f.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise DataError(f"run {str(path)!r}: summary.json is not readable JSON: {exc}") \
            from None
    n = s.get("n_data", s.get("n"))
    if n is None:
        raise DataError(f"run {str(path)!r}: summary.json has no 'n_data' (or 'n')")
    return {
        "run": p.name if p.is_dir() else p.parent.name,
        "path": str(p if p.is_dir() else p.parent),
        "model": s.get("model"),
        "growth_law": s.get("growth_law"),
        "n_data": int(n),
        "n_params": s.get("n_params", s.get("m")),
        "ERR_best": _num(s.get("ERR_best", s.get("ERR"))),
        "AICc": _num(s.get("AICc")),
        "AICc_at": s.get("AICc_at") or ("min-RSS" if "n_data" in s else "search-best"),
        "elpd_loo": _num(s.get("elpd_loo")),
        "elpd_loo_se": _num(s.get("elpd_loo_se")),
        "log_evidence": _num(s.get("log_evidence")),
        "log_evidence_err": _num(s.get("log_evidence_err")),
        "converged": s.get("converged"),
    }


def _paired_elpd(rows: list[dict]) -> dict[str, tuple[float, float]] | None:
    """{run: (elpd_diff, dse)} from arviz.compare on the runs' posterior.nc, or None."""
    paths = [Path(r["path"]) / "posterior.nc" for r in rows]
    if not all(p.is_file() for p in paths):
        return None
    try:
        import arviz as az

        data = {r["run"]: az.from_netcdf(p) for r, p in zip(rows, paths, strict=True)}
        if not all("log_likelihood" in d.groups() for d in data.values()):
            return None
        cmp = az.compare(data, ic="loo")
    except Exception:  # noqa: BLE001 -- fall back to the unpaired error, stated
        return None
    return {name: (-float(cmp.loc[name, "elpd_diff"]), float(cmp.loc[name, "dse"]))
            for name in cmp.index}


def compare_runs(runs: Sequence[str | Path | dict]) -> list[dict[str, Any]]:
    """The comparison table: one row per run (see the module docstring), in input order.

    Parameters
    ----------
    runs : folders, summary.json paths or dicts of :func:`read_run`
        At least two runs fitted to the same data.
    """
    rows = [dict(r) if isinstance(r, dict) else read_run(r) for r in runs]
    if len(rows) < 2:
        raise ConfigError(f"compare needs at least two runs, got {len(rows)}")
    names = [r["run"] for r in rows]
    if len(set(names)) != len(names):  # folders with the same name: use the paths
        for r in rows:
            r["run"] = r.get("path", r["run"])
    ns = sorted({r["n_data"] for r in rows})
    if len(ns) > 1:
        raise DataError("runs were fitted to different numbers of data points (" +
                        ", ".join(f"{r['run']}: {r['n_data']}" for r in rows) +
                        "); their criteria cannot be compared")
    aic = [r["AICc"] for r in rows]
    if all(a is not None for a in aic):
        amin = min(aic)
        w = [math.exp(-(a - amin) / 2) for a in aic]
        for r, a, wi in zip(rows, aic, w, strict=True):
            r["dAICc"], r["akaike_weight"] = a - amin, wi / sum(w)
    else:
        for r in rows:
            r["dAICc"] = r["akaike_weight"] = None
    el = [r["elpd_loo"] for r in rows]
    if all(e is not None for e in el):
        ib = max(range(len(rows)), key=lambda i: el[i])
        paired = _paired_elpd(rows)
        for i, r in enumerate(rows):
            r["d_elpd"] = el[i] - el[ib]
            if paired is not None and r["run"] in paired:
                r["d_elpd_se"], r["d_elpd_se_kind"] = paired[r["run"]][1], "paired"
            elif i == ib:
                r["d_elpd_se"], r["d_elpd_se_kind"] = 0.0, "best"
            elif r["elpd_loo_se"] is not None and rows[ib]["elpd_loo_se"] is not None:
                r["d_elpd_se"] = math.hypot(r["elpd_loo_se"], rows[ib]["elpd_loo_se"])
                r["d_elpd_se_kind"] = "unpaired"
            else:
                r["d_elpd_se"], r["d_elpd_se_kind"] = None, None
    else:
        for r in rows:
            r["d_elpd"] = r["d_elpd_se"] = r["d_elpd_se_kind"] = None
    lz = [r["log_evidence"] for r in rows]
    known = [v for v in lz if v is not None]
    ib = max((i for i, v in enumerate(lz) if v is not None), key=lambda i: lz[i],
             default=None)
    for r, v in zip(rows, lz, strict=True):
        ok = v is not None and len(known) > 1
        r["d_log_evidence"] = (v - max(known)) if ok else None
        r["bayes_factor"] = math.exp(r["d_log_evidence"]) if ok else None
        e, eb = r.get("log_evidence_err"), rows[ib].get("log_evidence_err") if ok else None
        r["d_log_evidence_err"] = (0.0 if r is rows[ib] else math.hypot(e, eb)) \
            if (ok and e is not None and eb is not None) else None
    return [{k: r.get(k) for k in COLUMNS} for r in rows]


def _cell(v, digits: int = 4) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
    return str(v)


def format_table(rows: list[dict[str, Any]], fmt: str = "markdown") -> str:
    """The table as ``"markdown"``, ``"csv"`` (full precision) or ``"text"``."""
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow(["" if r[c] is None else (str(r[c]).lower() if isinstance(r[c], bool)
                                                 else r[c]) for c in COLUMNS])
        return buf.getvalue()
    cols = [c for c in COLUMNS if any(r[c] is not None for r in rows)]
    cells = [[_cell(r[c]) for c in cols] for r in rows]
    if fmt == "markdown":
        lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(c) + " |" for c in cells]
        return "\n".join(lines) + "\n"
    if fmt == "text":
        w = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(cols)]
        lines = ["  ".join(h.ljust(w[i]) for i, h in enumerate(cols))]
        lines += ["  ".join(x.ljust(w[i]) for i, x in enumerate(c)) for c in cells]
        return "\n".join(lines) + "\n"
    raise ConfigError(f"table format must be one of markdown, csv, text, got {fmt!r}")


def run_compare(args) -> int:
    """Print the comparison of ``args.compare`` and write ``args.table_out`` if given."""
    rows = compare_runs(args.compare)
    print(format_table(rows, "text"), end="")
    where = sorted({r["AICc_at"] for r in rows if r["AICc"] is not None})
    if len(where) > 1:
        print("note: AICc is evaluated at different points: spheroid fit at the best point "
              "of its search (search-best), spheroid infer at the smallest RSS among its "
              "initial fit and posterior draws (min-RSS); for one model and data the "
              "difference is that of the points, not of models")
    out = getattr(args, "table_out", None)
    if out:
        path = Path(out)
        fmt = {".csv": "csv", ".md": "markdown"}.get(path.suffix.lower())
        if fmt is None:
            raise ConfigError(f"--table-out {out!r}: the name must end in .csv or .md")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(format_table(rows, fmt))
        print(f"wrote {path}")
    return 0
