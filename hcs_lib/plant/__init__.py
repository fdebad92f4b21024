"""The plant: the driving simulator, its roads, the model input space, the virtual
subjects who drive it, their runs, and the closed-loop controller interface
(thesis Chapter 2 and Appendix A).  Nothing here knows about the book's quick mode.

Every compiled (``@njit``) kernel of the plant lives in :mod:`hcs_lib.plant._kernels`
(the RK4 step, the road table's queries, the subjects' decisions, the closed-loop drive's
per-car work); :mod:`.sim`, :mod:`.roads`, :mod:`.subjects`, :mod:`.control` and
:mod:`.recorder` import them from there.
"""
