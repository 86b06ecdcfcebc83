"""The chain system: generated transfer functions against the numeric path."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from resvib import Chain, ResvibError
from resvib import coordinate_weights as feedback_weights

from . import golden


def random_chain(rng, n):
    return Chain(rng.uniform(0.5, 3, n), rng.uniform(0.0, 2, n), rng.uniform(50, 900, n))


def evaluate(num, den, s):
    return np.polyval(num, s) / np.polyval(den, s)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_generated_receptance_equals_numeric_inverse(n):
    rng = np.random.default_rng(10 + n)
    for _ in range(3):
        chain = random_chain(rng, n)
        mass, damping, stiffness, _, _ = chain.matrices()
        for s in rng.normal(size=4) + 1j * rng.uniform(0.5, 30, 4):
            column = np.linalg.solve(s**2 * mass + s * damping + stiffness, np.eye(n)[:, 0])
            for j in range(1, n + 1):
                num, den = chain.receptance(j)
                np.testing.assert_allclose(evaluate(num, den, s), column[j - 1], rtol=1e-9)


@pytest.mark.parametrize("n", [1, 3, 5])
def test_generated_and_numeric_paths_agree(n):
    rng = np.random.default_rng(n)
    chain = random_chain(rng, n)
    assert chain.uses_generated_transfer
    weights = feedback_weights("average", n)
    a = chain.closed_loop((0.7, 1.3, 0.2), weights)
    b = chain._numeric_closed_loop((0.7, 1.3, 0.2), weights, n, True)
    np.testing.assert_allclose(a[1], b[1], rtol=1e-7, atol=1e-9 * np.abs(a[1]).max())
    # numerators: the numeric path drops leading coefficients below its round-off
    # (~1e-16 of the largest), so compare values on the imaginary axis and off it
    for s in [0.5j, 3j, 20j, -0.2 + 5j]:
        np.testing.assert_allclose(evaluate(*a, s), evaluate(*b, s), rtol=1e-7)


def plant_from_python_control(chain):
    """State space from z to all coordinates, built independently of resvib's TF code."""
    return chain.linear_model().to_statespace()


@pytest.mark.parametrize("n", [2, 4, 7])
@pytest.mark.parametrize("feedback", ["average", "last"])
def test_closed_loop_equals_python_control_feedback(n, feedback):
    rng = np.random.default_rng(100 + n)
    chain = random_chain(rng, n)
    gains = (0.5, 3.0, 0.2)
    weights = np.array(feedback_weights(feedback, n))
    plant = plant_from_python_control(chain)  # state space z -> x1..xn
    p_n = control.ss2tf(plant[n - 1, 0])
    p_w = control.ss2tf(control.ss([], [], [], weights.reshape(1, -1)) * plant)
    pid = control.tf([gains[2], gains[0], gains[1]], [1, 0])
    # x_n = P_n G (r - P_w/P_n x_n): feedback() of the forward path on the sensed ratio
    closed = control.feedback(pid * p_n, p_w / p_n, sign=-1)
    num, den = chain.closed_loop(gains, feedback)
    for s in [0.3 + 2j, -0.1 + 7j, 1.5 + 0.5j]:
        want = closed(s)
        np.testing.assert_allclose(evaluate(num, den, s), want, rtol=1e-8)


def test_thesis_variant_differs_only_in_feedback_damping(thesis_chain, undamped_chain):
    chain = thesis_chain
    physical = chain.closed_loop((10, 5, 0.5))
    variant = chain.closed_loop((10, 5, 0.5), feedback_damping=False)
    # same numerator polynomial up to the monic scaling of the denominators
    np.testing.assert_allclose(physical[0] / physical[0][0], variant[0] / variant[0][0])
    assert not np.allclose(physical[1], variant[1])
    undamped = undamped_chain
    a, b = undamped.closed_loop((1, 2, 3)), undamped.closed_loop((1, 2, 3),
                                                                  feedback_damping=False)
    np.testing.assert_allclose(a[1], b[1])


def test_thesis_frequencies_within_0_1_percent(thesis_chain):
    modes = thesis_chain.linear_model().modes()
    np.testing.assert_allclose(modes.natural_frequencies_hz, [1.042, 2.738, 3.899, 5.652],
                               rtol=1e-3)
    np.testing.assert_allclose(modes.damped_frequencies_hz, [1.042, 2.737, 3.894, 5.644],
                               rtol=1e-3)
    np.testing.assert_allclose(modes.damping_ratios, [0.0111, 0.0294, 0.0464, 0.0517],
                               atol=6e-5)


def test_p_only_loop_cancels_the_explicit_integrator(thesis_chain):
    num, den = thesis_chain.closed_loop((1.0, 0.0, 0.0))
    assert len(den) == 9 and den[-1] != 0  # degree 2n, not 2n + 1 with a root at s = 0


def test_long_chain_uses_numeric_path():
    chain = Chain([1] * 10, [0.1] * 10, [100] * 10)
    assert chain.uses_generated_matrices is False and chain.uses_generated_transfer is False
    num, den = chain.receptance()
    mass, damping, stiffness, _, _ = chain.matrices()
    s = 0.2 + 3j
    col = np.linalg.solve(s**2 * mass + s * damping + stiffness, np.eye(10)[:, 0])
    np.testing.assert_allclose(evaluate(num, den, s), col[-1], rtol=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(masses=[1, -1], dampers=[0, 0], springs=[1, 1]), r"masses\[1\] = -1: must be pos"),
        (dict(masses=[1, float("nan")], dampers=[0, 0], springs=[1, 1]), "must be finite"),
        (dict(masses=[1, 1], dampers=[0, -2], springs=[1, 1]), "dampers.1. = -2: must not be neg"),
        (dict(masses=[1, 1], dampers=[0, 0], springs=[1, -5]), "springs.1. = -5"),
        (dict(masses=[1, 1], dampers=[0], springs=[1, 1]), "dampers has 1 values, masses has 2"),
        (dict(masses=[], dampers=[], springs=[]), "at least one mass"),
        (dict(masses="11", dampers=[], springs=[]), "must be a list"),
    ],
)
def test_bad_chain_parameters(kwargs, message):
    with pytest.raises(ResvibError, match=message):
        Chain(**kwargs)


def test_bad_feedback(thesis_chain):
    with pytest.raises(ResvibError, match="has 3 weights, the model has 4 coordinates"):
        feedback_weights("1,1,1", 4)
    with pytest.raises(ResvibError, match="feedback = 'middle'"):
        feedback_weights("middle", 4)
    with pytest.raises(ResvibError, match="output = 7"):
        thesis_chain.receptance(7)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 7).flatmap(
        lambda n: st.tuples(
            st.lists(st.floats(0.05, 50), min_size=n, max_size=n),
            st.lists(st.floats(0, 20), min_size=n, max_size=n),
            st.lists(st.floats(0.5, 5e3), min_size=n, max_size=n),
        )
    )
)
def test_random_chains_are_well_posed(params):
    masses, dampers, springs = params
    model = Chain(masses, dampers, springs).linear_model()
    for matrix in (model.M, model.C, model.K):
        np.testing.assert_array_equal(matrix, matrix.T)
    assert np.all(np.linalg.eigvalsh(model.M) > 0)
    assert np.all(np.linalg.eigvalsh(model.C) >= -1e-9 * max(1, np.abs(model.C).max()))
    assert np.all(np.linalg.eigvalsh(model.K) > 0)  # grounded through k1 > 0
    f = model.modes().natural_frequencies_hz
    assert np.all(f > 0) and np.all(np.diff(f) >= 0)


def test_eq_2_46_is_a_p_only_loop_of_the_thesis_variant():
    rep = golden.reproduction("eq-2.46")
    off = [c.column for c in rep.cells if not c.reading_matches]
    assert off == ["s^0"]  # the printed 3.6e10 for 3.6e12
    assert any(c.reading_matches and c.deviation and abs(c.deviation) > 0.02
               for c in rep.cells)  # the physical loop differs in the damper terms
