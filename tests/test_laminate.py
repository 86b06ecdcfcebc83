"""Classical lamination theory."""

import numpy as np
import pytest

from resvib import ResvibError
from resvib.systems.laminate import Laminate, Ply, transformed_stiffness

GLASS = Ply(E1=23.8e9, E2=22.9e9, nu12=0.16, G12=3.4e9, thickness=0.25e-3, density=1780)


def test_single_isotropic_ply_gives_e_h3_over_12():
    e, nu, h = 70e9, 0.3, 2e-3
    ply = Ply(e, e, nu, e / (2 * (1 + nu)), h)
    laminate = Laminate((ply,))
    _, b, d = laminate.abd()
    np.testing.assert_allclose(b, 0, atol=1e-6)
    assert d[0, 0] == pytest.approx(e * h**3 / (12 * (1 - nu**2)))
    assert laminate.bending_stiffness_per_width("narrow") == pytest.approx(e * h**3 / 12)


def test_zero_degree_laminate_equals_the_ply_modulus():
    unidirectional = Ply(140e9, 10e9, 0.3, 5e9, 0.125e-3)
    laminate = Laminate.from_angles([0] * 8, unidirectional)
    assert laminate.effective_modulus("narrow") == pytest.approx(140e9, rel=1e-12)
    assert laminate.effective_modulus("plate") > 140e9  # Poisson restraint stiffens a plate


def test_rotation_by_90_degrees_swaps_the_axes():
    q0 = transformed_stiffness(GLASS)
    q90 = transformed_stiffness(Ply(**{**GLASS.__dict__, "angle": 90.0}))
    assert q90[0, 0] == pytest.approx(q0[1, 1]) and q90[1, 1] == pytest.approx(q0[0, 0])
    q45 = transformed_stiffness(Ply(**{**GLASS.__dict__, "angle": 45.0}))
    # invariant: Q11 + Q22 + 2 Q12 does not change with the angle
    assert q45[0, 0] + q45[1, 1] + 2 * q45[0, 1] == pytest.approx(q0[0, 0] + q0[1, 1] +
                                                                  2 * q0[0, 1])


def test_symmetric_laminate_has_no_coupling_and_45_is_softer():
    cross = Laminate.from_angles([0, 90, 0, 90, 90, 0, 90, 0], GLASS)
    angle = Laminate.from_angles([45, -45, 45, -45, -45, 45, -45, 45], GLASS)
    np.testing.assert_allclose(cross.abd()[1], 0, atol=1e-3)
    assert angle.effective_modulus() < 0.8 * cross.effective_modulus()
    # the narrow-beam limit never exceeds the plate limit
    for lam in (cross, angle):
        assert lam.effective_modulus("narrow") <= lam.effective_modulus("plate") * (1 + 1e-12)
    assert cross.thickness == pytest.approx(2e-3) and cross.density == pytest.approx(1780)


def test_bad_plies():
    with pytest.raises(ResvibError, match="thickness = -1"):
        Ply(1e9, 1e9, 0.3, 1e9, -1)
    with pytest.raises(ResvibError, match="nu12 = 3"):
        Ply(1e9, 1e9, 3, 1e9, 1e-3)
    with pytest.raises(ResvibError, match="model = 'wide'"):
        Laminate((GLASS,)).effective_modulus("wide")
