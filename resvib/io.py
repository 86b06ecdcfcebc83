"""TOML model files: every table of a model file, with one key and type check.

A model file holds exactly one system table, ``[chain]``, ``[beam]``, ``[link]`` or
``[frame]`` (or a ``[laminate]`` for ``resvib laminate``). Each table is checked against its schema
(:data:`SCHEMAS`) in one place, :func:`check_table`: an unknown key, a missing one or a
value of the wrong type (``axial = "false"``, ``masses = ["1", 2]``, ``masses = [true]``)
is an error naming the file, the table, the key and the rule; the builders then check
the physics (positive masses, positions on the beam, ...). Nothing in a file is ever
evaluated. A model argument is either a path or the name of a built-in model
(:data:`BUILTIN_MODELS`).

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

This room imports the systems and the calibration; nothing below imports it.

This module is long because its public functions and classes document every
parameter, return and unit (numpydoc), which the house rules in
``tests/test_docstrings.py`` require.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from .calibrate import calibrate_parameter
from .errors import ResvibError
from .files import Outputs
from .systems.beam import Beam
from .systems.chain import Chain
from .systems.frame import rayleigh_coefficients
from .systems.frame3d import Frame3D, Section3D
from .systems.laminate import STIFFNESS_MODELS, Laminate, Ply
from .systems.link import BUILTIN_LINKS, Link

__all__ = ["BUILTIN_MODELS", "SCHEMAS", "builtin_models", "check_table", "csv_text",
           "frame_from_table",
           "laminate_from_document",
           "laminate_from_table", "link_from_table", "load_system", "parse_document",
           "parse_system", "resolve_model", "write_csv", "write_text"]

#: built-in model name -> file in resvib/models/
BUILTIN_MODELS = {
    "thesis-chain": "thesis_chain.toml",
    "thesis-cantilever": "thesis_cantilever.toml",
    "thesis-robot": "thesis_robot.toml",
    **BUILTIN_LINKS,
}

#: Value kinds of the schemas.
NUMBER, TEXT, FLAG, NUMBERS, TABLE, TABLES, NUMBER_OR_TEXT = (
    "a number", "a string", "true or false", "a list of numbers", "a table",
    "an array of tables", "a number or a string")
TEXTS = "a string or a list of strings"
_MAX_TEXT = 10_000_000  # characters of a model file (a 1e5-node frame is ~5e6)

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
}

_REQUIRED = {
    "chain": ("masses", "dampers", "springs"),
    "beam": ("youngs_modulus", "density", "length", "width", "thickness", "elements"),
    "beam.forces": ("name", "position"),
    "link": ("length", "width", "elements"),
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
}
_SYSTEM_TABLES = ("chain", "beam", "link", "frame")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _kind_ok(kind: str, value) -> bool:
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


def _file_error(source: str, where: str, exc: Exception) -> ResvibError:
    """A builder's error as the file's: ``FILE: [table] key = value: rule``.

    The leading parameter of the message becomes the file's key (:data:`_FILE_KEYS`), and
    an entry of a list of tables (``masses[0].position``) its table
    (``[beam.masses #1] position``).
    """
    text = str(exc)
    if text.startswith(source):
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
    if not isinstance(table, dict):
        raise ResvibError(f"{source}: [{where}] must be a table, got {table!r}")
    for key in table:
        if key not in kinds:
            raise ResvibError(f"{source}: unknown key {key!r} in [{where}] "
                              f"(allowed: {', '.join(sorted(kinds))})")
    for key in _REQUIRED.get(schema, ()):
        if key not in table:
            raise ResvibError(f"{source}: [{where}] is missing the key {key!r}")
    for key, value in table.items():
        if not _kind_ok(kinds[key], value):
            raise ResvibError(f"{source}: [{where}] {key} = {value!r}: must be {kinds[key]}")
    return table


def _tables(table: Mapping, key: str, schema: str, source: str) -> list[dict]:
    return [check_table(item, schema, source, f"{schema} #{i + 1}")
            for i, item in enumerate(table.get(key, []))]


def builtin_models() -> list[dict[str, str]]:
    """The built-in models: name, system kind, file and the first line of its comment.

    Returns
    -------
    list of dict
        ``name``, ``kind`` (chain, beam, link, frame), ``file`` and ``description``.
    """
    out = []
    for name, file in BUILTIN_MODELS.items():
        text = (resources.files("resvib") / "models" / file).read_text(encoding="utf-8")
        comment = next((line.lstrip("# ").strip() for line in text.splitlines()
                        if line.startswith("#") and line.lstrip("# ").strip()), "")
        kind = next(iter(tomllib.loads(text)))
        out.append({"name": name, "kind": kind, "file": f"resvib/models/{file}",
                    "description": comment})
    return out


def resolve_model(model: str | Path) -> tuple[str, str]:
    """Return (label, TOML text) for a path or a built-in model name.

    Parameters
    ----------
    model : str or Path
        A file, or a name of :data:`BUILTIN_MODELS`.

    Returns
    -------
    label : str
        The built-in name, or the path.
    text : str
        The file's TOML text.

    Raises
    ------
    ResvibError
        If it is neither a file nor a built-in name, or cannot be read.
    """
    text_name = str(model)
    if text_name in BUILTIN_MODELS:
        file = resources.files("resvib") / "models" / BUILTIN_MODELS[text_name]
        return text_name, file.read_text(encoding="utf-8")
    path = Path(model)
    if not path.is_file():
        raise ResvibError(
            f"MODEL = {text_name!r}: no such file, and not a built-in model "
            f"({', '.join(sorted(BUILTIN_MODELS))})"
        )
    try:
        return str(path), path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ResvibError(f"MODEL = {text_name!r}: cannot be read ({exc})") from None


def parse_document(text: str, source: str = "<string>") -> dict[str, Any]:
    """The TOML document ``text`` as a dict (``source`` names it in errors).

    Parameters
    ----------
    text : str
        TOML text.
    source : str
        Names the document in errors.

    Returns
    -------
    dict

    Raises
    ------
    ResvibError
        For malformed TOML.
    """
    if len(text) > _MAX_TEXT:
        raise ResvibError(f"{source}: {len(text)} characters; a model file holds at most "
                          f"{_MAX_TEXT}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ResvibError(f"{source}: malformed TOML ({exc})") from None
    except RecursionError:
        raise ResvibError(f"{source}: nested too deeply (arrays or tables inside each other "
                          "hundreds of levels deep)") from None


def parse_system(text: str, source: str = "<string>") -> Chain | Beam | Link | Frame3D:
    """Build the system described by TOML ``text`` (``source`` names it in errors).

    Parameters
    ----------
    text : str
        TOML text with exactly one ``[chain]``, ``[beam]``, ``[link]`` or ``[frame]`` table
        (SI units).
    source : str
        Names the document in errors; its stem is a chain's default name.

    Returns
    -------
    Chain, Beam, Link or Frame3D

    Raises
    ------
    ResvibError
        For an unknown, missing or invalid table.
    """
    data = parse_document(text, source)
    for key in data:
        if key not in _SYSTEM_TABLES:
            raise ResvibError(f"{source}: unknown table or key {key!r} (allowed: [chain], "
                              "[beam], [link], [frame])")
    if len(data) != 1:
        raise ResvibError(f"{source}: must hold exactly one system table: [chain], [beam], "
                          "[link] or [frame]")
    kind, table = next(iter(data.items()))
    if kind == "beam":
        return _beam(table, source)
    if kind == "link":
        return link_from_table(table, source)
    if kind == "frame":
        return frame_from_table(table, source)
    check_table(table, "chain", source)
    try:
        return Chain(table["masses"], table["dampers"], table["springs"],
                     name=str(table.get("name", Path(source).stem)))
    except ResvibError as exc:
        raise _file_error(source, "chain", exc) from None


def _rayleigh(table: Mapping, where: str, source: str) -> tuple[float, float]:
    """C = a M + b K from ``rayleigh = [a, b]`` or a ``[...damping]`` table."""
    rayleigh = table.get("rayleigh", [0.0, 0.0])
    if "damping" in table:
        if "rayleigh" in table:
            raise ResvibError(f"give either rayleigh or [{where}.damping], not both")
        damping = check_table(table["damping"], f"{where}.damping", source)
        rayleigh = rayleigh_coefficients(damping.get("ratios", ()),
                                         damping.get("frequencies", ()))
    return tuple(rayleigh)


def _beam(table, source: str) -> Beam:
    check_table(table, "beam", source)
    masses = _tables(table, "masses", "beam.masses", source)
    springs = _tables(table, "springs", "beam.springs", source)
    forces = _tables(table, "forces", "beam.forces", source)
    try:
        return Beam(
            youngs_modulus=table["youngs_modulus"], density=table["density"],
            length=table["length"], width=table["width"], thickness=table["thickness"],
            elements=table["elements"], support=table.get("support", "clamped"),
            end_support=table.get("end_support", "free"),
            masses=tuple(masses), springs=tuple(springs),
            forces=tuple((f["name"], f["position"]) for f in forces),
            rayleigh=_rayleigh(table, "beam", source),
            name=str(table.get("name", Path(source).stem)),
        )
    except ResvibError as exc:
        raise _file_error(source, "beam", exc) from None


def _ply(table, schema: str, where: str, source: str, angle: float | None = None) -> Ply:
    values = dict(check_table(table, schema, source, where))
    if angle is not None:
        if "angle" in values:
            raise ResvibError(f"{source}: [{where}] give the angles either in 'angles' or "
                              "per ply, not both")
        values["angle"] = angle
    try:
        return Ply(**values)
    except ResvibError as exc:
        raise _file_error(source, where, exc) from None


def laminate_from_table(table: Mapping, source: str = "<string>") -> Laminate:
    """Build a :class:`~resvib.systems.laminate.Laminate` from a ``[laminate]`` table.

    Parameters
    ----------
    table : mapping
        The parsed table (see the module notes for its keys).
    source : str
        File name for error messages.

    Returns
    -------
    Laminate
    """
    check_table(table, "laminate", source)
    if ("ply" in table) == ("plies" in table):
        raise ResvibError(f"{source}: [laminate] needs either [laminate.ply] with 'angles' "
                          "or [[laminate.plies]]")
    if "stiffness" in table and table["stiffness"] not in STIFFNESS_MODELS:
        raise ResvibError(f"{source}: [laminate] stiffness = {table['stiffness']!r}: must be "
                          f"one of {', '.join(STIFFNESS_MODELS)}")
    if "ply" in table:
        angles = table.get("angles")
        if not angles:
            raise ResvibError(f"{source}: [laminate] 'angles' must be a non-empty list of "
                              "degrees")
        plies = tuple(_ply(table["ply"], "laminate.ply", "laminate.ply", source, float(a))
                      for a in angles)
    else:
        if "angles" in table:
            raise ResvibError(f"{source}: [laminate] 'angles' goes with [laminate.ply], "
                              "not with [[laminate.plies]]")
        items = table["plies"]
        if not items:
            raise ResvibError(f"{source}: 'laminate.plies' must be an array of tables")
        plies = tuple(_ply(p, "laminate.plies", f"laminate.plies #{i + 1}", source)
                      for i, p in enumerate(items))
    return Laminate(plies)


def laminate_from_document(data: Mapping, source: str = "<string>") -> Laminate:
    """The laminate of a parsed TOML document: a top-level ``[laminate]`` or ``[link.laminate]``.

    For ``resvib laminate FILE``: a plies file, or a link model file cut from a laminate.

    Parameters
    ----------
    data : mapping
        The parsed document (:func:`parse_document`).
    source : str
        Names the document in errors.

    Returns
    -------
    Laminate

    Raises
    ------
    ResvibError
        If the document has neither table, or the table is invalid.
    """
    if "laminate" in data:
        return laminate_from_table(data["laminate"], source)
    link = data.get("link")
    if isinstance(link, Mapping) and "laminate" in link:
        return laminate_from_table(link["laminate"], f"{source}: [link.laminate]")
    raise ResvibError(f"{source}: has no [laminate] table (nor [link.laminate])")


def link_from_table(table: Mapping, source: str = "<string>") -> Link:
    """Build a :class:`~resvib.systems.link.Link` from a ``[link]`` table.

    Parameters
    ----------
    table : mapping
        The parsed ``[link]`` table (see the module notes for its keys).
    source : str
        File name for error messages.

    Returns
    -------
    Link
        With ``calibrate_frequency``, its modulus calibrated to that f1.
    """
    check_table(table, "link", source)
    has_laminate = "laminate" in table
    if has_laminate == ("youngs_modulus" in table):
        raise ResvibError(f"{source}: [link] needs exactly one of youngs_modulus and "
                          "[link.laminate]")
    payloads = _tables(table, "payloads", "link.payloads", source)
    sensor = check_table(table.get("sensor", {}), "link.sensor", source)
    try:
        stiffness = table.get("joint_stiffness", math.inf)
        if isinstance(stiffness, str):
            stiffness = _stiffness(stiffness, "joint_stiffness")
        options = dict(
            elements=table["elements"], joint_stiffness=stiffness,
            payloads=tuple(payloads), sensor_position=sensor.get("position"),
            sensor_mass=sensor.get("mass", 0.0), rayleigh=_rayleigh(table, "link", source),
            axial=table.get("axial", True), gravity=table.get("gravity", False),
            name=str(table.get("name", Path(source).stem)),
        )
        if has_laminate:
            laminate = laminate_from_table(table["laminate"], f"{source}: [link.laminate]")
            if "thickness" in table and not math.isclose(table["thickness"],
                                                         laminate.thickness, rel_tol=1e-9):
                raise ResvibError(f"thickness = {table['thickness']!r} m differs from the "
                                  f"laminate's {laminate.thickness!r} m")
            link = Link.from_laminate(laminate, table["width"], table["length"],
                                      table["laminate"].get("stiffness", "narrow"),
                                      table.get("density"), **options)
        else:
            for key in ("thickness", "density"):
                if key not in table:
                    raise ResvibError(f"is missing the key {key!r}")
            link = Link(table["length"], table["width"], table["thickness"], table["density"],
                        table["youngs_modulus"], **options)
        if "calibrate_frequency" in table:
            link, _ = calibrate_parameter(link, "youngs_modulus", table["calibrate_frequency"])
        return link
    except ResvibError as exc:
        raise _file_error(source, "link", exc) from None


_SHAPES = {"tube": ("outer and inner radius", 2), "rectangle": ("width and height", 2),
           "box": ("width, height and wall", 3)}
_SECTION_VALUES = ("area", "iy", "iz", "torsion")


def _section(table: Mapping, where: str, source: str) -> Section3D:
    material = (table["name"], table["youngs_modulus"], table["shear_modulus"],
                table["density"])
    if "shape" in table:
        shape = table["shape"]
        given = [key for key in (*_SECTION_VALUES, "polar") if key in table]
        if shape not in _SHAPES:
            raise ResvibError(f"[{where}] shape = {shape!r}: must be one of "
                              f"{', '.join(_SHAPES)}")
        if given or "dimensions" not in table:
            raise ResvibError(f"[{where}] shape = {shape!r}: give dimensions (m) and none of "
                              f"{', '.join(given) or 'area, iy, iz, torsion'}")
        what, count = _SHAPES[shape]
        dims = table["dimensions"]
        if len(dims) != count:
            raise ResvibError(f"[{where}] dimensions = {dims!r}: a {shape} needs {count} "
                              f"numbers ({what}, m)")
        return getattr(Section3D, shape)(*material, *dims)
    missing = [key for key in _SECTION_VALUES if key not in table]
    if missing or "dimensions" in table:
        raise ResvibError(f"[{where}] needs area, iy, iz and torsion (missing: "
                          f"{', '.join(missing) or 'none'}), or shape and dimensions")
    return Section3D(*material, *(table[key] for key in _SECTION_VALUES),
                     table.get("polar"))


def frame_from_table(table: Mapping, source: str = "<string>",
                     element_size: float | None = None) -> Frame3D:
    """Build a :class:`~resvib.systems.frame3d.Frame3D` from a ``[frame]`` table.

    Parameters
    ----------
    table : mapping
        The parsed ``[frame]`` table (see the module notes for its keys; SI units).
    source : str
        File name for error messages.
    element_size : float, optional
        Mesh every member with elements of at most this length (m) instead of the file's
        ``elements``/``element_size`` (a mesh study).

    Returns
    -------
    Frame3D
        Its sensor, if any, is the output ``sensor``.
    """
    check_table(table, "frame", source)
    where = "frame"
    try:
        frame = Frame3D(str(table.get("name", Path(source).stem)))
        for name, xyz in table["nodes"].items():
            where = f"frame.nodes.{name}"
            if not _kind_ok(NUMBERS, xyz):
                raise ResvibError(f"= {xyz!r}: must be [x, y, z] in m")
            frame.add_node(name, xyz)
        sections = {}
        for i, item in enumerate(_tables(table, "sections", "frame.sections", source)):
            where = f"frame.sections #{i + 1}"
            if item["name"] in sections:
                raise ResvibError(f"name = {item['name']!r}: used by two sections")
            sections[item["name"]] = _section(item, where, source)
        for i, item in enumerate(_tables(table, "members", "frame.members", source)):
            where = f"frame.members #{i + 1}"
            if item["section"] not in sections:
                raise ResvibError(f"section = {item['section']!r}: no such section (the file "
                                  f"has {', '.join(sections) or 'none'})")
            mesh = {"element_size": element_size} if element_size is not None else {
                key: item[key] for key in ("elements", "element_size") if key in item}
            if "elements" in mesh and mesh["elements"] != int(mesh["elements"]):
                raise ResvibError(f"elements = {mesh['elements']!r}: must be a whole number")
            frame.add_member(item["from"], item["to"], sections[item["section"]],
                             **{k: int(v) if k == "elements" else v for k, v in mesh.items()},
                             orientation=item.get("orientation"))
        for i, item in enumerate(_tables(table, "supports", "frame.supports", source)):
            where = f"frame.supports #{i + 1}"
            frame.add_support(item["node"], item.get("dofs", "all"))
        for i, item in enumerate(_tables(table, "masses", "frame.masses", source)):
            where = f"frame.masses #{i + 1}"
            frame.add_mass(item["node"], item.get("mass", 0.0), item.get("inertia", (0, 0, 0)))
        for i, item in enumerate(_tables(table, "joints", "frame.joints", source)):
            where = f"frame.joints #{i + 1}"
            frame.add_joint(item["base"], item["moving"], item["axis"],
                            _stiffness(item.get("stiffness", math.inf)))
        if "sensor" in table:
            where = "frame.sensor"
            sensor = check_table(table["sensor"], "frame.sensor", source)
            frame.add_output("sensor", sensor["node"], sensor["direction"],
                             turns_with=sensor.get("turns_with"))
        for i, item in enumerate(_tables(table, "outputs", "frame.outputs", source)):
            where = f"frame.outputs #{i + 1}"
            if item["name"] == "sensor" and "sensor" in table:
                raise ResvibError("name = 'sensor': is the [frame.sensor] output")
            frame.add_output(item["name"], item["node"], item["direction"],
                             item.get("kind", "translation"), item.get("turns_with"))
        if "damping" in table:
            where = "frame.damping"
            damping = check_table(table["damping"], "frame.damping", source)
            rayleigh = ("mass" in damping or "stiffness" in damping,
                        "ratios" in damping or "frequencies" in damping)
            if all(rayleigh):
                raise ResvibError("give mass/stiffness (eta, beta) or ratios/frequencies, "
                                  "not both")
            if rayleigh[1]:
                frame.set_damping_ratios(damping.get("ratios", ()),
                                         damping.get("frequencies", ()))
            else:
                frame.set_rayleigh(damping.get("mass", 0.0), damping.get("stiffness", 0.0))
        frame.joint_order()  # the mechanism's topology is checked here, not at first use
        return frame
    except ResvibError as exc:
        raise _file_error(source, where, exc) from None


def _stiffness(value, key: str = "stiffness") -> float:
    """A joint stiffness: a number (N m/rad) or "inf" (welded)."""
    if isinstance(value, str):
        if value.strip().lower() not in ("inf", "infinity", "rigid"):
            raise ResvibError(f"{key} = {value!r}: must be a number (N m/rad) or 'inf'")
        return math.inf
    return value


def load_system(model: str | Path) -> Chain | Beam | Link | Frame3D:
    """Load a model file or built-in model name and build its system.

    Parameters
    ----------
    model : str or Path
        A TOML model file, or a name of :data:`BUILTIN_MODELS`.

    Returns
    -------
    Chain, Beam, Link or Frame3D
    """
    label, text = resolve_model(model)
    return parse_system(text, label)


# ====================================================================== output files
def csv_text(header, rows) -> str:
    """CSV text of a table: a header row, then the rows (None becomes an empty cell).

    Floats are written with ``repr`` precision (round-trip exact).

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : iterable of sequences
        The rows, values as they are (numbers in the units the table's columns name).

    Returns
    -------
    str
    """
    import csv
    import io as _io

    buffer = _io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(["" if value is None else value for value in row])
    return buffer.getvalue()


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:class:`resvib.files.Outputs`): a temporary
    file beside it, renamed when complete, so a failure never leaves a truncated file or
    loses the previous one.

    Parameters
    ----------
    path : str or Path
    text : str

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ResvibError
        If the file cannot be written (naming the path and the reason).
    """
    with Outputs() as out:
        out.write_text(path, text)
    return Path(path)


def write_csv(path: str | Path, header, rows) -> Path:
    """Write a table as CSV (:func:`csv_text`) to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
    header, rows
        See :func:`csv_text`.

    Returns
    -------
    Path
        The file written.
    """
    return write_text(path, csv_text(header, rows))
