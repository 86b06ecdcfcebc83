"""Reserved: the reduced pose-updated solver, a time-varying system on a few modes.

Issue 18 reserves this room in the solver layer; it holds nothing yet. The pose-updated
move today steps every coordinate of the frame
(:func:`resvib.solvers.varying.newmark_varying` on the
:class:`~resvib.solvers.varying.ScheduledSystem` that
:meth:`resvib.systems.frame3d_path.FramePath.along` builds). The solver of this room will
take the same callables, M(t), C(t), K(t) and f(t) of a schedule's state, with a basis
that follows the pose (the frozen modes at poses along the path), project them onto it
and step the few modal coordinates. The frame's path (T(theta), its derivatives, the
frame-specific terms) stays in :mod:`resvib.systems`, above this layer, so that imports
still only go down.
"""

__all__: list[str] = []
