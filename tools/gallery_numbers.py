"""Print the numbers quoted in docs/gallery.md from a `spheroid reproduce` output folder.

    python tools/gallery_numbers.py /tmp/repro
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import xarray as xr


def _cases(path: Path, field: str, t: float | None = None) -> None:
    ds = xr.open_dataset(path)
    for c in ds["case"].values:
        s = ds.sel(case=c)
        pt = s["profile_time"].values
        line = [f"  {c}: R(end) = {float(s['R'].values[-1]):.1f} um"]
        for tp in (pt if t is None else [t]):
            y = s[field].sel(profile_time=tp).values
            line.append(f"t={tp:g}: {field}(0)={y[0]:.3g} {field}(1)={y[-1]:.3g} "
                        f"[{np.nanmin(y):.3g}, {np.nanmax(y):.3g}]")
        print("; ".join(line))


def _study(path: Path) -> None:
    ds = xr.open_dataset(path)
    p = ds.attrs.get("parameter")
    for i in range(ds.sizes["run"]):
        s = ds.isel(run=i)
        print(f"  {str(s['case'].values)}/{str(s['model'].values)}:")
        for v in ds["value"].values:
            r = s.sel(value=v)
            R = r["R"].values
            st = str(r["status"].values)
            g = r["gamma"].isel(profile_time=-1).values
            J = r["J_e"].isel(profile_time=-1).values
            sN = r["sigma_N"].isel(profile_time=-1).values
            print(f"    {p}={v:g}: {st}; R(50)={R[50]:.1f} R(100)={R[-1]:.1f} "
                  f"dR/dt(100)={R[-1] - R[-2]:.3g}; gamma(0)={g[0]:.3g} gamma(1)={g[-1]:.3g}"
                  f"; sigma_N(0)={sN[0]:.3g} sigma_N(1)={sN[-1]:.3g}; J_e(0)={J[0]:.3g} "
                  f"J_e(1)={J[-1]:.3g}")


def main(out: str) -> None:
    out = Path(out)
    for fig, field in (("fig3", "sigma_N"), ("fig4", "gamma"), ("fig5", "J_e")):
        if (out / f"{fig}.nc").is_file():
            print(fig)
            _cases(out / f"{fig}.nc", field)
    if (out / "fig2.nc").is_file():
        print("fig2")
        ds = xr.open_dataset(out / "fig2.nc")
        for c in ds["case"].values:
            s = ds.sel(case=c)
            t0 = float(s["t0"])
            print(f"  {c}: t0={t0:g} R(t0)={float(s['R'][0]):.1f} "
                  f"R(t0+20)={float(s['R'].sel(time=20.0)):.1f} "
                  f"R(t0+40)={float(s['R'].values[-1]):.1f}")
    for fig in ("fig6", "fig7", "fig9", "figS6", "figS7"):
        if (out / f"{fig}.nc").is_file():
            print(fig)
            _study(out / f"{fig}.nc")


if __name__ == "__main__":
    main(sys.argv[1])
