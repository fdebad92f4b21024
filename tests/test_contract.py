"""One estimator contract (hcs_lib.base, issue 29): every estimator of the library passes the checks of
scikit-learn's ``check_estimator`` that apply to it, and the contract's own checks.

scikit-learn's structural checks run on each class constructed with its defaults (every parameter has
one): cloneable, no attribute set in ``__init__``, parameters default-constructible, ``get_params``
invariant, ``set_params`` round trip, no error raised in ``__init__``/``set_params``.  Its data checks
(``check_fit_idempotent``, ``check_estimators_unfitted``, ``check_dont_overwrite_parameters``) are
skipped: they feed ``fit(X, y)`` random arrays, which the sequence, run and signal models of the thesis do
not take (``fit(sequences)``, ``fit(runs, roads)``, ``fit(datasets)``).  Their content is checked here
on each estimator's own data form instead, from ``tests/test_estimators.py``'s cases: ``fit`` returns
self, does not change a parameter, a refit gives the same result, and an unfitted use raises
NotFittedError.
"""
from __future__ import annotations

import copy
import importlib
import inspect
import pkgutil

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.utils import estimator_checks as sk
from test_estimators import CASES  # noqa: E402  (the estimators with a fit and a use on their own data)

import hcs_lib
from hcs_lib.base import Estimator, NotFittedError

#: scikit-learn checks that apply to every estimator, whatever data it takes.
STRUCTURAL = (sk.check_estimator_cloneable, sk.check_no_attributes_set_in_init,
              sk.check_parameters_default_constructible, sk.check_get_params_invariance, sk.check_set_params,
              sk.check_do_not_raise_errors_in_init_or_set_params)
#: Estimators whose fit needs more than a line of data here; checked for structure, and in their own tests.
OWN_TESTS = {"HybridModel": "tests/test_hybrid.py (fits on runs and a validation road)",
             "MLPClassifier": "tests/test_hybrid.py and tests/test_mlp_torch_oracle.py",
             "SimilarityMonitor": "tests/test_future_work.py (fits on a reference stream)"}


def _estimators():
    found = {}
    for m in pkgutil.walk_packages(hcs_lib.__path__, "hcs_lib."):
        mod = importlib.import_module(m.name)
        for name, cls in vars(mod).items():
            if (inspect.isclass(cls) and issubclass(cls, Estimator) and cls.__module__ == mod.__name__
                    and mod.__name__ != "hcs_lib.base"):
                found[name] = cls
    return found


ESTIMATORS = _estimators()


def test_every_estimator_is_checked_on_its_data():
    assert {"DiscreteHMM", "HCSModel", "HybridModel", "CascadeNetwork", "SimilarityMonitor"} <= set(ESTIMATORS)
    missing = set(ESTIMATORS) - set(CASES) - set(OWN_TESTS)
    assert not missing, f"estimators with no data case in tests/test_estimators.py: {sorted(missing)}"


#: (estimator, check) pairs skipped, with the reason.
SKIPS = {("HCSModel", "check_parameters_default_constructible"):
         "its default input space is an InputSpace (a frozen, immutable dataclass), a type scikit-learn's "
         "check does not list; the default is safe to share",
         ("HybridModel", "check_parameters_default_constructible"):
         "as HCSModel: the default InputSpace is immutable"}


@pytest.mark.parametrize("check", STRUCTURAL, ids=lambda c: c.__name__)
@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_scikit_learn_structural_checks(name, check):
    if (name, check.__name__) in SKIPS:
        pytest.skip(SKIPS[name, check.__name__])
    check(name, ESTIMATORS[name]())


@pytest.mark.parametrize("name", sorted(n for n in CASES if CASES[n][1] is not None))
def test_fit_returns_self_keeps_its_parameters_and_refits_the_same(name):
    make, fit, use = CASES[name]
    est = make()
    with pytest.raises(NotFittedError):
        use(est)
    before = copy.deepcopy(est.get_params(deep=False))
    assert fit(est) is est
    after = est.get_params(deep=False)
    for k, v in before.items():                     # fit changes no parameter
        assert type(after[k]) is type(v) and repr(after[k]) == repr(v), k
    first = np.asarray(use(est))
    again = np.asarray(use(fit(clone(est))))        # a refit of a clone gives the same result
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(np.asarray(use(fit(est))), first)     # and so does refitting itself


def test_score_is_one_float_higher_is_better():
    rng = np.random.default_rng(0)
    from hcs_lib.validation.hmm import DiscreteHMM
    from hcs_lib.validation.monitor import SimilarityMonitor
    hmm = DiscreteHMM(2, 3, random_state=0, max_iter=5).fit([rng.integers(0, 3, size=60)])
    s = hmm.score([np.array([0, 1, 2, 1])])
    assert isinstance(s, float)

    def ar(n, a, scale=1.0):
        x = np.zeros((n, 2))
        for t in range(1, n):
            x[t] = a * x[t - 1] + scale * rng.normal(size=2)
        return x
    mon = SimilarityMonitor(("HF", "W"), n_symbols=8, n_states=2, window_s=20.0, hop_s=10.0, n_consecutive=1,
                            random_state=0).fit(ar(3000, 0.9), [ar(3000, 0.9)])
    same, other = mon.score(ar(3000, 0.9)), mon.score(ar(3000, 0.1, 3.0))
    assert isinstance(same, float) and same > other          # higher: more like the reference
