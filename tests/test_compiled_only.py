"""Compiled-only functions (spacerobot.cache.compiled_only): compiled code calls them, Python
is refused."""

import numpy as np
import pytest

from spacerobot.cache import compiled_only, njit


@compiled_only
def _scaled_sum(a, k):
    s = 0.0
    for x in a:
        s += k * x
    return s


@njit(cache=True)
def _caller(a):
    return _scaled_sum(a, 2.0) + 1.0


def test_compiled_code_calls_a_compiled_only_function():
    a = np.arange(4.0)
    assert _caller(a) == _scaled_sum.py_func(a, 2.0) + 1.0 == 13.0


def test_python_calling_a_compiled_only_function_is_refused_by_name():
    message = r"test_compiled_only\._scaled_sum is called from compiled code only"
    with pytest.raises(TypeError, match=message):
        _scaled_sum(np.arange(4.0), 2.0)


def test_the_spatial_controller_is_refused_from_python_before_anything_compiles():
    from spacerobot.control import pose
    from spacerobot.simulation.spatial import POSE_COMMAND

    with pytest.raises(TypeError, match=r"pose\.partitions is called from compiled code only"):
        pose.partitions(None, None, None, None, None, 0)
    with pytest.raises(TypeError, match=r"POSE_COMMAND|command is called through a pointer"):
        POSE_COMMAND(None, None, None, None, 0.0, None, False, None)
