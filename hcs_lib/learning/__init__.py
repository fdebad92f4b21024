"""Learning human control strategies: NDEKF, quickprop, cascade and fixed networks,
the MLP baseline, the learning problems of section 3.4.1, and HCS models
(thesis Chapters 3 and 4).
"""
