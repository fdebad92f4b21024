"""Compiling the kernels on an empty cache: two processes at once, with hcs_lib's compile locks and without.

Two processes start together on an empty numba cache and each needs the same two groups of kernels:
a discrete HMM fitted by Baum-Welch (the E-step and the log-likelihoods) and a fixed network trained by
NDEKF.  In "same order" both need the HMM first; in "crossed" one needs the network first, as two
workers given different jobs do.  Without the locks (numba's plain ``njit(cache=True)``: the baseline,
run in this same script) each process compiles every kernel itself; with them (:mod:`hcs_lib._jit`)
each kernel is compiled once and the other process loads it.  Reports the two processes' CPU seconds
and the wall time of each case, and the ratios.

Run: .venv/bin/python benchmarks/bench_compile.py
"""
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# one process of a case: the locks off (baseline) or on, then the two groups of kernels in the given order
_WORKER = r"""
import json, os, sys, time
locks, order, ready, go = sys.argv[1] == "1", sys.argv[2], sys.argv[3], sys.argv[4]
import hcs_lib._jit as J
if not locks:
    J._lock_compiles = lambda dispatcher, name: None     # numba's plain njit(cache=True)
import numpy as np
from hcs_lib.learning.networks import FixedNetwork
from hcs_lib.validation.hmm import DiscreteHMM

def hmm():
    m = DiscreteHMM(4, 16, random_state=0, max_iter=3).fit([np.arange(50) % 16])
    m.log_likelihood([np.arange(20) % 16])

def net():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (60, 3))
    FixedNetwork(trainer="ndekf", n_hidden=3, epochs=2, random_state=0).fit(X, X[:, :2] ** 2)

open(ready, "w").close()
while not os.path.exists(go):
    time.sleep(0.001)
c0 = time.process_time()
for step in ((hmm, net) if order == "hmm" else (net, hmm)):
    step()
print(json.dumps({"cpu": time.process_time() - c0}))
"""


def run_case(locks: bool, orders) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "numba")}
        go = tmp / "go"
        procs = [subprocess.Popen([sys.executable, "-c", _WORKER, "1" if locks else "0", order, str(tmp / f"r{i}"),
                                   str(go)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for i, order in enumerate(orders)]
        while not all((tmp / f"r{i}").exists() for i in range(len(orders))):
            if any(p.poll() is not None for p in procs):
                raise RuntimeError([p.communicate()[1][-2000:] for p in procs])
            time.sleep(0.01)
        t0 = time.perf_counter()
        go.touch()
        cpu = 0.0
        for p in procs:
            out, err = p.communicate()
            if p.returncode:
                raise RuntimeError(err[-2000:])
            cpu += json.loads(out.strip().splitlines()[-1])["cpu"]
        return {"wall": time.perf_counter() - t0, "cpu": cpu}


def main():
    print("two processes compiling the same kernels on an empty numba cache (HMM E-step, NDEKF fixed network)")
    for label, orders in (("same order", ("hmm", "hmm")), ("crossed", ("hmm", "net"))):
        base = run_case(False, orders)
        ours = run_case(True, orders)
        print(f"  {label:10s}  numba njit(cache=True): {base['cpu']:5.1f} CPU-s, {base['wall']:5.1f} s wall;  "
              f"hcs_lib._jit: {ours['cpu']:5.1f} CPU-s, {ours['wall']:5.1f} s wall;  "
              f"CPU {base['cpu'] / ours['cpu']:.2f}x, wall {base['wall'] / ours['wall']:.2f}x")


if __name__ == "__main__":
    main()
