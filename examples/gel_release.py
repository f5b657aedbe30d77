"""Gel release (paper Fig 2B): a spheroid grows in 1 % agarose, the gel is removed at day
26 and growth resumes. Table 1 incompressible parameters."""

import spheroid as sp

table1 = sp.parameter_set("table1-incompressible")
protocol = sp.Protocol.release(table1.load("gel-1%"), T=26.0)  # gel stress-free at R0
sol = sp.simulate(table1.parameters, protocol, R0=50.0, t_end=40.0, output_interval=2.0)

print(sol.status, sol.message)
for t, R in zip(sol.t, sol.R, strict=True):
    print(f"t = {t:4.0f} day   R = {R:6.1f} um")
sol.to_netcdf("gel_release.nc")
sp.plot_radius(sol).savefig("gel_release.png", dpi=100)
