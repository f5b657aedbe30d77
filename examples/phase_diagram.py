"""The equilibrium phase diagram (paper Fig 8B): R_eq over k/2 and a constant pressure.

For the incompressible model with β = 0 the equilibrium radius is found by shooting
(paper Supplement E, :func:`spheroid.equilibrium_radius`) without simulating in time.
Under a pressure a finite equilibrium exists only below the line P_ext = k/2; above it
the tumour shrinks to zero. A coarse 8 × 8 grid here; ``spheroid equilibrium --figure8
--out DIR`` draws the paper's 16 × 16 diagrams.
"""

import numpy as np

import spheroid as sp
from spheroid.analysis.phase import FIGURE8_PARAMETERS, phase_diagram
from spheroid.plotting.equilibrium import plot_phase_diagram

par = FIGURE8_PARAMETERS          # the paper's Fig 8 values: gamma_c = 0.7, L = 65 um
k_half = np.linspace(0.25, 4.0, 8)
ds = phase_diagram(par, k=2 * k_half, P_ext=np.linspace(0.1, 3.0, 8), N=400)
print("R_eq [um]; rows k, columns P_ext (NaN: no equilibrium, the tumour shrinks to zero)")
table = ds.R_eq.to_pandas()
table.index, table.columns = table.index.round(2), table.columns.round(2)
print(table.to_string(float_format="{:.4g}".format))
print("status codes:", ds.status.attrs.get("flag_meanings"))
below = ds.P_ext < ds.k_half
print("finite R_eq exactly below P_ext = k/2:",
      bool((np.isfinite(ds.R_eq) == below).all()))

one = sp.equilibrium_radius(par, sp.Pressure(0.45), R0=100.0)
print(f"one case, P_ext = 0.45, k = {par.k:g}: {one.status}, R_eq = {one.R_eq:.2f} um "
      f"(success)")
plot_phase_diagram(ds).savefig("phase_diagram.png", dpi=80)
