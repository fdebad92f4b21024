"""hcs_lib: the library behind hcs-book.

Modules, one per thesis concept:

- :mod:`hcs_lib.sim`         the dynamic driving simulator (eqs 2-1..2-21) and the pedal actions
- :mod:`hcs_lib.roads`       random roads (eq 2-22), the s-curve, geometry and the road view
- :mod:`hcs_lib.features`    the model input space {x^nx, u^nu, z^nr} (eqs 2-25..2-29)
- :mod:`hcs_lib.subjects`    the six virtual subjects standing in for the human drivers
- :mod:`hcs_lib.data`        runs X^(i,j): generation, file format, loading
- :mod:`hcs_lib.control`     the controller interface: any driver in the loop, N cars per call, stability profiles
- :mod:`hcs_lib.nn`          cascade and fixed networks (Ck, Cq, Fk, Fq)
- :mod:`hcs_lib.ndekf`       node-decoupled extended Kalman filtering
- :mod:`hcs_lib.quickprop`   quickprop
- :mod:`hcs_lib.problems`    the five learning problems of section 3.4.1
- :mod:`hcs_lib.hcs_model`   HCS models: an input space plus a learned map (Chapter 4)
- :mod:`hcs_lib.mlp`         a PyTorch MLP trained by Adam, the modern baseline
- :mod:`hcs_lib.hmm`         discrete hidden Markov models (Appendix B)
- :mod:`hcs_lib.vq`          the LBG vector quantiser
- :mod:`hcs_lib.spectral`    normalisation, framing, Fourier and Walsh power spectra
- :mod:`hcs_lib.similarity`  the stochastic similarity measure and its rivals (Chapter 6)
- :mod:`hcs_lib.classification`        Chapter 7's classification experiments
- :mod:`hcs_lib.learning_comparison`   Chapter 3's comparison experiments
- :mod:`hcs_lib.continuous_learning`   Chapter 4's continuous HCS models and their tests in the loop
- :mod:`hcs_lib.datasets`    real data shipped with the book (Japanese Vowels)
- :mod:`hcs_lib.thesis`      the thesis's printed numbers, for comparison
- :mod:`hcs_lib.cache`, :mod:`hcs_lib.config`, :mod:`hcs_lib.plotting`   plumbing
"""
__version__ = "0.1.0"
