"""Validating models by stochastic similarity: discrete HMMs, the LBG vector
quantiser, spectral preprocessing, the similarity measure sigma and its rivals
(thesis Chapter 6 and Appendix B).
"""
