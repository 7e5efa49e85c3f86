import numpy as np
import pytest

from helpers import rel_err


def test_rel_err_sees_differences():
    # guards against a tolerance helper that compares a value with itself
    assert rel_err([1.0, 2.0], [1.0, 2.0]) == 0.0
    assert rel_err([1.0, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert rel_err(np.zeros(3), np.zeros(3)) == 0.0
    assert rel_err([1e-3, 0], [0, 0]) == pytest.approx(1e-3)
