"""IPOPT through CasADi that stops when asked: one home for every nonlinear program.

:class:`InterruptibleNLP` builds ``casadi.nlpsol(name, "ipopt", ...)`` with an iteration
callback that ends the solve once :func:`resvib.parallel.stop_requested` is true (a SIGINT
or SIGTERM caught by an :func:`~resvib.parallel.interruptible` block), calls it with the
signal deferred (CasADi would turn a raised KeyboardInterrupt into a warning of its own)
and raises the interruption right after the call, so that a multi-start loop stops within
an IPOPT iteration instead of going on to its next start. CasADi loads on first use.
"""

from __future__ import annotations

from ..parallel import checkpoint, deferred, stop_requested

__all__ = ["InterruptibleNLP"]


def _stop_callback(n_x: int, n_g: int):
    """IPOPT's iteration callback: 1 (end the solve) once a signal came.

    Parameters
    ----------
    n_x, n_g : int
        Sizes of the NLP's variables and constraints.

    Returns
    -------
    casadi.Callback
        Keep a reference while the solver lives (CasADi does not).
    """
    import casadi as ca

    class Stop(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("stop_on_signal", {})

        def get_n_in(self) -> int:
            return ca.nlpsol_n_out()

        def get_n_out(self) -> int:
            return 1

        def get_name_in(self, i: int) -> str:
            return ca.nlpsol_out(i)

        def get_name_out(self, i: int) -> str:
            return "ret"

        def get_sparsity_in(self, i: int):
            name = ca.nlpsol_out(i)
            if name == "f":
                return ca.Sparsity.scalar()
            if name in ("x", "lam_x"):
                return ca.Sparsity.dense(n_x)
            if name in ("g", "lam_g"):
                return ca.Sparsity.dense(n_g)
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            return [1 if stop_requested() else 0]

    return Stop()


class InterruptibleNLP:
    """An IPOPT solver of one nonlinear program that SIGINT and SIGTERM stop.

    Parameters
    ----------
    name : str
        The solver's name (CasADi's).
    problem : dict
        ``{"x": ..., "f": ..., "g": ...}`` of CasADi expressions (``g`` optional).
    options : dict
        CasADi/IPOPT options (the iteration callback is added).

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.MX.sym("x")
    >>> nlp = InterruptibleNLP("square", {"x": x, "f": (x - 2) ** 2},
    ...                        {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    >>> round(float(nlp(x0=0.0)["x"]), 6)
    2.0
    """

    def __init__(self, name: str, problem: dict, options: dict) -> None:
        import casadi as ca

        n_g = int(problem["g"].numel()) if "g" in problem else 0
        self._stop = _stop_callback(int(problem["x"].numel()), n_g)
        self._solver = ca.nlpsol(name, "ipopt", problem,
                                 dict(options) | {"iteration_callback": self._stop})

    def __call__(self, **arguments) -> dict:
        """Solve from ``x0`` within ``lbx``/``ubx``/``lbg``/``ubg`` (CasADi's keywords).

        Returns
        -------
        dict
            CasADi's result (``x``, ``f``, ``g``, multipliers).

        Raises
        ------
        KeyboardInterrupt
            When a signal came during the solve (an interruptible block turns it into
            the command's exit 130 or 143).
        """
        with deferred():
            result = self._solver(**arguments)
        checkpoint()  # stopped by a signal: here, not at the next start
        return result

    def stats(self) -> dict:
        """IPOPT's statistics of the last solve.

        Returns
        -------
        dict
            CasADi's ``stats()``: ``return_status``, ``iter_count`` (dimensionless), ...
        """
        return self._solver.stats()
