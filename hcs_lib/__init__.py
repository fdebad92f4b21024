"""hcs_lib: the library behind hcs-book, in subpackages by the thesis's parts.

- :mod:`hcs_lib.plant`        the system being controlled and its drivers (Chapter 2, Appendix A)

  - :mod:`~hcs_lib.plant.sim`          the dynamic driving simulator (eqs 2-1..2-21) and the pedal actions
  - :mod:`~hcs_lib.plant.roads`        random roads (eq 2-22), the s-curve, geometry and the road view
  - :mod:`~hcs_lib.plant.input_space`  the model input space {x^nx, u^nu, z^nr} (eqs 2-25..2-29)
  - :mod:`~hcs_lib.plant.subjects`     the six virtual subjects standing in for the human drivers
  - :mod:`~hcs_lib.plant.runs`         runs X^(i,j): the file format and the Table A-1 statistics
  - :mod:`~hcs_lib.plant.control`      the controller interface: any driver in the loop, N cars a call
  - :mod:`~hcs_lib.plant.recorder`     drive the simulator yourself (section 2.2.1, Fig. 2-1) and record a run
  - :mod:`~hcs_lib.plant._kernels`     the plant's compiled kernels (integration, road geometry, the
    subjects' decisions, the closed-loop step; the drive's state travels as one ``DriveState``)

- :mod:`hcs_lib.learning`     learning human control strategies (Chapters 3, 4, 5 and section 9.2)

  - :mod:`~hcs_lib.learning.ndekf`      node-decoupled extended Kalman filtering
  - :mod:`~hcs_lib.learning.quickprop`  quickprop
  - :mod:`~hcs_lib.learning.networks`   cascade and fixed networks (Ck, Cq, Fk, Fq)
  - :mod:`~hcs_lib.learning.mlp`        an MLP trained by Adam or L-BFGS (torch's initial weights), the modern baseline
  - :mod:`~hcs_lib.learning.lbfgs`      L-BFGS with a strong-Wolfe line search (torch's, in NumPy)
  - :mod:`~hcs_lib.learning.problems`   the five learning problems of section 3.4.1
  - :mod:`~hcs_lib.learning.hcs_model`  HCS models: an input space plus a learned map
  - :mod:`~hcs_lib.learning.hybrid`     Chapter 5's hybrid controller: Ck steering, an HMM/VQ stochastic
    pedal, and the switched architecture of Fig. 5-13
  - :mod:`~hcs_lib.learning.spsa`       model optimisation by SPSA (section 9.2)
  - :mod:`~hcs_lib.learning._kernels`   the learning part's compiled kernels (NDEKF, quickprop, L-BFGS, the
    benchmark functions, a cascade HCS model's and the hybrid controller's drive loops)

- :mod:`hcs_lib.validation`   validating models by stochastic similarity (Chapter 6, Appendix B)

  - :mod:`~hcs_lib.validation.hmm`         discrete hidden Markov models
  - :mod:`~hcs_lib.validation.vq`          the LBG vector quantiser
  - :mod:`~hcs_lib.validation.spectral`    normalisation, framing, Fourier and Walsh power spectra
  - :mod:`~hcs_lib.validation.similarity`  the similarity measure sigma and its rivals
  - :mod:`~hcs_lib.validation.monitor`     sigma as an online monitor of a control strategy (section 9.2)
  - :mod:`~hcs_lib.validation.dtw`         dynamic time warping, Chapter 7's modern rival of sigma
  - :mod:`~hcs_lib.validation._kernels`    the compiled HMM recursions and DTW
  - :mod:`~hcs_lib.validation._vq_kernels` the quantiser's compiled searches (apart: the hybrid step calls them)

- :mod:`hcs_lib.experiments`  one driver per chapter; the only layer that reads the quick-mode flag

  - :mod:`~hcs_lib.experiments.data`      the book's roads and the virtual subjects' runs over them (cached)
  - :mod:`~hcs_lib.experiments.protocol`  what the chapters share: the four runs, the signals and
    transforms
  - :mod:`~hcs_lib.experiments.encoding`  eq 8-1's encoding and ``compare`` (apart: they need the HMMs)
  - :mod:`~hcs_lib.experiments.ch03`      Chapter 3's learning comparison (Table 3-2, noisy runs)
  - :mod:`~hcs_lib.experiments.ch04`      Chapter 4's continuous HCS models and their tests in the loop
  - :mod:`~hcs_lib.experiments.ch05`      Chapter 5's hybrid controllers on the four runs
  - :mod:`~hcs_lib.experiments.ch07`      Chapter 7's classification of drivers
  - :mod:`~hcs_lib.experiments.ch08`      Chapter 8's validation of the models against their humans
  - :mod:`~hcs_lib.experiments.ch09`      Chapter 9's proposals made experiments (SPSA, the monitor)
  - :mod:`~hcs_lib.experiments.appB`      Appendix B's three forms of multi-sequence Baum-Welch
  - :mod:`~hcs_lib.experiments.reader`    Appendix C: the reader's own runs, modelled and validated
  - :mod:`~hcs_lib.experiments.compare`   two runs compared in one call (``run_similarity``)
  - :mod:`~hcs_lib.experiments.verdicts`  the chapters' judgements of the thesis's claims: the decision
    rule in the package, one module per chapter (:mod:`~hcs_lib.experiments.verdicts.ch03`,
    :mod:`~hcs_lib.experiments.verdicts.ch04`, :mod:`~hcs_lib.experiments.verdicts.ch05`,
    :mod:`~hcs_lib.experiments.verdicts.ch06`, :mod:`~hcs_lib.experiments.verdicts.ch07`,
    :mod:`~hcs_lib.experiments.verdicts.ch08`, :mod:`~hcs_lib.experiments.verdicts.ch09`,
    :mod:`~hcs_lib.experiments.verdicts.appB`) and Chapter 9's board of them all
    (:mod:`~hcs_lib.experiments.verdicts.scoreboard`)

- at the top: :mod:`~hcs_lib.base` (the one estimator contract every model follows:
  scikit-learn's, plus storage as plain arrays), :mod:`~hcs_lib.thesis` (the thesis's printed
  numbers), :mod:`~hcs_lib.datasets` (real data shipped with the book), :mod:`~hcs_lib.plotting`,
  :mod:`~hcs_lib.diagrams` (the thesis's schematics, drawn from the objects they explain),
  and the plumbing :mod:`~hcs_lib._cache` (cached results, keyed by the code),
  :mod:`~hcs_lib._config`, :mod:`~hcs_lib._executor` (independent jobs on local processes or a
  Dask cluster), :mod:`~hcs_lib._jit` (the kernels' decorator: numba's cached ``njit``, compiled
  once a machine however many processes ask at once) and :mod:`~hcs_lib._timings` (the measured
  build times each page states).

The ``__init__`` of ``plant``, ``learning`` and ``validation`` only documents the part:
import the module you need (``from hcs_lib.plant import roads``).  ``hcs_lib.experiments``
re-exports what every chapter uses (``QUICK``, ``quick_or_full``, ``book_road``, ``load_run``).
CONTRIBUTING.md says how the floors depend on each other and how to add to them.
"""
__version__ = "0.1.0"
