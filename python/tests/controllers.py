"""Controllers the tests run, importable by the agent processes the world starts."""

import numpy as np

import tether
from centroid import Centroid  # noqa: F401  (examples/python)


class Raises:
    """Answers zero, except at step ``at``, where it divides by zero."""

    def __init__(self, at=5):
        self.at = at

    def decide(self, view):
        if view.step == self.at:
            return 1 / 0
        return tether.Decision(np.zeros(2))


class RaisesAt5(Raises):
    def __init__(self):
        super().__init__(5)


class Echo:
    """Answers nothing at all, fast: the round trip alone."""

    def decide(self, view):
        return (0.0, 0.0)
