"""Linear second-order models M q'' + C q' + K q = B0 w + B1 w' + B2 w''.

Every system in resvib (chains, beams, links) becomes a :class:`LinearModel`.
Inputs ``w`` are named signals (a base displacement, a force, a joint angle);
the three input matrices let a signal act through springs (B0), dampers (B1)
and inertia (B2). Outputs are named linear combinations of the coordinates.

Transfer functions (their polynomials, how well they evaluate, the python-control object)
are :mod:`resvib.transfer`'s; :meth:`LinearModel.to_transfer_function` hands the model to it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse

from .errors import ResvibError, check_finite, check_memory
from .matrices import as_matrix, as_sparse, check_structure
from .modes import ModalResult, model_modes
from .transfer import model_transfer_function

__all__ = ["DENSE_LIMIT", "LinearModel", "as_model", "check_coordinate_outputs",
           "coordinate_weights"]

#: Largest sparse model (DOFs) given a dense state space; beyond it project on modes.
DENSE_LIMIT = 2000
def coordinate_weights(spec: str | Sequence[float], n: int) -> tuple[float, ...]:
    """Weights w_i of a sensed signal sum_i w_i q_i over n coordinates.

    Parameters
    ----------
    spec : str or sequence of float
        ``"average"`` (1/n each, the thesis' Figure 2.13), ``"last"`` (the last
        coordinate), or n dimensionless weights (a sequence, or a comma-separated string
        such as ``"0,0,0.5,0.5"``).
    n : int
        Number of coordinates.

    Returns
    -------
    tuple of float
        Dimensionless weights.

    Raises
    ------
    ResvibError
        For an unknown name, a wrong number of weights or a weight that is not finite.
    """
    if isinstance(spec, str):
        key = spec.strip().lower()
        if key == "average":
            return tuple([1.0 / n] * n)
        if key == "last":
            return tuple([0.0] * (n - 1) + [1.0])
        try:
            values = [float(v) for v in key.split(",")]
        except ValueError:
            raise ResvibError(
                f"feedback = {spec!r}: must be 'average', 'last' or {n} comma-separated numbers"
            ) from None
    else:
        try:
            values = [float(v) for v in spec]
        except (TypeError, ValueError):
            raise ResvibError(f"feedback = {spec!r}: must be {n} numbers") from None
    if len(values) != n:
        raise ResvibError(
            f"feedback = {spec!r}: has {len(values)} weights, the model has {n} coordinates"
        )
    return tuple(check_finite(f"feedback[{i}]", v) for i, v in enumerate(values))


def as_model(system) -> LinearModel:
    """The LinearModel of a system: itself, or ``system.linear_model()`` (a Chain, a Beam...).

    Parameters
    ----------
    system : LinearModel or a system
        Anything with a ``linear_model()`` method.

    Returns
    -------
    LinearModel

    Raises
    ------
    ResvibError
        If ``system`` is neither.
    """
    if isinstance(system, LinearModel):
        return system
    build = getattr(system, "linear_model", None)
    if build is None:
        raise ResvibError(f"model = {type(system).__name__}: must be a LinearModel or a "
                          "system with linear_model()")
    return build()


def check_coordinate_outputs(n: float) -> None:
    """Refuse a dense model of ``n`` coordinates whose outputs would be every coordinate
    (a dense n x n output matrix) when it does not fit the memory limit (a sparse model
    keeps that identity sparse).

    Parameters
    ----------
    n : float
        The number of coordinates (degrees of freedom), dimensionless.
    """
    check_memory(8.0 * n * n, f"a model of {n:.0f} degrees of freedom without named outputs "
                 "(fewer elements, or name outputs: [frame.sensor], [[frame.outputs]]) has "
                 "every coordinate an output, an n x n matrix")


@dataclass(frozen=True)
class LinearModel:
    """A linear time-invariant model M q'' + C q' + K q = B0 w + B1 w' + B2 w''.

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        Mass (kg or kg m^2), damping (N s/m) and stiffness (N/m) matrices in SI units.
    B0, B1, B2 : array_like, shape (n, m)
        Input matrices through which the input signals w (and their first and second
        time derivatives) act, SI (generalised force per unit of the input, of its rate
        and of its second rate). Missing ones are zero.
    input_names : sequence of str
        One name per input signal, e.g. ``("z",)`` for a base displacement.
    output_matrix : array_like, shape (p, n), optional
        Named outputs y = output_matrix @ q (a sparse matrix is kept sparse); defaults to
        the identity (every coordinate), sparse for a sparse model (never n x n dense).
        Dimensionless when the outputs are coordinates or their combinations.
    output_names : sequence of str, optional
        One name per output; defaults to the coordinate names.
    coordinate_names : sequence of str, optional
        Names of the generalised coordinates q; default ``q1 ... qn``.
    name : str
        A label for reports.
    output_units : sequence of str, optional
        The SI unit of each output (``"m"``, ``"rad"``); default read from the coordinate
        names (see :meth:`output_unit`). A modal projection keeps its parent's.
    input_units : sequence of str, optional
        The SI unit of each input signal w (``"m"`` for a base displacement, ``"rad"`` for
        a joint angle, ``"N"`` for a force); default unknown (``""``). A modal projection
        keeps its parent's.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B0: np.ndarray | None = None
    B1: np.ndarray | None = None
    B2: np.ndarray | None = None
    input_names: tuple[str, ...] = ()
    output_matrix: np.ndarray | None = None
    output_names: tuple[str, ...] = ()
    coordinate_names: tuple[str, ...] = ()
    name: str = "model"
    output_units: tuple[str, ...] = ()
    input_units: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        sparse = any(scipy.sparse.issparse(m) for m in (self.M, self.C, self.K))
        shape = np.shape(self.M) if not scipy.sparse.issparse(self.M) else self.M.shape
        if len(shape) != 2 or shape[0] != shape[1] or shape[0] == 0:
            raise ResvibError(f"M has shape {shape}: must be a non-empty square matrix")
        n = shape[0]
        set_ = object.__setattr__
        convert = as_sparse if sparse else as_matrix
        set_(self, "M", convert("M", self.M, (n, n)))
        set_(self, "C", convert("C", self.C, (n, n)))
        set_(self, "K", convert("K", self.K, (n, n)))
        m = len(self.input_names)
        for key in ("B0", "B1", "B2"):
            value = getattr(self, key)
            set_(self, key, np.zeros((n, m)) if value is None else as_matrix(key, value, (n, m)))
            getattr(self, key).setflags(write=False)
        coordinates = tuple(self.coordinate_names) or tuple(f"q{i + 1}" for i in range(n))
        if len(coordinates) != n:
            raise ResvibError(f"coordinate_names has {len(coordinates)} names: must have {n}")
        set_(self, "coordinate_names", coordinates)
        if self.output_matrix is None:
            # every coordinate; a sparse model keeps it sparse (n nonzeros, never n x n)
            if not sparse:
                check_coordinate_outputs(n)
            every = scipy.sparse.identity(n, format="csr") if sparse else np.eye(n)
            set_(self, "output_matrix", (as_sparse if sparse else as_matrix)(
                "output_matrix", every, (n, n)))
            set_(self, "output_names", tuple(self.output_names) or coordinates)
        elif scipy.sparse.issparse(self.output_matrix):
            shape_out = (self.output_matrix.shape[0], n)
            set_(self, "output_matrix", as_sparse("output_matrix", self.output_matrix,
                                                  shape_out))
        else:
            out = np.array(self.output_matrix, dtype=float)
            out = out.reshape(1, -1) if out.ndim == 1 else out
            set_(self, "output_matrix", as_matrix("output_matrix", out, (out.shape[0], n)))
        if len(self.output_names) != self.output_matrix.shape[0]:
            raise ResvibError(
                f"output_names has {len(self.output_names)} names: "
                f"must have {self.output_matrix.shape[0]} (one per output row)"
            )
        set_(self, "input_names", tuple(self.input_names))
        set_(self, "output_names", tuple(self.output_names))
        set_(self, "output_units", tuple(str(u) for u in self.output_units))
        if self.output_units and len(self.output_units) != len(self.output_names):
            raise ResvibError(f"output_units has {len(self.output_units)} units: must have "
                              f"{len(self.output_names)} (one per output)")
        set_(self, "input_units", tuple(str(u) for u in self.input_units))
        if self.input_units and len(self.input_units) != m:
            raise ResvibError(f"input_units has {len(self.input_units)} units: must have "
                              f"{m} (one per input)")
        sparse_copies, stiffness_factor = check_structure(self.M, self.C, self.K)
        if sparse_copies is not None:
            self._cache["sparse_mck"] = sparse_copies
        if stiffness_factor is not None:  # the check's LU of K, for the first modes(count)
            self._cache["stiffness_factor"] = stiffness_factor

    def __getstate__(self) -> dict:
        """The fields and the cache for pickling, without the stiffness factorisation
        (a SuperLU object cannot be pickled; modes() factors K again where it is gone)."""
        state = dict(self.__dict__)
        state["_cache"] = {k: v for k, v in self._cache.items() if k != "stiffness_factor"}
        return state

    def __setstate__(self, state: dict) -> None:
        """Restore a pickled model (see :meth:`__getstate__`)."""
        self.__dict__.update(state)

    def state_vector(self, initial_state=None) -> np.ndarray:
        """An initial state [q, q'] checked against the model (zeros for None).

        Parameters
        ----------
        initial_state : array_like, shape (2n,), optional
            [q, q'], SI (m or rad, and per s).

        Returns
        -------
        ndarray, shape (2n,)
            A copy, SI.

        Raises
        ------
        ResvibError
            For a wrong shape or a value that is not finite.
        """
        n = self.n_dof
        if initial_state is None:
            return np.zeros(2 * n)
        try:
            x = np.array(initial_state, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ResvibError(f"initial_state = {initial_state!r}: must be numbers") from None
        if x.shape != (2 * n,):
            raise ResvibError(f"initial_state has shape {np.shape(initial_state)}: must be "
                              f"({2 * n},) = [q, q']")
        if not np.all(np.isfinite(x)):
            raise ResvibError("initial_state: must be finite")
        return x

    # ------------------------------------------------------------------ sizes
    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates n."""
        return self.M.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of input signals m."""
        return len(self.input_names)

    def input_index(self, name: str) -> int:
        """Index of the input called ``name``.

        Parameters
        ----------
        name : str
            One of ``input_names``.

        Returns
        -------
        int

        Raises
        ------
        ResvibError
            For an unknown name.
        """
        if name not in self.input_names:
            raise ResvibError(f"input = {name!r}: unknown; this model has {list(self.input_names)}")
        return self.input_names.index(name)

    def output_index(self, name: str) -> int:
        """Index of the output called ``name``.

        Parameters
        ----------
        name : str
            One of ``output_names``.

        Returns
        -------
        int

        Raises
        ------
        ResvibError
            For an unknown name.
        """
        if name not in self.output_names:
            raise ResvibError(
                f"output = {name!r}: unknown; this model has {list(self.output_names)}"
            )
        return self.output_names.index(name)

    def output_row(self, output: str | int | None = None) -> np.ndarray:
        """The weights of one output on the coordinates q, as a new dense row.

        Parameters
        ----------
        output : str or int, optional
            The output's name or its index (default the last output).

        Returns
        -------
        ndarray, shape (n,)
            y = row @ q; dimensionless for coordinate outputs (a copy: edit it freely).
        """
        if output is None:
            index = len(self.output_names) - 1
        elif isinstance(output, str):
            index = self.output_index(output)
        else:
            index = int(output)
        row = self.output_matrix[index]
        if scipy.sparse.issparse(row):
            return np.asarray(row.toarray(), dtype=float).reshape(-1)
        return np.array(row, dtype=float).reshape(-1)

    def dense_output_matrix(self) -> np.ndarray:
        """The output matrix as a dense array (p x n; its memory is checked first).

        Returns
        -------
        ndarray, shape (p, n)
            Dimensionless for coordinate outputs. A sparse model keeps its output matrix
            sparse (every coordinate is an n x n identity); only the callers that need the
            dense form (a dense state-space realisation) ask for it.
        """
        if not scipy.sparse.issparse(self.output_matrix):
            return self.output_matrix
        check_memory(8.0 * self.output_matrix.shape[0] * self.n_dof,
                     f"{self.name}: the dense output matrix")
        return self.output_matrix.toarray()

    def output_unit(self, name: str | None = None) -> str:
        """SI unit of an output: ``"m"`` or ``"rad"``.

        The model's ``output_units`` where given; otherwise read from the coordinates the
        output combines: resvib's builders name rotational coordinates ``..._rx``,
        ``..._ry`` and ``..._rz`` (``n3_rz``); every other coordinate is a translation in m
        (``x4``, ``n87_y``, ``nS_ux``). An output made of rotations only is in rad, one of
        translations only in m; a mixture has no single unit (``""``).

        Parameters
        ----------
        name : str, optional
            One of ``output_names``; default the last.

        Returns
        -------
        str
            ``"m"``, ``"rad"`` or ``""``.

        Examples
        --------
        >>> import resvib
        >>> model = resvib.Chain([1, 1], [0.5, 0.5], [100, 100]).linear_model()
        >>> model.output_unit("x2")
        'm'
        """
        index = len(self.output_names) - 1 if name is None else self.output_index(name)
        if self.output_units:
            return self.output_units[index]
        used = [self.coordinate_names[i] for i in np.flatnonzero(self.output_row(index))]
        rotations = [c.rsplit("_", 1)[-1] in ("rx", "ry", "rz") for c in used]
        if rotations and all(rotations):
            return "rad"
        return "" if any(rotations) else "m"

    def input_unit(self, name: str | None = None) -> str:
        """SI unit of an input signal: the model's ``input_units`` entry, else ``""``.

        Parameters
        ----------
        name : str, optional
            One of ``input_names``; default the first.

        Returns
        -------
        str
            E.g. ``"m"`` (a base displacement), ``"rad"`` (a joint angle), ``"N"`` (a
            force); ``""`` where the model does not say.

        Examples
        --------
        >>> import resvib
        >>> resvib.Chain([1, 1], [0.5, 0.5], [100, 100]).linear_model().input_unit("z")
        'm'
        """
        index = 0 if name is None else self.input_index(name)
        return self.input_units[index] if self.input_units else ""

    # ----------------------------------------------------------- state space
    @property
    def is_sparse(self) -> bool:
        """True when M, C and K are stored sparse (large FE models)."""
        return scipy.sparse.issparse(self.M)

    def dense_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) as dense arrays (SI units), for the dense state-space operations.

        Returns
        -------
        (M, C, K) : ndarray, shape (n, n)
            Mass (kg), damping (N s/m) and stiffness (N/m) matrices.

        Raises
        ------
        ResvibError
            For a sparse model of more than :data:`DENSE_LIMIT` DOFs: project it on its
            lowest modes first (:meth:`modal`).
        """
        if not self.is_sparse:
            return self.M, self.C, self.K
        if self.n_dof > DENSE_LIMIT:
            raise ResvibError(
                f"{self.name}: {self.n_dof} DOFs are too many for a dense state space "
                f"(limit {DENSE_LIMIT}); project the model on its lowest modes with "
                "LinearModel.modal(count)")
        if "dense" not in self._cache:
            self._cache["dense"] = tuple(m.toarray() for m in (self.M, self.C, self.K))
        return self._cache["dense"]

    def state_matrix(self) -> np.ndarray:
        """A of x' = A x + ... with x = [q, q'], shape (2n, 2n), 1/s.

        Returns
        -------
        ndarray, shape (2n, 2n)
            [[0, I], [-M^-1 K, -M^-1 C]]; SI (blocks in 1/s^2 and 1/s). Cached: do not modify it.
        """
        if "A" not in self._cache:
            n = self.n_dof
            mass, damping, stiffness = self.dense_matrices()
            minv_k = np.linalg.solve(mass, stiffness)
            minv_c = np.linalg.solve(mass, damping)
            a = np.zeros((2 * n, 2 * n))
            a[:n, n:] = np.eye(n)
            a[n:, :n] = -minv_k
            a[n:, n:] = -minv_c
            self._cache["A"] = a
        return self._cache["A"]

    def state_space_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Proper state-space realisation (A, B, C, D) from the inputs w to the outputs y.

        The input derivatives are removed by the change of state p = q - E2 w,
        r = p' - E1 w with E2 = M^-1 B2 and E1 = M^-1 (B1 - C E2), so the state is
        x = [p, r] and y = output_matrix (p + E2 w).

        Returns
        -------
        A : ndarray, shape (2n, 2n)
            State matrix, SI (see :meth:`state_matrix`).
        B : ndarray, shape (2n, m)
            Input matrix, SI (state units per unit of input and second).
        C : ndarray, shape (p, 2n)
            Output matrix [output_matrix, 0], dimensionless for coordinate outputs.
        D : ndarray, shape (p, m)
            Feedthrough output_matrix E2, SI (output units per unit of input).
        """
        n = self.n_dof
        mass, damping, stiffness = self.dense_matrices()
        e2 = np.linalg.solve(mass, self.B2)
        e1 = np.linalg.solve(mass, self.B1 - damping @ e2)
        a = self.state_matrix()
        b = np.vstack([e1, np.linalg.solve(mass, self.B0 - stiffness @ e2 - damping @ e1)])
        outputs = self.dense_output_matrix()
        c = np.hstack([outputs, np.zeros_like(outputs)])
        d = outputs @ e2
        assert a.shape == (2 * n, 2 * n)
        return a, b, c, d

    def frequency_response(self, s: complex | np.ndarray) -> np.ndarray:
        """Transfer matrix y(s)/w(s) = Cy (s^2 M + s C + K)^-1 (B0 + s B1 + s^2 B2).

        Parameters
        ----------
        s : complex or array of complex
            Laplace variable(s), 1/s.

        Returns
        -------
        ndarray, shape (..., p, m)
        """
        s_arr = np.asarray(s, dtype=complex)
        flat = s_arr.reshape(-1)
        out = np.empty((flat.size, self.output_matrix.shape[0], self.n_inputs), dtype=complex)
        for i, si in enumerate(flat):
            dynamic = si**2 * self.M + si * self.C + self.K
            load = self.B0 + si * self.B1 + si**2 * self.B2
            if self.is_sparse:
                import scipy.sparse.linalg

                solution = scipy.sparse.linalg.splu(dynamic.tocsc()).solve(
                    np.asarray(load, dtype=complex))
            else:
                solution = np.linalg.solve(dynamic, load)
            out[i] = self.output_matrix @ solution
        return out.reshape(s_arr.shape + out.shape[1:])

    def to_statespace(self):
        """The model as a python-control ``StateSpace`` with named inputs and outputs.

        Returns
        -------
        control.StateSpace
            The realisation of :meth:`state_space_matrices` (SI units); states ``q``,
            ``q_dot`` (or ``p_q``, ``r_q`` when inputs act through B1 or B2).
        """
        import control

        a, b, c, d = self.state_space_matrices()
        n = self.n_dof
        if np.any(self.B1) or np.any(self.B2):
            # the realisation's states are p = q - E2 w and r = p' - E1 w, not q and q'
            states = [f"p_{q}" for q in self.coordinate_names] + [
                f"r_{q}" for q in self.coordinate_names
            ]
        else:
            states = [f"{q}" for q in self.coordinate_names] + [
                f"{q}_dot" for q in self.coordinate_names
            ]
        assert len(states) == 2 * n
        return control.ss(
            a, b, c, d,
            inputs=list(self.input_names), outputs=list(self.output_names), states=states,
            name=self.name,
        )

    def set_exact_transfer(self, polynomials: Callable[[int, int], tuple]) -> None:
        """Give this model the exact polynomials of its transfer functions.

        A system that knows them in closed form (a :class:`~resvib.systems.chain.Chain`)
        registers them here, and :meth:`to_transfer_function` uses them instead of the
        system pencil. Models derived from this one (:meth:`with_damping`, :meth:`modal`)
        do not inherit them.

        Parameters
        ----------
        polynomials : callable
            ``polynomials(input_index, output_index)`` returns (num, den) in descending
            powers of s, den monic, SI (output units per unit of the input).
        """
        self._cache["exact_transfer"] = polynomials

    def to_transfer_function(self, input: str | None = None, output: str | None = None):
        """The model as a python-control ``TransferFunction``.

        Parameters
        ----------
        input, output : str, optional
            Restrict to one input and/or one output (by name). Without them the
            full MIMO transfer matrix is returned.

        Returns
        -------
        control.TransferFunction
            SISO for one input and one output, else the transfer matrix; s in rad/s.
            Calling it, its ``frequency_response`` and Bode plots evaluate the model by
            direct solves (:meth:`frequency_response`), not the polynomials.

        Raises
        ------
        ResvibError
            Where a polynomial would be meaningless: its coefficients are beyond double
            range, or evaluated in double precision they do not reproduce the direct
            solves to :data:`POLYNOMIAL_TOLERANCE` everywhere on :data:`TRANSFER_BAND_HZ`
            (checked on the band's grid and at the model's resonances).

        Warns
        -----
        PolynomialConditionWarning
            When a polynomial's evaluation condition κ (:func:`evaluation_condition`)
            exceeds :data:`CONDITION_WARNING` on the band: python-control objects derived
            from this one (``feedback``, products) evaluate the polynomials themselves.

        Notes
        -----
        The polynomials come from the system that built the model where it knows them
        (:meth:`set_exact_transfer`: a chain's continuants, each coefficient within
        1e-14 relative of exact arithmetic); otherwise from the system pencil
        (:func:`resvib.transfer.model_transfer_function`). Such coefficients are as
        accurate as the eigenvalues, and the reproduction check above is what decides
        whether they are returned: the thesis
        cantilever's 9-DOF beam passes it (its polynomials reproduce the solves to about
        1e-9), models of a hundred DOFs and more are refused (their coefficients span
        hundreds of decades or overflow).
        """
        return model_transfer_function(self, input, output, poles=self._poles,
                                       exact=self._cache.get("exact_transfer"))

    def _poles(self) -> np.ndarray:
        """Eigenvalues of the state matrix, 1/s (cached)."""
        if "poles" not in self._cache:
            self._cache["poles"] = scipy.linalg.eigvals(self.state_matrix())
        return self._cache["poles"]


    # -------------------------------------------------------------- modal
    def modes(self, count: int | None = None) -> ModalResult:
        """Undamped and damped modal analysis (eq. 2.26 and the state eigenvalues).

        Parameters
        ----------
        count : int, optional
            Number of lowest modes wanted (1 ... n). Without it every mode is returned.

        Returns
        -------
        ModalResult
            Frequencies in ascending order. Where the damping is classical
            (C phi_j = c_j M phi_j for every mode, e.g. C = 0 or Rayleigh
            C = a M + b K), zeta_j = phi_j^T C phi_j / (2 omega_j) and
            f_jd = f_j sqrt(1 - zeta_j^2), exact for classical damping; otherwise the
            damping ratios and damped frequencies come from the complex eigenvalues of
            the state matrix, which is exact for non-proportional damping as well.

        Notes
        -----
        Small models (n <= ``LARGE_MODEL_DOF``) without ``count`` use dense
        ``scipy.linalg.eigh``. With ``count``, the lowest modes come from
        ``scipy.sparse.linalg.eigsh`` in shift-invert mode about sigma = 0 (a small
        negative shift when K is singular), which stays accurate for ill-conditioned
        beam models with axial and bending DOFs and costs little at thousands of DOF.
        Large models without ``count`` get the whole spectrum from dense ``eigh``
        with its lowest modes replaced by the shift-invert ones. Non-classical
        damping with ``count`` uses sparse ``eigs`` on the state pencil about 0.
        """
        return model_modes(self, count, self._cache)

    def modal(self, count: int | None = None) -> tuple[LinearModel, np.ndarray]:
        """The model projected on its ``count`` lowest modes, and the mode shapes.

        Parameters
        ----------
        count : int, optional
            Number of modes kept (1 ... n); without it every mode (the full model in
            modal coordinates).

        Returns
        -------
        (LinearModel, ndarray)
            The modal model, with mass-normalised coordinates ``mode1 ...``: M = I,
            K = diag(omega_j^2) (rad^2/s^2), C = diag(c_j) (1/s), inputs Phi^T B0, Phi^T B1,
            Phi^T B2 and outputs Cy Phi under the same names; and Phi, shape (n, count),
            with q = Phi eta. Cached per count.

        Raises
        ------
        ResvibError
            If the damping is not classical (C phi_j != c_j M phi_j): the modes would
            couple through C, and a diagonal modal model would misrepresent it.

        Notes
        -----
        The modes come from :meth:`modes` (shift-invert about 0 for a few modes of a
        large model, dense otherwise), so a truncated model keeps the lowest modes
        accurately even when the model's frequencies span many decades.
        """
        key = ("modal", count)
        if key in self._cache:
            return self._cache[key]
        result = self.modes(count)
        if result.modal_damping is None:
            raise ResvibError(
                f"{self.name}: the damping is not classical (C phi_j is not c_j M phi_j), "
                "so the model has no diagonal modal form; use Rayleigh damping C = a M + b K"
            )
        shapes = result.mode_shapes
        k = shapes.shape[1]
        omega2 = (2.0 * np.pi * result.natural_frequencies_hz) ** 2
        projected = LinearModel(
            np.eye(k), np.diag(result.modal_damping), np.diag(omega2),
            B0=shapes.T @ self.B0, B1=shapes.T @ self.B1, B2=shapes.T @ self.B2,
            input_names=self.input_names, output_matrix=self.output_matrix @ shapes,
            output_names=self.output_names,
            coordinate_names=tuple(f"mode{j + 1}" for j in range(k)),
            name=f"{self.name} ({k} modes)",
            output_units=tuple(self.output_unit(name) for name in self.output_names),
            input_units=self.input_units,
        )
        self._cache[key] = (projected, shapes)
        return projected, shapes

    @property
    def is_modal(self) -> bool:
        """True when M = I and C, K are diagonal (a model in modal coordinates)."""
        if "is_modal" not in self._cache and self.is_sparse:
            self._cache["is_modal"] = False
        if "is_modal" not in self._cache:
            n = self.n_dof
            diagonal = ~np.eye(n, dtype=bool)
            self._cache["is_modal"] = bool(
                np.array_equal(self.M, np.eye(n)) and not np.any(self.C[diagonal])
                and not np.any(self.K[diagonal]))
        return self._cache["is_modal"]

    def rest_output(self, inputs, output: str | None = None) -> float:
        """Static rest value of an output for constant inputs w (K q = B0 w).

        Parameters
        ----------
        inputs : array_like, shape (m,)
            The constant input values (their SI units).
        output : str, optional
            The output (default the last).

        Returns
        -------
        float
            y_rest in the output's units (m or rad).
        """
        row = self.output_row(output)
        load = self.B0 @ np.atleast_1d(np.asarray(inputs, float))
        if self.is_sparse:
            import scipy.sparse.linalg

            q = scipy.sparse.linalg.spsolve(self.K.tocsc(), load)
        else:
            q = np.linalg.solve(self.K, load)
        return float(row @ q)

    def weights(self, sensor: str | Sequence[float] = "average") -> np.ndarray:
        """Weights w of a sensed signal s = w . q on this model's coordinates.

        Parameters
        ----------
        sensor : str or sequence of float
            The name of one of the model's outputs (its output row), or a
            :func:`coordinate_weights` specification (``"average"``, ``"last"``, n
            dimensionless weights).

        Returns
        -------
        ndarray, shape (n,)
            Dimensionless weights, not all zero.
        """
        if isinstance(sensor, str) and sensor in self.output_names:
            return self.output_row(sensor)
        weights = np.array(coordinate_weights(sensor, self.n_dof), dtype=float)
        if not np.any(weights):
            raise ResvibError(f"sensor = {sensor!r}: the weights must not all be zero")
        return weights

    def half_periods(self) -> np.ndarray:
        """t_jh = 1/(2 f_jd) for every mode, ascending in frequency, s (eq. 2.31).

        Returns
        -------
        ndarray
            Half periods of the damped modes, s.
        """
        return self.modes().half_periods_s

    def with_damping(self, C: Sequence | np.ndarray) -> LinearModel:
        """A copy of this model with another damping matrix (e.g. C = 0).

        Parameters
        ----------
        C : array_like, shape (n, n)
            The new damping matrix, SI (N s/m, or N m s/rad for rotations).

        Returns
        -------
        LinearModel
        """
        return LinearModel(
            self.M, C, self.K, self.B0, self.B1, self.B2, self.input_names,
            self.output_matrix, self.output_names, self.coordinate_names, self.name,
            self.output_units, self.input_units,
        )
