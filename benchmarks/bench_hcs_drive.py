"""A cascade HCS model in the loop: the drive's compiled loop against its Python loop, same process.

A Cq model (quickprop cascade, 4 hidden units, input space {x^3, u^3, z^10}) fitted on a virtual
subject's run drives one car over road #5 (as Chapter 4's drives of road #5 do), two ways:

* baseline: :func:`hcs_lib.plant.control.drive`'s Python loop, calling ``HCSModel.act`` once a step;
* library: the model's ``compiled_steps`` (:func:`hcs_lib.learning.hcs_model.cascade_steps`), the
  whole drive in compiled code.

Both must give the same run, bit for bit; the ratio is the compiled loop's speed-up.

Run: .venv/bin/python benchmarks/bench_hcs_drive.py
"""
import time

import numpy as np

from hcs_lib.learning.hcs_model import HCSModel
from hcs_lib.learning.networks import CascadeNetwork
from hcs_lib.plant import roads, subjects
from hcs_lib.plant.control import drive, steps_to_drive
from hcs_lib.plant.input_space import InputSpace


def main():
    road = roads.make_road(1, 6000.0)
    run = subjects.drive_subject("Groucho", road, seed=2)
    net = CascadeNetwork(trainer="quickprop", max_hidden=4, n_candidates=8, qp_max_epochs=100, patience=20,
                         random_state=0)
    model = HCSModel(InputSpace.short(3, 3, 10), net, random_state=0).fit([run], [road])
    test = roads.make_road(5)
    n = steps_to_drive(test)
    drive(model, test, 50, v0=0.0)                      # compile
    t = time.perf_counter()
    (fast,) = drive(model, test, n, v0=0.0, stop_offroad=20.0)
    t_fast = time.perf_counter() - t
    model.compiled_steps = lambda: None                 # the drive falls back to its Python loop
    t = time.perf_counter()
    (slow,) = drive(model, test, n, v0=0.0, stop_offroad=20.0)
    t_slow = time.perf_counter() - t
    same = all(np.array_equal(fast[c], slow[c]) for c in ("x", "y", "delta", "phi", "d_xi"))
    steps = len(fast["t"]) - 1
    print(f"Cq model ({model.network_.n_hidden_} hidden units) over road #5, {steps:,} steps: Python loop "
          f"{t_slow / steps * 1e6:.1f} us a step, compiled loop {t_fast / steps * 1e6:.1f} us a step, "
          f"ratio {t_slow / t_fast:.2f}x; runs identical: {same}")
    if not same:
        raise SystemExit("the compiled loop drove another run than the Python loop")


if __name__ == "__main__":
    main()
