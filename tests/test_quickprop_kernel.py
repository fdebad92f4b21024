"""The compiled quickprop step against the NumPy transcription it replaced, bit for bit."""
import numpy as np

from hcs_lib.learning.quickprop import QuickpropState, quickprop_step


def _numpy_step(w, slope, state, epsilon, mu=1.75, decay=0.0):
    """The previous implementation (array operations), the oracle."""
    s = slope + decay * w
    d = state.prev_step
    p = state.prev_slope
    shrink = mu / (1.0 + mu)
    step = np.zeros_like(w)
    neg, pos, zero = d < 0, d > 0, d == 0
    step -= np.where((neg & (s > 0)) | (pos & (s < 0)) | zero, epsilon * s, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        quad = d * s / (p - s)
    cap_neg = neg & (s >= shrink * p)
    cap_pos = pos & (s <= shrink * p)
    step += np.where(cap_neg | cap_pos, mu * d, 0.0)
    step += np.where((neg & ~cap_neg) | (pos & ~cap_pos), np.nan_to_num(quad), 0.0)
    w += step
    state.prev_step = step
    state.prev_slope = s
    return step


def test_the_compiled_step_is_the_numpy_step_bit_for_bit():
    rng = np.random.default_rng(0)
    for _trial in range(100):
        shape = (7, 9)
        w = rng.normal(size=shape)
        st = QuickpropState(shape)
        w2, st2 = w.copy(), QuickpropState(shape)
        for e in range(30):
            g = rng.normal(size=shape) * rng.choice([0.0, 1.0, 1e-300, 1e300], size=shape, p=[.1, .8, .05, .05])
            if e % 7 == 3:                       # the slope equals the previous one: the parabola's 0/0 and x/0
                with np.errstate(invalid="ignore"):
                    g = st.prev_slope - 1e-4 * w
            with np.errstate(all="ignore"):
                a = _numpy_step(w, g, st, 0.01, 1.75, 1e-4)
                b = quickprop_step(w2, g, st2, 0.01, 1.75, 1e-4)
            for x, y in ((w, w2), (a, b), (st.prev_step, st2.prev_step), (st.prev_slope, st2.prev_slope)):
                np.testing.assert_array_equal(x, y)
                assert np.array_equal(np.signbit(x), np.signbit(y))
