"""A 3 x 3 sweep over k and the gel stiffness c_H, then the results as a table.

Runs 9 short simulations (Table 1 incompressible, gel-confined growth from R0 = 50 µm,
5 days) on local worker processes into a Zarr store, resumes it (nothing left to do),
and prints the final radius on the (k, c_H) grid. The command-line equivalent is
``spheroid sweep examples/sweep_k_cH.toml --out k_cH.zarr``.
"""

from spheroid.sweeps import SimulationTask, grid, open_results, run_sweep, unstack

base = {"model": "incompressible", "parameter_set": "table1-incompressible",
        "initial": {"R0": 50.0}, "load": {"kind": "gel", "c_H": 0.32},
        "time": {"t_end": 5.0, "output_interval": 1.0}, "solver": {"N": 20}}
design = grid({"parameters.k": [1.5, 2.5, 3.5], "load.c_H": [0.1, 0.32, 0.82]})
task = SimulationTask.from_config(base, names=design.names)

if __name__ == "__main__":
    summary = run_sweep(task, design, "k_cH.zarr", executor="process", workers=2,
                        progress=False)
    print(summary.report())
    again = run_sweep(task, design, "k_cH.zarr", executor="process", progress=False)
    print(f"resumed: {again.n_run} points recomputed, {again.n_skipped} already done")
    ds = unstack(open_results("k_cH.zarr"))
    print("R(t = 5 d) [um], rows k, columns c_H:")
    print(ds.R.isel(time=-1).to_pandas().round(1))
    print("statuses:", sorted(set(ds.status.values.ravel().tolist())))
