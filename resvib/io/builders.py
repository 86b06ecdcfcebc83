"""The builders of model files: each system table (checked by :mod:`resvib.io.schema`) as
the system it describes.

:func:`system_from_table` builds any of them; the builders then check the physics
(positive masses, positions on the beam, ...) and their errors name the file's keys
(:func:`~resvib.io.schema.file_error`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from ..calibrate import calibrate_parameter
from ..errors import ResvibError
from ..measure.units import derivative_order, si_unit
from ..systems.beam import Beam, BeamMass, BeamSpring
from ..systems.chain import Chain
from ..systems.frame import rayleigh_coefficients
from ..systems.frame3d import Frame3D, Section3D
from ..systems.laminate import STIFFNESS_MODELS, Laminate, Ply
from ..systems.link import Link, Payload
from ..systems.modal import ModalMode, ModalSystem
from .schema import NUMBERS, check_table, check_tables, file_error, is_kind

__all__ = ["SYSTEM_TABLES", "beam_from_table", "chain_from_table", "frame_from_table",
           "laminate_from_document", "laminate_from_table", "link_from_table",
           "modal_from_table", "system_from_table"]

#: The system tables a model file may hold, each with its builder's name.
SYSTEM_TABLES = ("chain", "beam", "link", "frame", "modal")


def system_from_table(kind: str, table: Mapping, source: str = "<string>"
                      ) -> Chain | Beam | Link | Frame3D | ModalSystem:
    """Build the system of one system table (one of :data:`SYSTEM_TABLES`).

    Parameters
    ----------
    kind : str
        The table's name: ``chain``, ``beam``, ``link``, ``frame`` or ``modal``.
    table : mapping
        The parsed table (SI units).
    source : str
        File name for error messages.

    Returns
    -------
    Chain, Beam, Link, Frame3D or ModalSystem
    """
    builders = {"chain": chain_from_table, "beam": beam_from_table, "link": link_from_table,
                "frame": frame_from_table, "modal": modal_from_table}
    return builders[kind](table, source)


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


def chain_from_table(table: Mapping, source: str = "<string>") -> Chain:
    """Build a :class:`~resvib.systems.chain.Chain` from a ``[chain]`` table.

    Parameters
    ----------
    table : mapping
        The parsed table (see :mod:`resvib.io.schema` for its keys).
    source : str
        File name for error messages; its stem is the default name.

    Returns
    -------
    Chain
    """
    check_table(table, "chain", source)
    try:
        return Chain(table["masses"], table["dampers"], table["springs"],
                     name=str(table.get("name", Path(source).stem)))
    except ResvibError as exc:
        raise file_error(source, "chain", exc) from None


def beam_from_table(table: Mapping, source: str = "<string>") -> Beam:
    """Build a :class:`~resvib.systems.beam.Beam` from a ``[beam]`` table.

    Its ``[[beam.masses]]`` and ``[[beam.springs]]`` become the beam's records here, their
    keys checked once (:func:`~resvib.io.schema.check_table`).

    Parameters
    ----------
    table : mapping
        The parsed table (see :mod:`resvib.io.schema` for its keys).
    source : str
        File name for error messages; its stem is the default name.

    Returns
    -------
    Beam
    """
    check_table(table, "beam", source)
    masses = [BeamMass(**m) for m in check_tables(table, "masses", "beam.masses", source)]
    springs = [BeamSpring(**s)
               for s in check_tables(table, "springs", "beam.springs", source)]
    forces = check_tables(table, "forces", "beam.forces", source)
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
        raise file_error(source, "beam", exc) from None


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
        raise file_error(source, where, exc) from None


def laminate_from_table(table: Mapping, source: str = "<string>") -> Laminate:
    """Build a :class:`~resvib.systems.laminate.Laminate` from a ``[laminate]`` table.

    Parameters
    ----------
    table : mapping
        The parsed table (see :mod:`resvib.io.schema` for its keys).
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
        The parsed ``[link]`` table (see :mod:`resvib.io.schema` for its keys).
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
    payloads = [Payload(**p) for p in check_tables(table, "payloads", "link.payloads", source)]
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
        raise file_error(source, "link", exc) from None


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
        The parsed ``[frame]`` table (see :mod:`resvib.io.schema` for its keys; SI units).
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
            if not is_kind(NUMBERS, xyz):
                raise ResvibError(f"= {xyz!r}: must be [x, y, z] in m")
            frame.add_node(name, xyz)
        sections = {}
        for i, item in enumerate(check_tables(table, "sections", "frame.sections", source)):
            where = f"frame.sections #{i + 1}"
            if item["name"] in sections:
                raise ResvibError(f"name = {item['name']!r}: used by two sections")
            sections[item["name"]] = _section(item, where, source)
        where = "frame"
        members = check_tables(table, "members", "frame.members", source)
        for i, item in enumerate(members):
            where = f"frame.members #{i + 1}"
            if item["section"] not in sections:
                raise ResvibError(f"section = {item['section']!r}: no such section (the file "
                                  f"has {', '.join(sections) or 'none'})")
            mesh = {"element_size": element_size} if element_size is not None else {
                key: item[key] for key in ("elements", "element_size") if key in item}
            if "elements" in mesh and not (isinstance(mesh["elements"], int) or (
                    isinstance(mesh["elements"], float) and mesh["elements"].is_integer())):
                raise ResvibError(f"elements = {mesh['elements']!r}: must be a whole number")
            frame.add_member(item["from"], item["to"], sections[item["section"]],
                             **{k: int(v) if k == "elements" else v for k, v in mesh.items()},
                             orientation=item.get("orientation"))
        for i, item in enumerate(check_tables(table, "supports", "frame.supports", source)):
            where = f"frame.supports #{i + 1}"
            frame.add_support(item["node"], item.get("dofs", "all"))
        for i, item in enumerate(check_tables(table, "masses", "frame.masses", source)):
            where = f"frame.masses #{i + 1}"
            frame.add_mass(item["node"], item.get("mass", 0.0), item.get("inertia", (0, 0, 0)))
        for i, item in enumerate(check_tables(table, "joints", "frame.joints", source)):
            where = f"frame.joints #{i + 1}"
            frame.add_joint(item["base"], item["moving"], item["axis"],
                            _stiffness(item.get("stiffness", math.inf)))
        if "sensor" in table:
            where = "frame.sensor"
            sensor = check_table(table["sensor"], "frame.sensor", source)
            frame.add_output("sensor", sensor["node"], sensor["direction"],
                             turns_with=sensor.get("turns_with"))
        for i, item in enumerate(check_tables(table, "outputs", "frame.outputs", source)):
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
        where = "frame"
        frame.joint_order()  # the mechanism's topology is checked here, not at first use
        return frame
    except ResvibError as exc:
        raise file_error(source, where, exc) from None


def _stiffness(value, key: str = "stiffness") -> float:
    """A joint stiffness: a number (N m/rad) or "inf" (welded)."""
    if isinstance(value, str):
        if value.strip().lower() not in ("inf", "infinity", "rigid"):
            raise ResvibError(f"{key} = {value!r}: must be a number (N m/rad) or 'inf'")
        return math.inf
    return value


def modal_from_table(table: Mapping, source: str = "<string>") -> ModalSystem:
    """Build a :class:`~resvib.systems.modal.ModalSystem` from a ``[modal]`` table.

    The keys and their kinds are checked once (:func:`~resvib.io.schema.check_table`); the
    sensors' units are read by :func:`resvib.measure.units.si_unit` (never guessed) and
    their derivative orders by :func:`~resvib.measure.units.derivative_order`; gains
    stated in a unit other than SI (``mm/s^2``: mm per m) are converted with its factor;
    the builder then checks the physics (f > 0 finite, 0 <= zeta < 1, one gain per
    output, every mode's gains or none).

    Parameters
    ----------
    table : mapping
        The parsed ``[modal]`` table (see :mod:`resvib.io.schema` for its keys).
    source : str
        File name for error messages; its stem is the default name.

    Returns
    -------
    ModalSystem
    """
    check_table(table, "modal", source)
    items = check_tables(table, "modes", "modal.modes", source)
    if not items:
        raise ResvibError(f"{source}: [modal] modes: give at least one [[modal.modes]] table")
    units, orders, factors = [], [], []
    for i, text in enumerate(table["output_units"]):
        where = f"{source}: [modal] output_units[{i}] = {text!r}"
        unit, factor = si_unit(text, where=where)
        orders.append(derivative_order(unit, where=where))
        units.append(unit)
        factors.append(factor)
    modes = []
    for i, item in enumerate(items):
        values = dict(item)
        gains = values.get("gains")
        if gains is not None and len(gains) == len(factors):
            values["gains"] = [g * f for g, f in zip(gains, factors, strict=True)]
        try:
            modes.append(ModalMode(**values))
        except ResvibError as exc:
            raise file_error(source, f"modal.modes #{i + 1}", exc) from None
    try:
        return ModalSystem(tuple(modes), input=table["input"], input_unit=table["input_unit"],
                           outputs=tuple(table["outputs"]), output_units=tuple(units),
                           output_orders=tuple(orders),
                           name=str(table.get("name", Path(source).stem)), source=source)
    except ResvibError as exc:
        raise file_error(source, "modal", exc) from None
