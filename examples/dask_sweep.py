"""A sweep on a local Dask cluster: 12 gel-confined runs over k and c_H.

Starts a ``dask.distributed.LocalCluster`` (2 worker processes, one thread each), runs a
4 × 3 grid (Table 1 incompressible, R0 = 50 µm, 10 days, N = 24, on the NumPy reference
path so that no worker has to compile the Numba one first) through the sweep engine into a
Zarr store, and reads the store back with xarray. On a real cluster pass the
scheduler's address instead: ``run_sweep(..., scheduler="tcp://HOST:8786")`` or
``spheroid sweep CONFIG --out STORE --scheduler tcp://HOST:8786``.
Needs ``pip install "spheroid[dask]"``.
"""

from dask.distributed import Client, LocalCluster

from spheroid.sweeps import SimulationTask, grid, open_results, run_sweep, unstack

base = {"model": "incompressible", "parameter_set": "table1-incompressible",
        "initial": {"R0": 50.0}, "load": {"kind": "gel", "c_H": 0.32},
        "time": {"t_end": 10.0, "output_interval": 1.0}, "solver": {"N": 24, "backend": "numpy"}}
design = grid({"parameters.k": [1.5, 2.5, 3.5, 5.0], "load.c_H": [0.1, 0.32, 0.82]})
task = SimulationTask.from_config(base, names=design.names)

if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        print("cluster workers:", len(client.scheduler_info()["workers"]))
        summary = run_sweep(task, design, "k_cH.zarr", executor="dask",
                            scheduler=cluster.scheduler_address,
                            progress=False)
    print(summary.report())
    ds = unstack(open_results("k_cH.zarr"))
    print("R(t = 10 d) [um]; rows k, columns c_H:")
    print(ds.R.isel(time=-1).to_pandas().round(1).to_string())
    print("statuses:", sorted(set(ds.status.values.ravel().tolist())))
