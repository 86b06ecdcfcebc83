"""The model-file format: every table of a model file, and the one key and type check.

A model file holds exactly one system table, ``[chain]``, ``[beam]``, ``[link]``,
``[frame]`` or ``[modal]`` (or a ``[laminate]`` for ``resvib laminate``). Each table is
checked against its schema (:data:`SCHEMAS`) in one place, :func:`check_table` (its keys by
:func:`resvib.errors.check_keys`, the one key check of resvib): an unknown key, a missing
one or a value of the wrong type (``axial = "false"``, ``masses = ["1", 2]``, ``masses = [true]``)
is an error naming the file, the table, the key and the rule; the builders then check
the physics (positive masses, positions on the beam, ...). Nothing in a file is ever
evaluated. A model argument is either a path or the name of a built-in model
(:data:`resvib.io.documents.BUILTIN_MODELS`).

``[chain]``::

    [chain]
    masses = [1.0, 1.0, 1.0, 1.0]       # kg
    dampers = [1.5, 1.2, 0.8, 0.8]      # N s/m, damper i joins mass i-1 (base) and i
    springs = [600, 400, 200, 200]      # N/m

``[beam]`` (a :class:`~resvib.systems.beam.Beam`)::

    [beam]
    youngs_modulus = 68e9   # Pa
    density = 2800          # kg/m^3
    length = 0.504          # m
    width = 0.0254          # m
    thickness = 0.0008      # m
    elements = 3
    support = "clamped"     # at x = 0: "clamped" (cantilever), "pinned" or "free"
    end_support = "free"    # at x = L (optional, default "free")
    rayleigh = [0.0, 0.0]   # optional: C = a M + b K, a (1/s), b (s)

    [beam.damping]          # optional instead of rayleigh: two target ratios
    ratios = [0.01, 0.02]
    frequencies = [2.5, 44.0]   # Hz

    [[beam.masses]]         # optional, repeatable; a node is placed there
    position = 0.504        # m from x = 0
    mass = 0.01             # kg
    rotary_inertia = 0.0    # kg m^2 (optional)

    [[beam.springs]]        # optional, repeatable: a spring to ground
    position = 0.3          # m
    stiffness = 50.0        # N/m, or N m/rad for kind = "rotational"
    kind = "translational"  # "translational" (y), "rotational" (rz) or "axial" (x)

    [[beam.forces]]         # optional, repeatable: a transverse force input (N)
    name = "F_c"
    position = 0.168        # m

``[link]`` (a :class:`~resvib.systems.link.Link`)::

    [link]
    name = "thesis steel link"
    length = 0.5            # m, joint axis to the free end
    width = 0.02            # m, out of the motion plane
    thickness = 0.0032      # m, in the motion plane (omit with a laminate)
    density = 7800          # kg/m^3 (optional with a laminate: the ply density)
    youngs_modulus = 200e9  # Pa (or a [link.laminate] table instead)
    elements = 100
    joint_stiffness = 16000 # N m/rad (K_m); "inf" or omitted: a clamped root
    rayleigh = [0.0, 3.8e-4]    # C = a M + b K, a (1/s), b (s); or [link.damping]
    axial = true            # optional: keep the axial DOFs (default true)
    gravity = false         # optional: vertical motion plane
    calibrate_frequency = 3.2386  # optional: fit youngs_modulus to this f1 (Hz)

    [link.sensor]           # the accelerometer (optional: the free end, massless)
    position = 0.430        # m from O
    mass = 0.054            # kg

    [[link.payloads]]       # optional, repeatable
    position = 0.485        # m from O
    mass = 0.62             # kg
    rotary_inertia = 0.0    # kg m^2 (optional)

    [link.laminate]         # optional instead of youngs_modulus: see [laminate]
    angles = [45, -45, 45, -45, -45, 45, -45, 45]
    stiffness = "narrow"    # narrow (b/d11) or plate (D11 b)
    [link.laminate.ply]
    E1 = 23.8e9
    ...

``[laminate]`` (a :class:`~resvib.systems.laminate.Laminate`): identical plies at given
angles (degrees, bottom to top) or every ply given::

    [laminate]
    angles = [0, 90, 0, 90, 90, 0, 90, 0]
    stiffness = "narrow"        # optional, used by [link.laminate]: narrow | plate
    [laminate.ply]
    E1 = 23.8e9                 # Pa
    E2 = 22.9e9                 # Pa
    nu12 = 0.16
    G12 = 3.4e9                 # Pa
    thickness = 0.25e-3         # m, per ply
    density = 1780              # kg/m^3 (optional)
    # or [[laminate.plies]] with the same keys plus angle (degrees)

``[frame]`` (a :class:`~resvib.systems.frame3d.Frame3D`: a spatial frame or robot with
revolute motor joints; positions in m at the zero pose, all joint angles 0)::

    [frame]
    name = "two-axis arm"
    nodes = { G = [0, 0, 0], O = [0, 0, 0], A = [0, 0, 0.5], A2 = [0, 0, 0.5],
              B = [0.4, 0, 0.5] }
    [[frame.sections]]
    name = "arm"
    youngs_modulus = 210e9   # Pa
    shear_modulus = 80e9     # Pa
    density = 7850           # kg/m^3
    area = 8e-4              # m^2; or shape + dimensions instead of area ... torsion:
    iy = 2.67e-8             # m^4, about the member's local y axis
    iz = 1.07e-7             # m^4, about the local z axis
    torsion = 7.3e-8         # m^4, torsion constant J
    # polar = 1.3e-7         # m^4, optional: rho Ip of the torsional inertia (iy + iz)
    # shape = "tube", dimensions = [R, r]           outer and inner radius, m
    # shape = "rectangle", dimensions = [b, h]      b along local y, h along local z, m
    # shape = "box", dimensions = [b, h, t]         outer sides and wall, m
    [[frame.members]]
    from = "O"
    to = "A"
    section = "arm"
    elements = 16            # or element_size = 0.02 (m); exactly one of the two
    orientation = [1, 0, 0]  # local y axis (its part normal to the member); z = x cross y
    [[frame.supports]]
    node = "G"               # all six DOF fixed; dofs = ["ux", "uz"] for some
    [[frame.masses]]
    node = "B"
    mass = 2.0               # kg; optional inertia = [Ixx, Iyy, Izz] in kg m^2
    [[frame.joints]]         # joint j is the j-th table (theta_j, the j-th pose angle)
    base = "G"
    moving = "O"
    axis = [0, 0, 1]         # through the node, zero pose
    stiffness = 1e4          # N m/rad (the motor's K_m); "inf" welds
    [frame.sensor]           # the judged output "sensor" (translation of a node)
    node = "B"
    direction = [0, 1, 0]    # zero pose; turns with its member
    turns_with = "B"         # optional: the node whose member the direction is fixed to
    [[frame.outputs]]        # optional further outputs, by name
    name = "tip_z"
    node = "B"
    direction = [0, 0, 1]
    kind = "translation"     # or "rotation" (rad)
    [frame.damping]          # Rayleigh C = eta M + beta K (eq. 4.1)
    mass = 0.0               # eta, 1/s
    stiffness = 0.001        # beta, s
    # or ratios = [z1, z2] and frequencies = [f1, f2] (Hz)

``[modal]`` (a :class:`~resvib.systems.modal.ModalSystem`: a machine given by its modes, as
identified from measurements; the gain convention is in :mod:`resvib.systems.modal`)::

    # identified by resvib identify <files> (method, band, order) on <date>
    [modal]
    name = "machine (identified)"
    input = "axis"             # "axis": the moved axis' position u drives the modes
                               # (through -u''); or "force" (N) at a point
    input_unit = "m"           # "m" | "rad" (axis) or "N" (force)
    outputs = ["accel_x"]      # sensor names
    output_units = ["m/s^2"]   # what each sensor measures: m, m/s, m/s^2 (rad forms too;
                               # mm/s^2, g ...: the gains are then in that unit's
                               # displacement, converted to SI once)
    [[modal.modes]]
    frequency = 12.34          # Hz, undamped natural frequency f_n (> 0)
    damping = 0.021            # damping ratio zeta, 0 <= zeta < 1
    gains = [0.95]             # one per output: the sensor's displacement relative to the
                               # axis per unit of u (m/m, m/rad), or per force m/(N s^2);
                               # omit the key in every mode where the gains are unknown
    frequency_uncertainty = 0.01   # Hz, optional (one standard deviation)
    damping_uncertainty = 0.002    # optional

Every error a file causes names the file's own key (:func:`file_error` translates a
builder's parameter, in one place).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from ..errors import ResvibError, check_keys

__all__ = ["SCHEMAS", "check_table", "check_tables", "file_error", "is_kind"]

#: Value kinds of the schemas.
NUMBER, TEXT, FLAG, NUMBERS, TABLE, TABLES, NUMBER_OR_TEXT = (
    "a number", "a string", "true or false", "a list of numbers", "a table",
    "an array of tables", "a number or a string")
TEXTS = "a string or a list of strings"
STRINGS = "a list of strings"

_PLY = {"E1": NUMBER, "E2": NUMBER, "nu12": NUMBER, "G12": NUMBER, "thickness": NUMBER,
        "angle": NUMBER, "density": NUMBER}
_DAMPING = {"ratios": NUMBERS, "frequencies": NUMBERS}
_MASS = {"position": NUMBER, "mass": NUMBER, "rotary_inertia": NUMBER}

#: Every table of a model file: key -> kind.
SCHEMAS: dict[str, dict[str, str]] = {
    "chain": {"masses": NUMBERS, "dampers": NUMBERS, "springs": NUMBERS, "name": TEXT},
    "beam": {"youngs_modulus": NUMBER, "density": NUMBER, "length": NUMBER, "width": NUMBER,
             "thickness": NUMBER, "elements": NUMBER, "support": TEXT, "end_support": TEXT,
             "rayleigh": NUMBERS, "damping": TABLE, "masses": TABLES, "springs": TABLES,
             "forces": TABLES, "name": TEXT},
    "beam.damping": _DAMPING,
    "beam.masses": _MASS,
    "beam.springs": {"position": NUMBER, "stiffness": NUMBER, "kind": TEXT},
    "beam.forces": {"name": TEXT, "position": NUMBER},
    "link": {"name": TEXT, "length": NUMBER, "width": NUMBER, "thickness": NUMBER,
             "density": NUMBER, "youngs_modulus": NUMBER, "elements": NUMBER,
             "joint_stiffness": NUMBER_OR_TEXT, "payloads": TABLES, "sensor": TABLE,
             "rayleigh": NUMBERS, "damping": TABLE, "axial": FLAG, "gravity": FLAG,
             "laminate": TABLE, "calibrate_frequency": NUMBER},
    "link.damping": _DAMPING,
    "link.payloads": _MASS,
    "link.sensor": {"position": NUMBER, "mass": NUMBER},
    "laminate": {"angles": NUMBERS, "ply": TABLE, "plies": TABLES, "stiffness": TEXT},
    "frame": {"name": TEXT, "nodes": TABLE, "sections": TABLES, "members": TABLES,
              "supports": TABLES, "masses": TABLES, "joints": TABLES, "sensor": TABLE,
              "outputs": TABLES, "damping": TABLE},
    "frame.sections": {"name": TEXT, "youngs_modulus": NUMBER, "shear_modulus": NUMBER,
                       "density": NUMBER, "area": NUMBER, "iy": NUMBER, "iz": NUMBER,
                       "torsion": NUMBER, "polar": NUMBER, "shape": TEXT,
                       "dimensions": NUMBERS},
    "frame.members": {"from": TEXT, "to": TEXT, "section": TEXT, "elements": NUMBER,
                      "element_size": NUMBER, "orientation": NUMBERS},
    "frame.supports": {"node": TEXT, "dofs": TEXTS},
    "frame.masses": {"node": TEXT, "mass": NUMBER, "inertia": NUMBERS},
    "frame.joints": {"base": TEXT, "moving": TEXT, "axis": NUMBERS, "stiffness": NUMBER_OR_TEXT},
    "frame.sensor": {"node": TEXT, "direction": NUMBERS, "turns_with": TEXT},
    "frame.outputs": {"name": TEXT, "node": TEXT, "direction": NUMBERS, "kind": TEXT,
                      "turns_with": TEXT},
    "frame.damping": {"mass": NUMBER, "stiffness": NUMBER, "ratios": NUMBERS,
                      "frequencies": NUMBERS},
    "laminate.ply": _PLY,
    "laminate.plies": _PLY,
    "modal": {"name": TEXT, "input": TEXT, "input_unit": TEXT, "outputs": STRINGS,
              "output_units": STRINGS, "modes": TABLES},
    "modal.modes": {"frequency": NUMBER, "damping": NUMBER, "gains": NUMBERS,
                    "frequency_uncertainty": NUMBER, "damping_uncertainty": NUMBER},
}

_REQUIRED = {
    "chain": ("masses", "dampers", "springs"),
    "beam": ("youngs_modulus", "density", "length", "width", "thickness", "elements"),
    "beam.masses": ("position",),
    "beam.springs": ("position", "stiffness"),
    "beam.forces": ("name", "position"),
    "link": ("length", "width", "elements"),
    "link.payloads": ("position",),
    "laminate.ply": ("E1", "E2", "nu12", "G12", "thickness"),
    "laminate.plies": ("E1", "E2", "nu12", "G12", "thickness"),
    "frame": ("nodes", "sections", "members"),
    "frame.sections": ("name", "youngs_modulus", "shear_modulus", "density"),
    "frame.members": ("from", "to", "section"),
    "frame.supports": ("node",),
    "frame.masses": ("node",),
    "frame.joints": ("base", "moving", "axis"),
    "frame.sensor": ("node", "direction"),
    "frame.outputs": ("name", "node", "direction"),
    "modal": ("input", "input_unit", "outputs", "output_units", "modes"),
    "modal.modes": ("frequency", "damping"),
}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def is_kind(kind: str, value) -> bool:
    """Whether a parsed value is of a schema's kind (:data:`NUMBER`, :data:`TEXT`, ...).

    Parameters
    ----------
    kind : str
        One of the kinds of :data:`SCHEMAS`.
    value : object
        The parsed value.

    Returns
    -------
    bool
    """
    if kind == NUMBER:
        return _is_number(value)
    if kind == TEXT:
        return isinstance(value, str)
    if kind == FLAG:
        return isinstance(value, bool)
    if kind == NUMBERS:
        return isinstance(value, list) and all(_is_number(v) for v in value)
    if kind == TABLE:
        return isinstance(value, dict)
    if kind == TABLES:
        return isinstance(value, list) and all(isinstance(v, dict) for v in value)
    if kind == STRINGS:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)
    if kind == TEXTS:
        return isinstance(value, str) or (isinstance(value, list)
                                          and all(isinstance(v, str) for v in value))
    return _is_number(value) or isinstance(value, str)  # NUMBER_OR_TEXT


#: What a builder calls a value -> the key the model file gives it, per table: every error
#: a file causes names the file's own key (translated here, in one place). A key of
#: another table is written with that table (``[link.sensor] position``).
_FILE_KEYS: dict[str, dict[str, str]] = {
    "frame.members": {"start": "from", "end": "to"},
    "frame.damping": {"a": "mass", "b": "stiffness"},
    "frame.sections": {"width": "dimensions[0]", "height": "dimensions[1]",
                       "wall": "dimensions[2]", "outer_radius": "dimensions[0]",
                       "inner_radius": "dimensions[1]"},
    "link": {"sensor_position": "[link.sensor] position", "sensor_mass": "[link.sensor] mass"},
}
_LEADING = re.compile(r"(?P<name>[A-Za-z_]\w*)(?:\[(?P<index>\d+)\]\.(?P<key>\w+))?"
                      r"(?= = |: | )")


def file_error(source: str, where: str, exc: Exception) -> ResvibError:
    """A builder's error as the file's: ``FILE: [table] key = value: rule``.

    The leading parameter of the message becomes the file's key (:data:`_FILE_KEYS`), and
    an entry of a list of tables (``masses[0].position``) its table
    (``[beam.masses #1] position``).

    Parameters
    ----------
    source : str
        The file.
    where : str
        The table the builder was given (``frame.members #2``).
    exc : Exception
        The builder's error.

    Returns
    -------
    ResvibError
        The same rule, naming the file, the table and the file's key.
    """
    text = str(exc)
    if text.startswith((source, "RESVIB_")):  # the file's already, or the environment's
        return ResvibError(text)
    table = where.split(" #", 1)[0]
    match = _LEADING.match(text)
    if match is not None and match["key"] is not None:
        return ResvibError(f"{source}: [{table}.{match['name']} #{int(match['index']) + 1}] "
                           f"{match['key']}{text[match.end():]}")
    key = None if match is None else _FILE_KEYS.get(table, {}).get(match["name"])
    if key is None:
        return ResvibError(f"{source}: [{where}] {text}")
    if key.startswith("["):
        return ResvibError(f"{source}: {key}{text[match.end():]}")
    return ResvibError(f"{source}: [{where}] {key}{text[match.end():]}")


def check_table(table, schema: str, source: str, where: str | None = None) -> dict[str, Any]:
    """Check one table of a model file against :data:`SCHEMAS` ``[schema]``.

    Parameters
    ----------
    table : object
        The parsed value (must be a table).
    schema : str
        The schema's name, e.g. ``"beam.masses"``.
    source : str
        The file, for the message.
    where : str, optional
        The table as the message names it (default ``schema``; e.g. ``beam.masses #2``).

    Returns
    -------
    dict
        The table.

    Raises
    ------
    ResvibError
        ``{source}: ...`` naming the table and the key, for a value that is not a table,
        an unknown key, a missing key or a value of the wrong type.
    """
    where = schema if where is None else where
    kinds = SCHEMAS[schema]
    try:
        check_keys(table, kinds, _REQUIRED.get(schema, ()), f"[{where}]")
    except ResvibError as exc:
        raise ResvibError(f"{source}: {exc}") from None
    for key, value in table.items():
        if not is_kind(kinds[key], value):
            raise ResvibError(f"{source}: [{where}] {key} = {value!r}: must be {kinds[key]}")
    return table


def check_tables(table: Mapping, key: str, schema: str, source: str) -> list[dict]:
    """The array of tables ``table[key]`` (none if absent), each checked by
    :func:`check_table` and named by its position (``[beam.masses #2]``).

    Parameters
    ----------
    table : mapping
        The table that holds the array.
    key : str
        The array's key (``masses``).
    schema : str
        The schema of its entries (``beam.masses``).
    source : str
        The file, for the message.

    Returns
    -------
    list of dict
    """
    return [check_table(item, schema, source, f"{schema} #{i + 1}")
            for i, item in enumerate(table.get(key, []))]
