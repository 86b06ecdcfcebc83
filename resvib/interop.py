"""Results as other libraries read them: a pandas DataFrame, python-control's response.

A result that is a table or a time history has ``to_pandas()``: its CSV as a DataFrame,
the same columns in the same order, each named with its unit (``t_s``, ``x4_m``,
``rms_displacement_m``), one row a sample or a case (:func:`data_frame`). A time
response has ``to_control()``: python-control's ``TimeResponseData`` of the same samples,
outputs and inputs labelled by name (:func:`time_response`), for its plots and
``to_pandas``. pandas is optional (``pip install pandas``) and python-control takes a
second to import, so each is imported only when asked for, here, in one place.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from .errors import ResvibError

__all__ = ["data_frame", "history_response", "time_response"]


def data_frame(header: Sequence[str], rows):
    """A table as a pandas DataFrame: one column a header entry, one row a row.

    Parameters
    ----------
    header : sequence of str
        The column names, each with its unit (the CSV header).
    rows : sequence of sequence, or 2-D ndarray
        The values, in the units the header names.

    Returns
    -------
    pandas.DataFrame
        In the units of the header.

    Raises
    ------
    ResvibError
        If pandas is not installed.
    """
    try:
        import pandas
    except ImportError:
        raise ResvibError("to_pandas: needs pandas, which is not installed (pip install "
                          "pandas); the same table is in to_dict() and the CSV") from None
    return pandas.DataFrame(rows, columns=list(header))


def time_response(time, outputs: Mapping[str, object],
                  inputs: Mapping[str, object] | None = None, *, title: str | None = None,
                  sysname: str | None = None):
    """A time response as python-control's ``TimeResponseData``.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s.
    outputs : mapping of str to array_like
        Each output's samples, shape (N,), in its unit.
    inputs : mapping of str to array_like, optional
        Each input's samples, shape (N,), in its unit.
    title : str, optional
        The response's title (python-control's plots show it).
    sysname : str, optional
        The system's name.

    Returns
    -------
    control.TimeResponseData
        Outputs (and inputs) as rows, labelled by name; times in s.
    """
    import control
    import numpy as np

    out = np.array([np.asarray(v, dtype=float) for v in outputs.values()])
    signals = None if not inputs else np.array([np.asarray(v, dtype=float)
                                                for v in inputs.values()])
    return control.TimeResponseData(
        np.asarray(time, dtype=float), out, inputs=signals,
        issiso=len(out) == 1 and (signals is None or len(signals) == 1),
        output_labels=list(outputs),
        input_labels=list(inputs) if inputs else None, title=title, sysname=sysname,
        plot_inputs=signals is not None)


def history_response(header: Sequence[str], rows, *, title: str | None = None):
    """A time history given as its CSV, (header, rows), as python-control's response.

    Parameters
    ----------
    header : sequence of str
        ``t_s``, then each signal's column name (with its unit).
    rows : sequence of sequence, or 2-D ndarray
        One row per sample: the time in s, then the signals in their units.
    title : str, optional
        The response's title.

    Returns
    -------
    control.TimeResponseData
        Times in s; every other column an output, labelled by its column name.
    """
    import numpy as np

    values = np.asarray(rows, dtype=float).reshape(-1, len(header))
    return time_response(values[:, 0], {name: values[:, j]
                                        for j, name in enumerate(header[1:], start=1)},
                         title=title)
