"""Validating models by stochastic similarity: discrete HMMs, the LBG vector
quantiser, spectral preprocessing, the similarity measure sigma and its rivals
(dynamic time warping in :mod:`.dtw`) (thesis Chapter 6 and Appendix B).

Every compiled (``@njit``) kernel of the subpackage lives in :mod:`hcs_lib.validation._kernels`
(the HMM's forward-backward passes, E-step and Baum-Welch loop, DTW; imported by :mod:`.hmm` and
:mod:`.dtw`) or :mod:`hcs_lib.validation._vq_kernels` (the quantiser's searches, imported by :mod:`.vq`
and by the hybrid controller's compiled step, which is why they stand apart).
"""
