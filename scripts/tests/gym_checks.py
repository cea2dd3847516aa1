"""What the Gymnasium tests share: the warnings Gymnasium's checkers always give on armenv's
spaces, and a runner that fails on any other warning."""
import warnings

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
