"""Learning human control strategies: NDEKF, quickprop, cascade and fixed networks,
the MLP baseline, the learning problems of section 3.4.1, and HCS models
(thesis Chapters 3 and 4), and the hybrid controller of Chapter 5.

Every compiled (``@njit``) kernel of the subpackage lives in :mod:`hcs_lib.learning._kernels`
(NDEKF's epochs, quickprop's step, L-BFGS's two-loop recursion, the Mackey-Glass integrator, a
cascade HCS model's controls and drive loop, the hybrid controller's step and drive loop);
:mod:`.ndekf`, :mod:`.networks`, :mod:`.quickprop`, :mod:`.lbfgs`, :mod:`.problems`,
:mod:`.hcs_model` and :mod:`.hybrid` import them from there.
"""
