"""What the Gymnasium tests share: the warnings Gymnasium's checkers always give on armenv's
spaces, a runner that fails on any other warning, and a bit-for-bit comparison of results."""
import warnings

import numpy as np

# check_env's remarks on observation fields that are unbounded by nature (velocities, efforts)
UNAVOIDABLE = ("A Box observation space minimum value is -infinity",
               "A Box observation space maximum value is infinity")
# check_env's own remark on an env made without gymnasium.make (it then cannot test render modes)
NO_SPEC = "Not able to test alternative render modes due to the environment not having a spec"


def gym_warnings(fn, allowed=()):
    """(function, allowed message parts) => its result; fails on any other warning."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = fn()
    unexpected = [str(w.message) for w in caught
                  if not any(a in str(w.message) for a in UNAVOIDABLE + tuple(allowed))]
    assert not unexpected, unexpected
    return result


def assert_same(a, b, what):
    """(two results: arrays, dicts of them, tuples, object arrays) => equal bit for bit, with
    the same dtypes and keys; `what` names the place in the failure."""
    if isinstance(a, dict):
        assert sorted(a) == sorted(b), (what, sorted(a), sorted(b))
        for k in a:
            assert_same(a[k], b[k], what + "." + k)
    elif isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), what
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, "%s[%d]" % (what, k))
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert a.shape == b.shape, what
        for x, y in zip(a, b):
            assert_same(x, y, what)
    else:
        np.testing.assert_array_equal(a, b, err_msg=what)
        assert np.asarray(a).dtype == np.asarray(b).dtype, what
