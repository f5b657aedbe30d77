"""Gel release (paper Fig 2B): a spheroid grows in 1 % agarose, the gel is removed at day
26 and growth resumes. Table 1 incompressible parameters.

The same experiment twice: with the Python API, and as the TOML configuration
``examples/gel_release.toml`` run by ``spheroid run`` (what the command line does).
"""

from pathlib import Path

import spheroid as sp
from spheroid.cli import main

# --- Python API --------------------------------------------------------------------
table1 = sp.parameter_set("table1-incompressible")
gel = table1.load("gel-1%")                        # Gel(c_H=0.82), stress-free at R0
protocol = sp.Protocol.release(gel, T=26.0)        # gel until day 26, then free
sol = sp.simulate(table1.parameters, protocol, R0=50.0, t_end=40.0, output_interval=2.0)

print(sol.status, sol.message)
for t, R in zip(sol.t, sol.R, strict=True):
    if t % 4 == 0:
        print(f"t = {t:4.0f} day   R = {R:6.1f} um")
sol.to_netcdf("gel_release.nc")
sp.plot_radius(sol).savefig("gel_release.png", dpi=80)

# --- the same run from a TOML configuration ------------------------------------------
config = Path(__file__).with_name("gel_release.toml")
code = main(["run", str(config), "--out", "gel-release-out", "--quiet"])
print("spheroid run exit code:", code)
print("files:", sorted(p.name for p in Path("gel-release-out").iterdir()))
print(Path("gel-release-out/summary.json").read_text())
