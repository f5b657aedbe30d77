"""A pressure experiment: the paper's 2000 Pa level (Montel et al. 2011, Fig 2C).

Runs ``examples/pressure_2000Pa.toml`` with ``spheroid run``, then compares the radius
with the bundled Montel data and with free growth. P_ext is a stress in units of the
tumour shear modulus μ; the paper's values for 500 / 2000 / 5000 Pa are fitted, per
condition, in the parameter set (Table 2), not converted from pascals.
"""

import csv
from pathlib import Path

import matplotlib.pyplot as plt

import spheroid as sp
from spheroid.cli import main

table2 = sp.parameter_set("table2-incompressible")
for condition in ("500Pa", "2000Pa", "5000Pa"):
    print(f"{condition}: {table2.load(condition)}")

config = Path(__file__).with_name("pressure_2000Pa.toml")
main(["run", str(config), "--out", "pressure-out", "--quiet"])

with open("pressure-out/radius.csv") as fh:
    rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
print("radius.csv columns:", rows[0], "(t in day, R in um)")
t = [float(r[0]) for r in rows[1:]]
R = [float(r[1]) for r in rows[1:]]

free = sp.simulate(table2.parameters, table2.load("free"), R0=100.0, t_end=12.0,
                   output_interval=0.5)
data = sp.load_dataset("montel2011-fig1b")["2000Pa"]
print(f"R(12 d): 2000 Pa {R[-1]:.1f} um, free {free.R[-1]:.1f} um; "
      f"data (last point, day {data.t[-1]:g}): {data.R[-1]:.1f} um")

fig, ax = plt.subplots(figsize=(5, 3.5))
ax.plot(free.t, free.R, "k--", label="free (model)")
ax.plot(t, R, "C0-", label="2000 Pa (model)")
ax.plot(data.t - data.t[0], data.R, "o", color="C0", ms=4, label="2000 Pa (Montel 2011)")
ax.set_xlabel("time since first point [day]")
ax.set_ylabel("R [µm]")
ax.legend()
fig.tight_layout()
fig.savefig("pressure_2000Pa.png", dpi=80)
