"""Validating models by stochastic similarity: discrete HMMs, the LBG vector
quantiser, spectral preprocessing, the similarity measure sigma and its rivals
(dynamic time warping in :mod:`.dtw`) (thesis Chapter 6 and Appendix B).

Every compiled (``@njit``) kernel of the subpackage lives in :mod:`hcs_lib.validation._kernels`
(the quantiser's searches, the HMM's forward-backward passes and E-step, DTW); :mod:`.vq`,
:mod:`.hmm` and :mod:`.dtw` import them from there.
"""
