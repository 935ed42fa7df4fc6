"""The plant's scalar helpers: ``to_float`` of every scalar type the plant
is converted to, and the sign of a torque or speed (zero has none).

Found by mutation testing (benchmarks/mutation.py). mutmut 3.10 does not
mutate the plant's methods (they are defined inside the decorated Drake
template ``SeaPlant_``), so these module-level helpers are what it checks
in seacd_drake/systems/plant.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression

from seacd_drake.systems import plant


@pytest.mark.parametrize(
    "value",
    [2.5, np.float64(2.5), AutoDiffXd(2.5, np.array([1.0, 0.0])), Expression(2.5)],
)
def test_to_float_gives_a_python_float_of_the_value(value):
    result = plant.to_float(value)
    assert type(result) is float and result == 2.5


def test_to_float_of_a_float_is_itself():
    x = 0.1 + 0.2
    assert plant.to_float(x) is x


@pytest.mark.parametrize(
    "value, sign",
    [(0.0, 0.0), (-0.0, 0.0), (0.5, 1.0), (3.0, 1.0), (1e-300, 1.0), (-0.5, -1.0), (-1e-300, -1.0)],
)
def test_sign_of_a_torque_or_speed(value, sign):
    assert plant._sign(value) == sign
