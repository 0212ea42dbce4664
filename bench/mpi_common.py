"""What the MPI benchmarks share (bench/mpi_scaling.py, bench/mpi_reading.py): Open MPI's
settings for this machine, and writing the rows as CSV and JSON."""
import csv
import json
import os

# One llvmpipe thread a rank; Open MPI refuses root and more ranks than cores unless told.
MPI_ENV = dict(LP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")


def write_rows(out, name, rows, **meta):
    """Writes out/name.csv and out/name.json (meta and the rows); returns matplotlib's pyplot,
    or None (and says so) where matplotlib is not installed."""
    with open(os.path.join(out, f"{name}.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(out, f"{name}.json"), "w") as f:
        json.dump(dict(meta, rows=rows), f, indent=1)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"{name}: matplotlib not found, no plot")
        return None
    return plt
