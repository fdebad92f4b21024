"""Profile the book's expensive workloads at full size: per-function shares of each (cProfile).

    python scripts/profile_workloads.py [--top 12] [WORKLOAD ...]

Workloads: one full-size trial of each Chapter 3 method on problem (B) (the 50-unit regime),
a Chapter 4 Cq and MLP fit (Larry, k = 3), one Chapter 7 similarity table.  Each runs in
this process with one BLAS thread (as the workers do) and an empty temporary cache; the
report gives its wall time and the functions with the largest own ("tottime") and
cumulative shares.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import tempfile
import time

os.environ.setdefault("HCS_QUICK", "0")
os.environ.setdefault("HCS_PROGRESS", "0")


def workloads():
    from hcs_lib.experiments import ch03, ch04, ch07
    w = {f"ch03 B {m}": (lambda m=m: ch03.run_trial("B", m, 0)) for m in ("Ck", "Cq", "Fk", "Fq", "Adam", "LBFGS")}
    w["ch04 Cq Larry k=3"] = lambda: ch04.fit_model("Larry", "Cq", 3)
    w["ch04 MLP Larry k=3"] = lambda: ch04.fit_model("Larry", "MLP", 3)
    w["ch07 similarity table"] = lambda: ch07.similarity_tables(0, 0, n_jobs=1)
    return w


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="workloads to run (default: all)")
    ap.add_argument("--top", type=int, default=12)
    args = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits

    from hcs_lib import _config
    from hcs_lib.experiments.data import load_run
    w = workloads()
    for name in args.names:
        if name not in w:
            sys.exit(f"unknown workload {name!r}; choose from {sorted(w)}")
    names = args.names or list(w)
    with tempfile.TemporaryDirectory() as d, threadpool_limits(1):
        _config.CACHE_DIR = d
        load_run("Larry", 2)           # the data, outside the profile
        for name in names:
            prof = cProfile.Profile()
            t0 = time.perf_counter()
            prof.runcall(w[name])
            wall = time.perf_counter() - t0
            for order in ("tottime", "cumulative"):
                buf = io.StringIO()
                st = pstats.Stats(prof, stream=buf)
                total = st.total_tt
                st.sort_stats(order)
                rows = []
                for func in st.fcn_list[:args.top]:
                    cc, nc, tt, ct, _ = st.stats[func]
                    rows.append(f"    {100 * (tt if order == 'tottime' else ct) / total:5.1f} %  {nc:>9}  "
                                f"{func[2]} ({os.path.basename(func[0])}:{func[1]})")
                print(f"== {name}: {wall:.1f} s wall; by {order}\n" + "\n".join(rows), flush=True)


if __name__ == "__main__":
    main()
