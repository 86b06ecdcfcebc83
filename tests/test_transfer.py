"""Chain transfer functions against exact rational arithmetic and frequency responses
against an extended-precision (mpmath) solve, 0.01 Hz - 10 kHz, for chains of 1 to 12
masses (issue 17, section 2); the evaluation condition κ; models without closed forms."""

from __future__ import annotations

import json
import warnings
from fractions import Fraction

import control
import mpmath
import numpy as np
import pytest

from resvib import Chain, ResvibError, load_system
from resvib.cli import main
from resvib.systems.chain import chain_polynomials
from resvib.transfer import (
    CONDITION_WARNING,
    POLYNOMIAL_TOLERANCE,
    PolynomialConditionWarning,
    accurate_transfer_function,
    band_frequencies,
    evaluation_condition,
    polynomial_condition,
)

U = 2.0**-53
SIZES = range(1, 13)
#: 0.01 Hz to 10 kHz, 10 points a decade (the resonances are added per chain).
BAND = np.logspace(-2, 4, 61)


# ------------------------------------------------------------------ exact references
def _add(a, b):
    out = [Fraction(0)] * max(len(a), len(b))
    for i, v in enumerate(a):
        out[i] += v
    for i, v in enumerate(b):
        out[i] += v
    return out


def _mul(a, b):
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _trim(p):
    p = list(p)
    while len(p) > 1 and p[-1] == 0:
        p.pop()
    return p


def exact_receptances(m, c, k):
    """N_j, D (ascending, exact) by the classical three-term continuant, which subtracts:
    phi_i = A_ii phi_{i+1} - e_{i+1}^2 phi_{i+2}, (A^-1)_j1 = e_2..e_j phi_{j+1}/phi_1."""
    n = len(m)
    m, c, k = ([Fraction(v) for v in values] for values in (m, c, k))
    e = [[k[i], c[i]] for i in range(n)] + [[Fraction(0)]]
    diagonal = [_add(_add(e[i], e[i + 1]), [0, 0, m[i]]) for i in range(n)]
    phi = [None] * n + [[Fraction(1)], [Fraction(0)]]
    for i in range(n - 1, -1, -1):
        phi[i] = _add(_mul(diagonal[i], phi[i + 1]),
                      [-v for v in _mul(_mul(e[i + 1], e[i + 1]), phi[i + 2])])
    nums, couplings = [], [Fraction(1)]
    for j in range(n):
        if j > 0:
            couplings = _mul(couplings, e[j])
        nums.append(_trim(_mul(couplings, phi[j + 1])))
    return nums, _trim(phi[0])


def exact_closed_loop(m, c, k, gains, weights, j, feedback_damping=True):
    """Eq. 2.42 times s D(s) in exact arithmetic (ascending)."""
    nums, den = exact_receptances(m, c, k)
    kp, ki, kd = (Fraction(g) for g in gains)
    c1, k1 = Fraction(c[0]), Fraction(k[0])
    cf = c1 if feedback_damping else Fraction(0)
    pid = [ki, kp, kd]
    sensed = [Fraction(0)]
    for w, num in zip(weights, nums, strict=True):
        sensed = _add(sensed, [Fraction(w) * v for v in num])
    closed_den = _add([Fraction(0)] + den, _mul(_mul([k1, cf], pid), sensed))
    return _trim(_mul(_mul([k1, c1], pid), nums[j - 1])), _trim(closed_den)


def monic(num, den):
    """Exact ascending num, den as descending monic lists (common s^k cancelled)."""
    num, den = _trim(num), _trim(den)
    while len(num) > 1 and len(den) > 1 and num[0] == 0 and den[0] == 0:
        num, den = num[1:], den[1:]
    return [v / den[-1] for v in num[::-1]], [v / den[-1] for v in den[::-1]]


def relative_error(computed, exact) -> float:
    """Largest relative error of float coefficients against exact Fractions."""
    assert len(computed) == len(exact), (len(computed), len(exact))
    worst = Fraction(0)
    for got, want in zip(computed, exact, strict=True):
        if want == 0:
            assert got == 0
            continue
        worst = max(worst, abs(Fraction(float(got)) - want) / abs(want))
    return float(worst)


def random_chain(n: int, seed: int) -> Chain:
    """Positive parameters spanning two to three decades each."""
    rng = np.random.default_rng(seed)
    return Chain(10 ** rng.uniform(-1, 1, n), 10 ** rng.uniform(-2, 1, n),
                 10 ** rng.uniform(1, 4, n), name=f"random {n}")


def chains():
    yield load_system("thesis-chain")
    for n in SIZES:
        yield random_chain(n, 1000 + n)
    yield Chain([1.0] * 12, [0.1] * 12, [100.0] * 12, name="uniform 12")


CHAINS = list(chains())


def parameters(chain):
    return chain.masses, chain.dampers, chain.springs


# ------------------------------------------------------------------ (a) coefficients
@pytest.mark.parametrize("n", SIZES)
def test_recurrence_is_the_exact_inverse_column(n):
    """In exact arithmetic the subtraction-free recurrence equals the classical
    continuant and solves A(s) N(s) = D(s) e_1 as a polynomial identity."""
    chain = random_chain(n, n)
    m, c, k = ([Fraction(v) for v in values] for values in parameters(chain))
    nums, den = chain_polynomials(m, c, k)
    want_nums, want_den = exact_receptances(*parameters(chain))
    assert [_trim(p) for p in nums] == want_nums and _trim(den) == want_den
    e = [[k[i], c[i]] for i in range(n)] + [[Fraction(0)]]
    for row in range(n):
        diagonal = _add(_add(e[row], e[row + 1]), [0, 0, m[row]])
        total = _mul(diagonal, nums[row])
        if row > 0:
            total = _add(total, [-v for v in _mul(e[row], nums[row - 1])])
        if row < n - 1:
            total = _add(total, [-v for v in _mul(e[row + 1], nums[row + 1])])
        assert _trim(total) == (_trim(den) if row == 0 else [0])


@pytest.mark.parametrize("chain", CHAINS, ids=lambda c: c.name)
def test_open_loop_coefficients_within_their_bound_of_exact(chain):
    n = chain.n
    bound = (600 if chain.uses_generated_transfer else 6 * n + 5) * U
    nums, den = exact_receptances(*parameters(chain))
    k1, c1 = Fraction(chain.springs[0]), Fraction(chain.dampers[0])
    for j in range(1, n + 1):
        for computed, exact in ((chain.receptance(j), monic(nums[j - 1], den)),
                                (chain.base_transfer(j), monic(_mul([k1, c1], nums[j - 1]),
                                                               den))):
            for got, want in zip(computed, exact, strict=True):
                assert relative_error(got, want) <= min(bound, 1e-12)


LOOPS = [((0.7, 1.3, 0.2), "average"), ((10.0, 5.0, 0.5), "last"), ((1.0, 0.0, 0.0), "average"),
         ((0.0, 2.0, 3.0), "first")]


def _weights(spec, n):
    if spec == "first":
        return [1.0] + [0.0] * (n - 1)
    return [1.0 / n] * n if spec == "average" else [0.0] * (n - 1) + [1.0]


@pytest.mark.parametrize("chain", CHAINS, ids=lambda c: c.name)
def test_closed_loop_coefficients_within_their_bound_of_exact(chain):
    n = chain.n
    bound = (600 if chain.uses_generated_transfer else 8 * n + 18) * U
    for gains, spec in LOOPS:
        weights = _weights(spec, n)
        for j in sorted({1, n}):
            for damping in (True, False):
                exact = monic(*exact_closed_loop(*parameters(chain), gains, weights, j,
                                                 damping))
                computed = chain.closed_loop(gains, weights, j, feedback_damping=damping)
                for got, want in zip(computed, exact, strict=True):
                    assert relative_error(got, want) <= min(bound, 1e-12)


@pytest.mark.parametrize("n", [2, 4, 7, 12])
def test_signed_gains_and_weights_are_rounded_once_from_exact(n):
    """A negative gain or weight makes the sums cancel: such loops are computed in
    rational arithmetic, so each coefficient is the correctly rounded exact value."""
    chain = random_chain(n, 50 + n)
    weights = [(-1.0) ** i / n for i in range(n)]
    for gains in [(-0.3, 2.0, 0.1), (0.5, -1.0, 0.2), (1.0, 0.5, 0.25)]:
        exact = monic(*exact_closed_loop(*parameters(chain), gains, weights, n))
        computed = chain.closed_loop(gains, weights, n)
        for got, want in zip(computed, exact, strict=True):
            assert got.tolist() == [float(v) for v in want]


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_generated_polynomials_equal_the_recurrence(n):
    chain = random_chain(n, 70 + n)
    assert chain.uses_generated_transfer
    nums, den = chain._numeric_receptances()
    for j in range(1, n + 1):
        num, monic_den = chain.receptance(j)
        np.testing.assert_allclose(num, nums[j - 1], rtol=700 * U, atol=0)
        np.testing.assert_allclose(monic_den, den, rtol=700 * U, atol=0)
    weights = _weights("average", n)
    for a, b in zip(chain.closed_loop((0.7, 1.3, 0.2), weights),
                    chain._numeric_closed_loop((0.7, 1.3, 0.2), weights, n, True),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=700 * U, atol=0)


def test_a_long_chain_has_the_right_degrees():
    """ss2tf gave a 6-mass chain spurious s^10 ... s^6 numerator terms."""
    chain = random_chain(6, 6)
    for j in range(1, 7):
        num, den = chain.receptance(j)
        assert len(den) == 13 and len(num) == 2 * (6 - j) + (j - 1) + 1


def test_coefficients_beyond_double_range_are_refused():
    chain = Chain([1.0] * 80, [1.0] * 80, [1e4] * 80)  # det K = 1e320
    with pytest.raises(ResvibError, match="degree 160 has coefficients beyond double range"):
        chain.receptance()
    assert np.isfinite(chain.receptance_response(2j * np.pi * 3.0))


# ------------------------------------------------------------------ (b) responses
def mp_columns(chain, frequencies_hz, dps=40):
    """x = A(jω)^-1 e_1 by an mpmath LU at ``dps`` digits (the reference): the mpmath
    columns, one a frequency."""
    n = chain.n
    out = []
    with mpmath.workdps(dps):
        m, c, k = ([mpmath.mpf(v) for v in values] for values in parameters(chain))
        for f in frequencies_hz:
            s = mpmath.mpc(0, 2 * mpmath.pi * mpmath.mpf(float(f)))
            a = mpmath.zeros(n, n)
            for i in range(n):
                e = c[i] * s + k[i]
                a[i, i] += m[i] * s**2 + e
                if i > 0:
                    a[i - 1, i - 1] += e
                    a[i - 1, i] -= e
                    a[i, i - 1] -= e
            rhs = mpmath.zeros(n, 1)
            rhs[0] = 1
            out.append((s, mpmath.lu_solve(a, rhs)))
    return out


def as_complex(columns) -> np.ndarray:
    return np.array([[complex(x[i]) for i in range(len(x))] for _, x in columns])


def mp_closed_loop(chain, columns, gains, weights, dps=40) -> np.ndarray:
    """X_n/X_r of eq. 2.42 from the mpmath columns, in mpmath."""
    out = []
    with mpmath.workdps(dps):
        kp, ki, kd = (mpmath.mpf(g) for g in gains)
        c1, k1 = mpmath.mpf(chain.dampers[0]), mpmath.mpf(chain.springs[0])
        w = [mpmath.mpf(v) for v in weights]
        for s, x in columns:
            pid = kp + ki / s + kd * s
            sensed = sum(wi * x[i] for i, wi in enumerate(w))
            out.append(complex((c1 * s + k1) * pid * x[len(w) - 1]
                               / (1 + (c1 * s + k1) * pid * sensed)))
    return np.array(out)


def band(chain):
    return np.unique(np.concatenate([
        BAND, chain.linear_model().modes().damped_frequencies_hz]))


@pytest.fixture(scope="module")
def references():
    out = {}
    for chain in CHAINS:
        columns = mp_columns(chain, band(chain))
        out[chain.name] = (as_complex(columns), columns)
    return out


def worst(computed, reference):
    return float(np.max(np.abs(computed - reference) / np.abs(reference)))


@pytest.mark.parametrize("chain", CHAINS, ids=lambda c: c.name)
def test_frequency_responses_within_1e10_of_mpmath(chain, references):
    reference = references[chain.name][0]
    f = band(chain)
    s = 2j * np.pi * f
    n = chain.n
    for j in range(1, n + 1):
        assert worst(chain.receptance_response(s, j), reference[:, j - 1]) < 1e-10
    base = (chain.dampers[0] * s + chain.springs[0])[:, None]
    model = chain.linear_model()
    assert worst(model.frequency_response(s)[:, :, 0], base * reference) < 1e-10
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PolynomialConditionWarning)
        tf = model.to_transfer_function(input="z", output=f"x{n}")
    assert worst(tf(s), base[:, 0] * reference[:, -1]) < 1e-10
    response = tf.frequency_response(2 * np.pi * f)  # what a Bode plot draws
    assert worst(response.magnitude.reshape(-1), np.abs(base[:, 0] * reference[:, -1])) < 1e-10


@pytest.mark.parametrize("chain", CHAINS[::3], ids=lambda c: c.name)
def test_closed_loop_response_within_1e10_of_mpmath(chain, references):
    columns = references[chain.name][1]
    s = 2j * np.pi * band(chain)
    n = chain.n
    for gains, spec in LOOPS:
        weights = _weights(spec, n)
        want = mp_closed_loop(chain, columns, gains, weights)
        assert worst(chain.closed_loop_response(s, gains, weights), want) < 1e-10
        tf = chain.closed_loop_transfer_function(gains, weights)
        assert worst(tf(s), want) < 1e-10


def test_closed_loop_response_equals_its_polynomials_where_they_are_well_conditioned(
        thesis_chain):
    s = 2j * np.pi * np.logspace(-2, 2, 50)
    for gains in [(10, 5, 0.5), (0.5, 3, 0.2), (1, 0, 0)]:
        num, den = thesis_chain.closed_loop(gains)
        np.testing.assert_allclose(thesis_chain.closed_loop_response(s, gains),
                                   np.polyval(num, s) / np.polyval(den, s), rtol=1e-12)


# ------------------------------------------------------------------ (c) condition
def test_evaluation_condition_is_exact_against_mpmath():
    num, den = CHAINS[-1].receptance()
    for f in [0.01, 2.9637, 158.0, 1e4]:
        with mpmath.workdps(80):
            w = mpmath.mpf(2) * mpmath.pi * mpmath.mpf(f)
            w = mpmath.mpf(float(w))  # κ is that of the double ω the code uses
            value = mpmath.polyval([mpmath.mpf(float(v)) for v in den], mpmath.mpc(0, w))
            size = sum(abs(mpmath.mpf(float(v))) * w ** (len(den) - 1 - i)
                       for i, v in enumerate(den))
            want = float(size / abs(value))
        assert evaluation_condition(den, f)[0] == pytest.approx(want, rel=1e-12)


def test_kappa_predicts_the_loss_of_horner_evaluation(references):
    """κ of the thesis chain is a few hundred; a uniform, lightly damped 12-mass chain
    reaches 2e8: Horner's rule on its (exact) polynomials then misses the mpmath solve
    by about κ u, which the direct solves do not."""
    thesis, uniform = CHAINS[0], CHAINS[-1]
    assert polynomial_condition(*thesis.receptance()).worst[0] < 1e3
    condition = polynomial_condition(*uniform.receptance())
    assert condition.worst[0] > CONDITION_WARNING and condition.warning.startswith("warning:")
    f = band(uniform)
    s = 2j * np.pi * f
    num, den = uniform.receptance()
    horner = np.polyval(num, s) / np.polyval(den, s)
    reference = references[uniform.name][0][:, -1]
    error = worst(horner, reference)
    assert 1e-10 < error < 2 * len(den) * U * condition.worst[0]
    assert worst(uniform.receptance_response(s), reference) < 1e-10


def test_to_transfer_function_warns_where_kappa_exceeds_the_limit():
    model = CHAINS[-1].linear_model()
    with pytest.warns(PolynomialConditionWarning, match=r"κ = 2\.\d+e\+08 > 1e\+07"):
        model.to_transfer_function(input="z", output="x12")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        CHAINS[0].linear_model().to_transfer_function(input="z", output="x4")


def test_band_grid_includes_the_given_resonances():
    grid = band_frequencies([1.0421, 5e4, -1.0])
    assert 1.0421 in grid and grid[0] == 0.01 and grid[-1] == 1e4 and len(grid) == 602


# ------------------------------------------------------------------ (d) other models
def test_chain_model_polynomials_are_the_chains(thesis_chain):
    tf = thesis_chain.linear_model().to_transfer_function(input="z", output="x4")
    num, den = thesis_chain.base_transfer()
    assert np.asarray(tf.num[0][0]).tolist() == num.tolist()
    assert np.asarray(tf.den[0][0]).tolist() == den.tolist()
    mimo = thesis_chain.linear_model().to_transfer_function()
    assert np.asarray(mimo.num[1][0]).tolist() == thesis_chain.base_transfer(2)[0].tolist()


def test_beam_polynomials_from_the_pencil_reproduce_the_solves(thesis_beam):
    model = thesis_beam.linear_model()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no SciPy BadCoefficients, no condition warning
        tf = model.to_transfer_function(input="F_tip", output="tip_y")
    num, den = np.asarray(tf.num[0][0]), np.asarray(tf.den[0][0])
    assert len(den) == 2 * model.n_dof + 1 and not np.any(den[1::2]) and not np.any(num[1::2])
    f = band_frequencies()
    s = 2j * np.pi * f
    solved = model.frequency_response(s)[:, 2, 0]
    np.testing.assert_array_equal(tf(s), solved)
    assert worst(np.polyval(num, s) / np.polyval(den, s), solved) < POLYNOMIAL_TOLERANCE
    # the undamped beam's poles are the squared natural frequencies
    omega = 2 * np.pi * model.modes().natural_frequencies_hz
    np.testing.assert_allclose(np.sort(np.abs(np.roots(den))), np.sort(np.repeat(omega, 2)),
                               rtol=1e-8)


def test_a_damped_random_model_goes_through_the_rosenbrock_pencil():
    from resvib import LinearModel

    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3))
    mass = a @ a.T + 3 * np.eye(3)
    stiffness = 100 * (np.eye(3) + 0.1 * np.ones((3, 3)))
    model = LinearModel(mass, 0.02 * stiffness, stiffness, B0=rng.normal(size=(3, 1)),
                        B1=rng.normal(size=(3, 1)), input_names=("u",))
    tf = model.to_transfer_function(input="u", output="q2")
    s = 2j * np.pi * band_frequencies()
    solved = model.frequency_response(s)[:, 1, 0]
    assert worst(np.polyval(tf.num[0][0], s) / np.polyval(tf.den[0][0], s), solved) < 1e-9


@pytest.mark.parametrize("name", ["thesis-steel-link", "composite-0-90", "thesis-robot"])
def test_large_models_refuse_polynomials_in_one_line(name):
    system = load_system(name)
    model = (system.linear_model((0.0, 0.0, 0.0)) if name == "thesis-robot"
             else system.linear_model())
    with pytest.raises(ResvibError, match="would be meaningless") as error:
        model.to_transfer_function(input=model.input_names[0], output=model.output_names[-1])
    assert "\n" not in str(error.value) and "to_statespace()" in str(error.value)


def test_accurate_transfer_function_evaluates_by_its_function():
    tf = accurate_transfer_function([1.0], [1.0, 1.0], lambda s: 2.0 / (s + 1.0))
    assert tf(1j) == pytest.approx(2.0 / (1j + 1.0))
    plain = tf * 1  # python-control's own objects evaluate the polynomials
    assert plain(1j) == pytest.approx(1.0 / (1j + 1.0))
    assert control.poles(tf) == pytest.approx([-1.0])


# ------------------------------------------------------------------ the command line
def run(capsys, *argv):
    status = main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_tf_prints_kappa_and_direct_solve_values(capsys, thesis_chain):
    status, out, _ = run(capsys, "tf", "thesis-chain", "--frequencies", "0.5,1.042,1000")
    assert status == 0 and "evaluation condition κ(ω)" in out and "warning" not in out
    rows = [line.split() for line in out.splitlines()[-3:]]
    got = np.array([float(r[1]) for r in rows])
    want = np.abs(thesis_chain.receptance_response(2j * np.pi * np.array([0.5, 1.042, 1e3])))
    np.testing.assert_allclose(got, want, rtol=1e-5)  # printed to 6 digits


def test_tf_json_gives_the_condition_and_the_response(capsys, thesis_chain):
    status, out, _ = run(capsys, "tf", "thesis-chain", "--pid", "10,5,0.5", "--json",
                         "--frequencies", "1,10")
    data = json.loads(out)
    assert status == 0 and list(data) == ["inputs", "num", "den", "condition", "response"]
    assert data["inputs"]["frequencies_hz"] == [1.0, 10.0]
    condition = polynomial_condition(*thesis_chain.closed_loop((10, 5, 0.5)))
    assert data["condition"] == condition.to_dict() and data["condition"]["warning"] is None
    want = thesis_chain.closed_loop_response(2j * np.pi * np.array([1.0, 10.0]), (10, 5, 0.5))
    np.testing.assert_allclose(data["response"]["magnitude"], np.abs(want), rtol=1e-15)


def test_tf_warns_in_one_line_for_an_ill_conditioned_chain(capsys, tmp_path):
    path = tmp_path / "uniform.toml"
    row = ", ".join
    path.write_text(f"[chain]\nmasses = [{row(['1.0'] * 12)}]\n"
                    f"dampers = [{row(['0.1'] * 12)}]\nsprings = [{row(['100.0'] * 12)}]\n")
    status, out, _ = run(capsys, "tf", str(path))
    warning = [line for line in out.splitlines() if line.startswith("warning:")]
    assert status == 0 and len(warning) == 1 and "2.45e+08" in warning[0]


@pytest.mark.parametrize("value", ["0,1", "x", "nan"])
def test_tf_refuses_bad_frequencies(capsys, value):
    status, _, err = run(capsys, "tf", "thesis-chain", "--frequencies", value)
    assert status == 2 and "--frequencies" in err and len(err.strip().splitlines()) == 1
