import numpy as np
import pytest

import octrans as oc


def make_brachistochrone() -> oc.Problem:
    """The DESIGN.md brachistochrone, written out as a user would (not via the plugin)."""
    p = oc.Problem("brachistochrone")
    x = p.state("x", initial=0.0, final=10.0)
    y = p.state("y", initial=10.0, final=5.0)
    v = p.state("v", initial=0.0, bounds=(0.0, None))
    theta = p.control("theta", bounds=(0.0, np.pi))
    p.final_time(guess=2.0, bounds=(0.1, 10.0))
    p.dynamics({x: v * np.sin(theta), y: -v * np.cos(theta), v: 9.80665 * np.cos(theta)})
    p.minimize(p.tf)
    return p


@pytest.fixture
def brachistochrone() -> oc.Problem:
    return make_brachistochrone()


#: the cycloid's optimum (Bryson & Ho 1975, Sec. 2.7), x 0->10, y 10->5, g = 9.80665
BRACHISTOCHRONE_TF = 1.8016031224530813
