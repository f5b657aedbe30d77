"""The first run: ``spheroid run --out spheroid-out`` (the bundled default) and what it
wrote — the file list, the start of radius.csv, summary.json and the variables of
solution.nc with their units."""

import json
from pathlib import Path

import xarray as xr

from spheroid.cli import main

main(["run", "--out", "spheroid-out", "--quiet"])
out = Path("spheroid-out")
print("files:", sorted(p.name for p in out.iterdir()))
print("radius.csv (first lines):")
print("".join(out.joinpath("radius.csv").read_text().splitlines(keepends=True)[:4]))
summary = json.loads(out.joinpath("summary.json").read_text())
print("summary.json:", json.dumps(summary, indent=1))
with xr.open_dataset(out / "solution.nc") as ds:
    print("solution.nc dims:", dict(ds.sizes))
    for name, var in ds.variables.items():
        print(f"  {name:20s} {str(var.dims):18s} {var.attrs.get('units', '')}")
print("status:", summary["status"])
