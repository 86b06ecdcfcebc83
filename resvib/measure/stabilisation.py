"""The stabilisation diagram and the choice of the physical poles.

A physical mode gives nearly the same pole at every model order; a computational one
wanders. Each pole of an order is compared with the nearest pole (in frequency) of the
order before, as in every modal-test package (LMS PolyMAX, sdypy-ema, pyOMA):

- ``f``: its natural frequency changed by less than ``Criteria.frequency`` (relative);
- ``d``: and its damping ratio by less than ``Criteria.damping`` (relative);
- ``s`` (stable): and its vector too: a MAC of at least ``Criteria.mac`` between the two
  orders' residue vectors where there are several points, or a change of the complex
  residue of less than ``Criteria.residue`` (relative) for a single FRF.

Poles outside the band, unstable (``zeta <= 0``) or damped beyond ``Criteria.max_damping``
are not physical modes and are marked ``x``. The automatic choice (:func:`select_poles`)
groups the stable poles of all orders whose natural frequencies lie within
``Criteria.frequency`` of each other (single linkage, at most one pole per order), and
keeps each group that is stable in at least ``Criteria.stable_orders`` of the orders
(a fraction): its pole is the median of the group's natural frequencies and damping
ratios, and the spread (standard deviation) over the group's orders is its stability
measure. Given frequencies (:func:`poles_near`) replace the automatic choice: the group
nearest to each (within ``Criteria.window``, relative) or, failing one, its nearest
stable pole.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import ResvibError

__all__ = ["Criteria", "Diagram", "PoleChoice", "diagram", "poles_near", "select_poles"]


@dataclass(frozen=True)
class Criteria:
    """The stabilisation and selection criteria (the defaults are those stated).

    Attributes
    ----------
    frequency : float
        Largest relative change of a stable pole's natural frequency between orders
        (0.01), dimensionless.
    damping : float
        Largest relative change of its damping ratio (0.05), dimensionless.
    mac : float
        Smallest MAC between its residue vectors at consecutive orders, several points
        (0.98), dimensionless.
    residue : float
        Largest relative change of its complex residue, one point (0.1), dimensionless.
    stable_orders : float
        Smallest fraction of the orders at which a mode's pole is stable (0.4), dimensionless.
    max_damping : float
        Largest damping ratio of a physical mode (0.2), dimensionless.
    window : float
        Relative window around a given frequency for its pole (0.02), dimensionless.
    """

    frequency: float = 0.01
    damping: float = 0.05
    mac: float = 0.98
    residue: float = 0.1
    stable_orders: float = 0.4
    max_damping: float = 0.2
    window: float = 0.02

    @classmethod
    def parse(cls, text: str | None, base: Criteria | None = None) -> Criteria:
        """Criteria from ``KEY=VALUE,...`` (e.g. ``damping=0.1,stable_orders=0.3``).

        Parameters
        ----------
        text : str or None
            The overrides; None keeps ``base``.
        base : Criteria, optional
            What the overrides change (default the stated defaults).

        Returns
        -------
        Criteria

        Raises
        ------
        ResvibError
            For an unknown key or a value that is not a positive number.
        """
        base = base or cls()
        if not text:
            return base
        known = {f.name for f in fields(cls)}
        changes = {}
        for item in text.split(","):
            key, _, value = item.partition("=")
            key = key.strip()
            if key not in known:
                raise ResvibError(f"--select = {text!r}: unknown criterion {key!r} (known: "
                                  + ", ".join(sorted(known)) + ")")
            try:
                number = float(value)
            except ValueError:
                number = float("nan")
            if not (np.isfinite(number) and number > 0):
                raise ResvibError(f"--select = {text!r}: {key} must be a positive number")
            changes[key] = number
        return replace(base, **changes)

    def to_dict(self) -> dict[str, float]:
        """The criteria as a plain dict (dimensionless fractions).

        Returns
        -------
        dict of str to float
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Diagram:
    """A stabilisation diagram: every pole of every order with its status.

    Attributes
    ----------
    order : ndarray of int, shape (k,)
        The model order of each pole.
    frequency_hz : ndarray, shape (k,)
        Its undamped natural frequency, Hz.
    damping : ndarray, shape (k,)
        Its damping ratio (dimensionless).
    status : ndarray of str, shape (k,)
        ``o`` new, ``f`` frequency stable, ``d`` and damping, ``s`` stable (and vector),
        ``x`` not physical (out of band, unstable or over-damped).
    pole : ndarray of complex, shape (k,)
        The pole, rad/s.
    vector : list of ndarray of complex
        Its residue (or mode-shape) vector, in the units of the FRFs times rad/s.
    """

    order: np.ndarray
    frequency_hz: np.ndarray
    damping: np.ndarray
    status: np.ndarray
    pole: np.ndarray
    vector: list


def _mac(a: np.ndarray, b: np.ndarray) -> float:
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(abs(np.vdot(a, b))**2 / den) if den > 0 else 0.0


def diagram(poles, criteria: Criteria) -> Diagram:
    """The stabilisation diagram of a :class:`~resvib.measure.lscf.PoleSet`.

    Parameters
    ----------
    poles : PoleSet
        The poles of every order.
    criteria : Criteria
        The stabilisation criteria.

    Returns
    -------
    Diagram
    """
    f1, f2 = poles.band
    rows = []
    previous = None
    for order, p, v in zip(poles.orders, poles.poles, poles.vectors, strict=True):
        fn = np.abs(p) / (2 * np.pi)
        zeta = -p.real / np.abs(p)
        physical = (fn >= f1) & (fn <= f2) & (zeta > 0) & (zeta < criteria.max_damping)
        for j in range(p.size):
            status = "x" if not physical[j] else "o"
            if physical[j] and previous is not None and previous[0].size:
                pf, pz, pv = previous
                k = int(np.argmin(np.abs(pf - fn[j])))
                if abs(pf[k] - fn[j]) <= criteria.frequency * fn[j]:
                    status = "f"
                    if abs(pz[k] - zeta[j]) <= criteria.damping * zeta[j]:
                        status = "d"
                        a, b = v[:, j], pv[:, k]
                        if a.size > 1:
                            ok = _mac(a, b) >= criteria.mac
                        else:
                            ok = abs(a[0] - b[0]) <= criteria.residue * abs(a[0])
                        if ok:
                            status = "s"
            rows.append((order, fn[j], zeta[j], status, p[j], v[:, j]))
        keep = physical
        previous = (fn[keep], zeta[keep], v[:, keep])
    if not rows:
        raise ResvibError("the estimator found no poles in the band")
    order, fn, zeta, status, pole, vector = zip(*rows, strict=True)
    return Diagram(np.array(order), np.array(fn), np.array(zeta), np.array(status),
                   np.array(pole), list(vector))


@dataclass(frozen=True)
class PoleChoice:
    """One chosen mode: its pole, the stable poles it stands for and their spread.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency, Hz (median over the group).
    damping : float
        Damping ratio (median over the group), dimensionless.
    frequency_spread_hz : float
        Standard deviation of the group's natural frequencies, Hz.
    damping_spread : float
        Standard deviation of the group's damping ratios, dimensionless.
    stable_orders : int
        How many orders gave a stable pole of this mode.
    members : ndarray of int
        The indices of the group's poles in the diagram.
    """

    frequency_hz: float
    damping: float
    frequency_spread_hz: float
    damping_spread: float
    stable_orders: int
    members: np.ndarray

    @property
    def pole(self) -> complex:
        """The pole, rad/s: ``-zeta w_n + i w_n sqrt(1 - zeta^2)``."""
        w = 2 * np.pi * self.frequency_hz
        return complex(-self.damping * w, w * np.sqrt(1 - self.damping**2))


def _groups(d: Diagram, criteria: Criteria) -> list[np.ndarray]:
    stable = np.nonzero(d.status == "s")[0]
    if stable.size == 0:
        return []
    stable = stable[np.argsort(d.frequency_hz[stable])]
    f = d.frequency_hz[stable]
    cuts = np.nonzero(np.diff(f) > criteria.frequency * f[1:])[0] + 1
    groups = []
    for members in np.split(stable, cuts):
        centre = np.median(d.frequency_hz[members])
        best = {}
        for m in members:   # at most one pole per order: the nearest to the centre
            o = int(d.order[m])
            if o not in best or abs(d.frequency_hz[m] - centre) < \
                    abs(d.frequency_hz[best[o]] - centre):
                best[o] = m
        groups.append(np.array(sorted(best.values())))
    return groups


def _choice(d: Diagram, members: np.ndarray) -> PoleChoice:
    f = d.frequency_hz[members]
    z = d.damping[members]
    return PoleChoice(float(np.median(f)), float(np.median(z)),
                      float(np.std(f)) if f.size > 1 else float("nan"),
                      float(np.std(z)) if z.size > 1 else float("nan"),
                      int(members.size), members)


def select_poles(d: Diagram, criteria: Criteria) -> list[PoleChoice]:
    """The physical modes of a diagram, chosen automatically.

    Parameters
    ----------
    d : Diagram
        The stabilisation diagram.
    criteria : Criteria
        The criteria (``stable_orders`` the fraction of orders a mode must be stable in).

    Returns
    -------
    list of PoleChoice
        By rising frequency.
    """
    orders = np.unique(d.order).size
    need = max(3, int(np.ceil(criteria.stable_orders * orders)))
    return [_choice(d, g) for g in _groups(d, criteria) if g.size >= need]


def poles_near(d: Diagram, frequencies, criteria: Criteria) -> list[PoleChoice]:
    """The modes nearest to given natural frequencies (the user's choice).

    Parameters
    ----------
    d : Diagram
        The stabilisation diagram.
    frequencies : sequence of float
        Approximate natural frequencies, Hz.
    criteria : Criteria
        ``window`` the relative window searched around each.

    Returns
    -------
    list of PoleChoice
        One per frequency, in the order given.

    Raises
    ------
    ResvibError
        If no physical pole lies within the window of a frequency.
    """
    groups = _groups(d, criteria)
    out = []
    for target in frequencies:
        near = [g for g in groups
                if abs(np.median(d.frequency_hz[g]) - target) <= criteria.window * target]
        if near:
            best = max(near, key=lambda g: (g.size, -abs(np.median(d.frequency_hz[g])
                                                          - target)))
            out.append(_choice(d, best))
            continue
        usable = np.nonzero(np.isin(d.status, ("s", "d", "f", "o")))[0]
        gap = np.abs(d.frequency_hz[usable] - target) if usable.size else np.array([])
        if not gap.size or gap.min() > criteria.window * target:
            raise ResvibError(f"--frequencies: no physical pole within "
                              f"{100 * criteria.window:g} % of {target:g} Hz")
        out.append(_choice(d, usable[[int(np.argmin(gap))]]))
    return out
