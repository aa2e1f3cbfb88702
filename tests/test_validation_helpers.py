"""tulip_qp.validation: one wording, naming the owner, the setting and the bad value."""

import math

import numpy as np
import pytest

from tulip_qp.validation import check_choice, check_integer, check_number


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda: check_number("QP gain", "icp_gain", -1.0, 0),
            "QP gain icp_gain must be a finite number >= 0, got -1.0",
        ),
        (lambda: check_number("push", "sigma", 0.0, 0, 1, strict_minimum=True, unit="s"), "in (0, 1] s, got 0.0"),
        (lambda: check_number("", "--speed", math.nan), "--speed must be a finite number, got nan"),
        (lambda: check_number("x", "gain", True), "x gain must be a finite number, got True"),
        (lambda: check_number("x", "gain", "1"), "x gain must be a finite number, got '1'"),
        (lambda: check_integer("MPC setting", "cold_iterations", 0, 1), "must be an integer >= 1, got 0"),
        (lambda: check_integer("x", "n", 2.0, 1), "x n must be an integer >= 1, got 2.0"),
        (lambda: check_choice("simulation", "engine", "bullet", ("pinocchio", "mujoco")), "got 'bullet'"),
    ],
)
def test_a_bad_value_is_named(call, message):
    with pytest.raises(ValueError) as error:
        call()
    assert message in str(error.value)


def test_good_values_pass():
    check_number("x", "a", np.float32(0.5), 0, 1, strict_minimum=True, strict_maximum=True)
    check_number("x", "a", 0, 0)
    check_integer("x", "n", np.int64(3), 1, 3)
    check_choice("x", "direction", -1, (1, -1))
