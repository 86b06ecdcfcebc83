"""Machines as they are measured: recordings and FRFs in, modes and residuals out.

One layer above the builders (:mod:`resvib.systems`) and below calibration and design:
the units of measured channels (:mod:`~resvib.measure.units`), readers of time histories
(:mod:`~resvib.measure.readers`: CSV, Klipper, UFF 58/58b, arrays) and of FRFs
(:mod:`~resvib.measure.frf`), modal identification (:mod:`~resvib.measure.lscf`,
:mod:`~resvib.measure.stabilisation`, :mod:`~resvib.measure.lsfd` for FRFs;
:mod:`~resvib.measure.decay` for free decays and output-only records;
:mod:`~resvib.measure.identify`, the result), gains from a recording of a known move
(:mod:`~resvib.measure.gains`) and the residual vibration of a recording
(:mod:`~resvib.measure.residual`). A modal model identified here is a ``[modal]`` model
file, built by :mod:`resvib.systems.modal`.
"""

__all__: list[str] = []
