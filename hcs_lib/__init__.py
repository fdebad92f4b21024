"""hcs_lib: the library behind hcs-book.

Modules, one per thesis concept:

- :mod:`hcs_lib.sim`       the dynamic driving simulator (eqs 2-1..2-21) and pedal actions
- :mod:`hcs_lib.roads`     random roads (eq 2-22), the s-curve, geometry and the road view
- :mod:`hcs_lib.features`  the model input space {x^nx, u^nu, z^nr} (eqs 2-25..2-29)
- :mod:`hcs_lib.subjects`  the six virtual subjects standing in for the human drivers
- :mod:`hcs_lib.data`      runs X^(i,j): generation, file format, loading
- :mod:`hcs_lib.cache`     the on-disk cache of expensive results
- :mod:`hcs_lib.plotting`  figure and table plumbing for the chapters
"""
__version__ = "0.1.0"
