"""What a call from Python costs beyond the C++ solve: gmopt.trws on tsukuba (Potts, 110 592 nodes, 16 labels).

    PYTHONPATH=build/release/python python3 bench/python/call_overhead.py [--iterations 10] [--repeats 7] [FILE]

Per repeat: the wall time of the Python call (argument handling, the GIL released and taken back, the result object,
the labelling as numpy) against the solver's own time_s (what the C++ call costs, measured inside the library), and
the C++ benchmark path in the same run when bench_trws is built (its tsukuba_potts/ITER/0 row). Prints medians.
"""

import argparse
import json
import os
import statistics
import subprocess
import time

import gmopt

here = os.path.dirname(os.path.abspath(__file__))
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("file", nargs="?", default=os.path.join(here, "..", "..", "..", "shared", "data", "mrf", "converted",
                                                             "tsukuba.LG.gz"))
parser.add_argument("--iterations", type=int, default=10)
parser.add_argument("--repeats", type=int, default=7)
parser.add_argument("--bench-trws", default=os.path.join(here, "..", "..", "build", "release", "bench", "bench_trws"))
args = parser.parse_args()

t0 = time.perf_counter()
model = gmopt.read_uai(args.file)
print("%s: %d nodes, %d edges, %d labels, %s; read in %.2f s" % (
    os.path.basename(args.file), model.num_nodes, model.num_edges, model.max_labels, model.kind,
    time.perf_counter() - t0))

walls, insides = [], []
for _ in range(args.repeats):
    t0 = time.perf_counter()
    r = gmopt.trws(model, max_iterations=args.iterations, bound_tolerance=-1, extract_every=0)
    labels = r.labeling
    walls.append(time.perf_counter() - t0)
    insides.append(r.time_s)
    assert labels.shape == (model.num_nodes,)
wall, inside = statistics.median(walls), statistics.median(insides)
overheads = [w - i for w, i in zip(walls, insides)]
print("TRW-S %d iterations, median of %d: Python call %.4f s, the solver's own time %.4f s (setup %.4f s)" % (
    args.iterations, args.repeats, wall, inside, r.setup_s))
print("overhead of the Python call: median %.2f ms = %.2f %% of the solve (max %.2f ms)" % (
    1e3 * statistics.median(overheads), 100 * statistics.median(overheads) / inside, 1e3 * max(overheads)))
print("energy %.1f, bound %.1f, status %s" % (r.energy, r.lower_bound, r.status))

if os.path.exists(args.bench_trws):
    out = subprocess.run([args.bench_trws, "--benchmark_filter=tsukuba_potts/%d/0$" % args.iterations,
                          "--benchmark_format=json", "--benchmark_repetitions=3"], capture_output=True, text=True)
    rows = [b for b in json.loads(out.stdout)["benchmarks"] if b.get("aggregate_name") == "median"]
    if rows:
        scale = {"ms": 1e-3, "s": 1.0, "us": 1e-6, "ns": 1e-9}[rows[0]["time_unit"]]
        print("bench_trws %s in the same run: %.4f s (median of 3)" % (rows[0]["run_name"], rows[0]["real_time"] * scale))
