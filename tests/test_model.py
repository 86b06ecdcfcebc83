"""LinearModel: realisation, python-control conversion, modal analysis, validation."""

import numpy as np
import pytest

from resvib import LinearModel, ResvibError


def random_model(rng, n=3, with_b2=True):
    a = rng.normal(size=(n, n))
    mass = a @ a.T + n * np.eye(n)
    b = rng.normal(size=(n, n))
    stiffness = 100 * (b @ b.T + np.eye(n))
    damping = 0.05 * stiffness / 10 + 0.1 * mass
    return LinearModel(
        mass, damping, stiffness, B0=rng.normal(size=(n, 2)), B1=rng.normal(size=(n, 2)),
        B2=rng.normal(size=(n, 2)) if with_b2 else None, input_names=("a", "b"),
        output_matrix=rng.normal(size=(2, n)), output_names=("y1", "y2"),
    )


def test_state_space_realisation_equals_frequency_response():
    rng = np.random.default_rng(0)
    model = random_model(rng)
    a, b, c, d = model.state_space_matrices()
    for s in [0.3j, 2 + 5j, -0.5 + 11j]:
        direct = c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b) + d
        np.testing.assert_allclose(direct, model.frequency_response(s), rtol=1e-10)


def test_python_control_objects_match_the_model(thesis_chain):
    model = thesis_chain.linear_model()
    sys = model.to_statespace()
    assert sys.input_labels == ["z"] and sys.output_labels == ["x1", "x2", "x3", "x4"]
    tf = model.to_transfer_function(input="z", output="x4")
    for s in [0.5j, 6j, 1 + 2j]:
        want = model.frequency_response(s)[3, 0]
        np.testing.assert_allclose(sys(s)[3, 0], want, rtol=1e-10)
        np.testing.assert_allclose(tf(s), want, rtol=1e-13)  # evaluated by direct solves
    # X4/Z = (c1 s + k1) H41 from the generated polynomials
    num, den = thesis_chain.base_transfer()
    np.testing.assert_allclose(np.polyval(num, 2j) / np.polyval(den, 2j),
                               model.frequency_response(2j)[3, 0], rtol=1e-10)


def test_mimo_transfer_function_with_b2():
    rng = np.random.default_rng(1)
    model = random_model(rng)
    tf = model.to_transfer_function()
    for s in [1j, 3 + 4j]:
        np.testing.assert_allclose(tf(s), model.frequency_response(s), rtol=1e-13)
        # the pencil's polynomials themselves (Horner's rule)
        for i in range(2):
            for j in range(2):
                np.testing.assert_allclose(
                    np.polyval(tf.num[i][j], s) / np.polyval(tf.den[i][j], s),
                    model.frequency_response(s)[i, j], rtol=1e-8)


def test_modes_for_proportional_damping_match_the_closed_form():
    mass, stiffness = np.diag([2.0, 1.0]), np.array([[300.0, -100.0], [-100.0, 100.0]])
    model = LinearModel(mass, 0.01 * stiffness, stiffness)
    modes = model.modes()
    omega = 2 * np.pi * modes.natural_frequencies_hz
    np.testing.assert_allclose(modes.damping_ratios, 0.01 * omega / 2, rtol=1e-10)
    np.testing.assert_allclose(
        modes.damped_frequencies_hz,
        modes.natural_frequencies_hz * np.sqrt(1 - modes.damping_ratios**2), rtol=1e-10)
    np.testing.assert_allclose(modes.half_periods_s, 0.5 / modes.damped_frequencies_hz)


def test_overdamped_and_rigid_body_modes():
    over = LinearModel([[1.0]], [[30.0]], [[100.0]])  # zeta = 1.5
    modes = over.modes()
    assert modes.damping_ratios[0] == pytest.approx(1.5)
    assert modes.damped_frequencies_hz[0] == 0 and np.isinf(modes.half_periods_s[0])
    free = LinearModel(np.eye(2), np.zeros((2, 2)), [[1.0, -1.0], [-1.0, 1.0]])
    f = free.modes().natural_frequencies_hz
    assert f[0] == 0 and f[1] == pytest.approx(np.sqrt(2) / (2 * np.pi))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(M=[[1, 0], [0, 1]], C=[[0]], K=np.eye(2)), r"C has shape \(1, 1\)"),
        (dict(M=[[1, 0], [0, -1]], C=np.zeros((2, 2)), K=np.eye(2)), "not positive definite"),
        (dict(M=np.eye(2), C=np.zeros((2, 2)), K=[[1, 2], [0, 1]]), "K is not symmetric"),
        (dict(M=np.eye(2), C=[[0, np.inf], [np.inf, 0]], K=np.eye(2)), "must be finite"),
        (dict(M=np.eye(2), C=np.zeros((2, 2)), K=np.eye(2), input_names=("a",), B0=[1, 2, 3]),
         r"B0 has shape \(3, 1\)"),
    ],
)
def test_bad_models(kwargs, message):
    with pytest.raises(ResvibError, match=message):
        LinearModel(**kwargs)


def test_unknown_names_and_keywords_are_rejected(thesis_chain):
    model = thesis_chain.linear_model()
    with pytest.raises(ResvibError, match="output = 'x9'"):
        model.output_index("x9")
    with pytest.raises(TypeError):
        LinearModel(np.eye(1), np.eye(1), np.eye(1), dampin=1)  # type: ignore[call-arg]


def test_input_units_are_checked_and_kept_by_the_modal_projection():
    from resvib import Chain

    model = Chain([1, 1], [0.5, 0.5], [100, 100]).linear_model()
    assert model.input_units == ("m",) and model.input_unit() == "m"
    assert model.modal(2)[0].input_unit("z") == "m"
    with pytest.raises(ResvibError, match="input_units has 2 units: must have 1"):
        LinearModel(model.M, model.C, model.K, B0=model.B0, input_names=("z",),
                    input_units=("m", "N"))
    assert LinearModel(model.M, model.C, model.K, B0=model.B0,
                       input_names=("z",)).input_unit() == ""


def _arrow(n: int, corner: float):
    """A tridiagonal SPD matrix bordered by one dense row and column (like a joint's
    coordinate in a frame's M), its corner entry ``corner``."""
    import scipy.sparse

    main = scipy.sparse.diags([np.full(n - 1, -1.0), np.full(n, 4.0), np.full(n - 1, -1.0)],
                              [-1, 0, 1])
    border = np.full(n, 0.5)
    return scipy.sparse.bmat([[main, border[:, None]], [border[None], [[corner]]]],
                             format="csr")


def test_sparse_mass_with_dense_rows_is_checked_through_its_schur_complement():
    import scipy.sparse

    n = 2500  # above SCHUR_MIN_ROWS, where the dense row is set apart
    good, bad = _arrow(n, 400.0), _arrow(n, 1.0)  # the corner decides the sign
    np.linalg.cholesky(good.toarray())  # positive definite (dense, independently)
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.cholesky(bad.toarray())
    stiffness = scipy.sparse.identity(n + 1, format="csr")
    damping = scipy.sparse.csr_matrix((n + 1, n + 1))
    assert LinearModel(good, damping, stiffness).n_dof == n + 1
    with pytest.raises(ResvibError, match="M is not positive definite"):
        LinearModel(bad, damping, stiffness)


def test_a_sparse_model_pickles_and_its_workers_find_the_same_modes():
    """The stability check keeps K's LU for the first modes(count); a model sent to a
    process worker pickles without it (SuperLU cannot be pickled) and finds the same modes
    by factoring again."""
    import pickle

    import scipy.sparse

    n = 600
    k = scipy.sparse.diags([np.full(n - 1, -1.0), np.full(n, 2.5), np.full(n - 1, -1.0)],
                           [-1, 0, 1], format="csr")
    model = LinearModel(scipy.sparse.identity(n, format="csr"), 0.01 * k, k)
    assert "stiffness_factor" in model._cache
    copy = pickle.loads(pickle.dumps(model))
    assert "stiffness_factor" not in copy._cache and "stiffness_factor" in model._cache
    np.testing.assert_array_equal(copy.modes(3).natural_frequencies_hz,
                                  model.modes(3).natural_frequencies_hz)
