"""Loading a cell's :class:`~drakegrasp.cell.scenario.Scenario` from YAML, and checking every value.

:func:`load_scenario` reads a file and/or YAML text with Drake's ``yaml_load_typed`` over the
defaults; a file may hold several named scenarios, and the ones shipped with the models are in
``models/scenarios.yaml`` (:func:`named_scenarios`). Every bad value is a
:class:`DrakeGraspError` naming the field (:func:`validate_scenario`), before Drake sees it: a
document that is not YAML, holds a Python tag (``!!python/object``...), a key twice, or more
nodes (aliases expanded) than ``MAX_YAML_NODES``; a value of the wrong type, not finite, or out
of its range (the part and the first image on the table top, camera sizes up to
``MAX_RENDER_SIDE``...); a model file of the directives that does not exist. An empty document
changes nothing.
"""

import dataclasses
import math
from pathlib import Path
from typing import Optional

from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import RenderEngineVtkParams
from pydrake.systems.sensors import CameraConfig

from drakegrasp.catalog import example_names
from drakegrasp.cell.scenario import CAMERA_FAR, Scenario
from drakegrasp.errors import InvalidParameterError, ModelFileError
from drakegrasp.hardware import package, table
from drakegrasp.hardware.fingertips import FINGERTIPS

#: Largest image side (pixels) a scenario may ask for, after supersampling (memory and time bound).
MAX_RENDER_SIDE = 8192
#: The values Drake accepts for the plant's contact settings.
PLANT_CHOICES = {"contact_model": ("point", "hydroelastic", "hydroelastic_with_fallback"),
                 "discrete_contact_approximation": ("", "tamsi", "sap", "similar", "lagged"),
                 "contact_surface_representation": ("polygon", "triangle")}
#: Largest |yaw| (rad) of a part pose: beyond, a turn's cosine and sine keep few digits.
MAX_YAW = 1e3
#: Largest seed of a random pose (Drake's YAML holds 64-bit integers).
MAX_SEED = 2 ** 63 - 1
#: Largest fingertip friction coefficient a scenario may set (rubber on metal is about 1).
MAX_FRICTION = 2.0
#: Range (m) of the grid cell of the fingertips' contact mesh a scenario may set (0 also: the
#: model file's mesh; the default is drakegrasp.cell.contact_mesh.CONTACT_MESH_CELL): below 1 mm
#: a part's mesh grows past a million triangles.
MIN_CONTACT_CELL = 1e-3
MAX_CONTACT_CELL = 1.0
#: Range (m) of the first image's camera height (the station also checks it against the part's top).
MIN_CAMERA_HEIGHT = 0.01
MAX_CAMERA_HEIGHT = CAMERA_FAR
#: Range (s) of the plant's time step.
MIN_TIME_STEP = 1e-6
MAX_TIME_STEP = 0.1
#: Range (m) of the camera's clipping and depth distances.
MIN_CLIP_DISTANCE = 1e-4
MAX_CLIP_DISTANCE = 100.0
#: Smallest field of view (deg) and largest focal length (pixels) of the palm camera.
MIN_FOV_DEG = 0.5
MAX_FOCAL_PX = 1e6
#: Largest offset (m) of the camera's frames (X_PB, X_BC, X_BD) from the frames they are set on.
MAX_CAMERA_OFFSET = 1.0
#: Largest size (bytes) of a scenario document, and most nodes it may hold with aliases expanded.
MAX_YAML_BYTES = 1_000_000
MAX_YAML_NODES = 100_000
#: YAML tag prefix of Python objects (PyYAML's unsafe tags): never loaded.
PYTHON_TAG_PREFIX = "tag:yaml.org,2002:python/"


def scenarios_file() -> Path:
    """``models/scenarios.yaml``: the named scenarios shipped with the models."""
    return package.package_dir() / package.SCENARIOS_YAML


def named_scenarios() -> list[str]:
    """The names of the scenarios in ``models/scenarios.yaml``."""
    import yaml

    root = yaml.compose(scenarios_file().read_text())
    return [key.value for key, _ in root.value] if isinstance(root, yaml.MappingNode) else []


def scenario_of(name: str) -> Scenario:
    """The scenario ``name`` of ``models/scenarios.yaml`` where there is one, else the default
    scenario with the part or example ``name`` at its default pose."""
    if name in named_scenarios():
        return load_scenario(scenario_name=name)
    scenario = load_scenario()
    scenario.part = name
    return scenario


def _first_line(error: Exception) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


#: What Drake's YAML loader raises on a bad document (its messages name the key, or only the value).
_LOADER_ERRORS = (RuntimeError, ValueError, TypeError, AssertionError, KeyError, AttributeError)


def load_scenario(filename: Optional[str] = None, data: Optional[str] = None,
                  scenario_name: Optional[str] = None) -> Scenario:
    """A validated :class:`Scenario` from a YAML file and/or YAML text.

    ``scenario_name`` picks one entry of a file of named scenarios (without a
    ``filename``: of ``models/scenarios.yaml``); ``data`` (YAML text) overrides
    fields of what the file gave, or of the defaults.
    """
    scenario = Scenario()
    if scenario_name is not None and filename is None:
        filename = str(scenarios_file())
    if filename is not None:
        path = Path(filename)
        if not path.is_file():
            raise InvalidParameterError(f"scenario file not found: {str(filename)!r}")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as error:
            raise InvalidParameterError(f"scenario file {str(filename)!r} cannot be read: {error}") from None
        if scenario_name is not None:
            _check_named(path, text, scenario_name)
        scenario = _load_typed(text, scenario, f"scenario file {str(filename)!r}", scenario_name)
    if data is not None:
        if not isinstance(data, str):
            raise InvalidParameterError(f"scenario data must be YAML text, got {type(data).__name__}")
        scenario = _load_typed(data, scenario, "scenario data", None)
    validate_scenario(scenario)
    return scenario


def _load_typed(text: str, defaults: Scenario, where: str, child_name: Optional[str]) -> Scenario:
    """Drake's typed load of ``text`` over ``defaults``; an error names the top-level field at fault."""
    import yaml

    if _check_document(text, where):
        return defaults
    try:
        return yaml_load_typed(schema=Scenario, data=text, child_name=child_name, defaults=defaults)
    except yaml.YAMLError as error:
        raise InvalidParameterError(f"{where} is not valid YAML: {_first_line(error)}") from None
    except _LOADER_ERRORS as error:
        field_name = _failing_field(text, child_name)
        detail = _first_line(error)
        if field_name is not None and field_name not in detail:
            detail = f"field {field_name!r}: {detail}"
        raise InvalidParameterError(f"{where}: {detail}") from None


def _check_document(text: str, where: str) -> bool:
    """Refuse what Drake's loader should never see (module docstring); True for an empty document."""
    import yaml

    if len(text.encode("utf-8", "surrogatepass")) > MAX_YAML_BYTES:
        raise InvalidParameterError(f"{where} is larger than {MAX_YAML_BYTES} bytes")
    try:
        root = yaml.compose(text)
    except yaml.YAMLError as error:
        raise InvalidParameterError(f"{where} is not valid YAML: {_first_line(error)}") from None
    except RecursionError:
        raise InvalidParameterError(f"{where} nests its YAML too deeply") from None
    if root is None:
        return True
    sizes: dict[int, int] = {}

    def size(node, depth: int) -> int:  # nodes with aliases expanded; each node walked once
        key = id(node)
        if key in sizes:
            if sizes[key] < 0:
                raise InvalidParameterError(f"{where}: an alias refers to itself (line {node.start_mark.line + 1})")
            return sizes[key]
        if node.tag.startswith(PYTHON_TAG_PREFIX):
            raise InvalidParameterError(f"{where}: the Python tag {node.tag.replace('tag:yaml.org,2002:', '!!')!r} "
                                        f"(line {node.start_mark.line + 1}) is not allowed")
        sizes[key] = -1
        total = 1
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for k, v in node.value:
                name = k.value if isinstance(k, yaml.ScalarNode) else None
                if name is not None and name in seen:
                    raise InvalidParameterError(f"{where}: key {name!r} is given twice "
                                                f"(line {k.start_mark.line + 1})")
                seen.add(name)
                total += size(k, depth + 1) + size(v, depth + 1)
        elif isinstance(node, yaml.SequenceNode):
            total += sum(size(v, depth + 1) for v in node.value)
        sizes[key] = min(total, MAX_YAML_NODES + 1)
        if sizes[key] > MAX_YAML_NODES:
            raise InvalidParameterError(f"{where} holds more than {MAX_YAML_NODES} YAML nodes (aliases expanded)")
        return sizes[key]

    try:
        size(root, 0)
    except RecursionError:
        raise InvalidParameterError(f"{where} nests its YAML too deeply") from None
    return False


def _failing_field(text: str, child_name: Optional[str]) -> Optional[str]:
    """The first top-level field of the scenario in ``text`` that does not load on its own.

    The document is composed (not constructed: Drake's tags such as ``!FovDegrees`` stay
    as they are) and each entry is loaded alone, cut from the text by its position.
    """
    import yaml

    try:
        root = yaml.compose(text)
    except yaml.YAMLError:
        return None
    if child_name is not None and isinstance(root, yaml.MappingNode):
        root = next((v for k, v in root.value if k.value == child_name), None)
    if not isinstance(root, yaml.MappingNode):
        return None
    for key, value in root.value:
        entry = text[key.start_mark.index:value.end_mark.index]
        indent = " " * key.start_mark.column
        entry = "\n".join(line[len(indent):] if line.startswith(indent) else line for line in entry.splitlines())
        try:
            yaml_load_typed(schema=Scenario, data=entry, defaults=Scenario())
        except Exception:  # noqa: BLE001 - any failure of this entry alone points at it
            return str(key.value)
    return None


def _check_named(path: Path, text: str, name: str) -> None:
    """A named scenario that the file does not hold is an error naming the ones it does."""
    import yaml

    try:
        names = yaml.compose(text)
        names = {k.value: None for k, _ in names.value} if isinstance(names, yaml.MappingNode) else None
    except yaml.YAMLError as error:
        raise InvalidParameterError(f"scenario file {str(path)!r} is not valid YAML: "
                                    f"{_first_line(error)}") from None
    if not isinstance(names, dict) or name not in names:
        known = ", ".join(names) if isinstance(names, dict) else "none"
        raise InvalidParameterError(f"no scenario {name!r} in {str(path)!r}; known: {known}")


def _finite(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParameterError(f"scenario {what} must be a finite number, got {value!r}")
    return float(value)


def _within(value, low: float, high: float, what: str, unit: str) -> float:
    """``value`` finite and in [low, high]; else an error naming the field ``what``."""
    v = _finite(value, what)
    if not low <= v <= high:
        raise InvalidParameterError(f"scenario {what} must be from {low:g} to {high:g} {unit}, got {value!r}")
    return v


def _on_table(x, y, what: str) -> None:
    """A point (m, in T) on the table top."""
    for axis, value, centre, size in (("x", x, table.TABLE_CENTER[0], table.TABLE_SIZE[0]),
                                      ("y", y, table.TABLE_CENTER[1], table.TABLE_SIZE[1])):
        label = f"{what}.{axis}" if what == "pose" else f"{what}[{'xy'.index(axis)}]"
        _within(value, centre - 0.5 * size, centre + 0.5 * size, f"{label} (on the table top)", "m")


def _model_file(url: str, what: str) -> None:
    """A directive's model file that does not exist is an error naming it (other packages: Drake's word)."""
    if not isinstance(url, str) or not url:
        raise InvalidParameterError(f"scenario {what} must name a model file, got {url!r}")
    prefix = f"package://{package.PACKAGE_NAME}/"
    if url.startswith(prefix):
        path = package.package_dir() / url[len(prefix):]
    elif url.startswith("file://"):
        path = Path(url[len("file://"):])
    elif "://" in url:
        return
    else:
        raise ModelFileError(f"scenario {what} must be a package://{package.PACKAGE_NAME}/... or file:///... URL, "
                             f"got {url!r}")
    if not path.is_file():
        raise ModelFileError(f"scenario {what}: model file {url!r} not found ({path})")


def _validate_directives(directives) -> None:
    for i, d in enumerate(directives):
        if d.add_model is not None:
            _model_file(d.add_model.file, f"directives[{i}].add_model.file")
        if d.add_directives is not None:
            _model_file(d.add_directives.file, f"directives[{i}].add_directives.file")


def _validate_servos(scenario: Scenario) -> None:
    if len(scenario.arm_servos) != 6:
        raise InvalidParameterError(f"scenario arm_servos must list 6 joints' gains, got {len(scenario.arm_servos)}")
    for where, gains in [("finger_servo", scenario.finger_servo)] + \
            [(f"arm_servos[{i}]", g) for i, g in enumerate(scenario.arm_servos)]:
        if _finite(gains.p, f"{where}.p") <= 0 or _finite(gains.d, f"{where}.d") < 0:
            raise InvalidParameterError(f"scenario {where} needs p > 0 and d >= 0, got p = {gains.p!r}, "
                                        f"d = {gains.d!r}")


def validate_scenario(scenario: Scenario) -> None:
    """Raise :class:`InvalidParameterError` naming the first bad field of ``scenario``."""
    _validate_servos(scenario)
    names = example_names()
    if scenario.part not in names:
        raise InvalidParameterError(f"scenario part {scenario.part!r} is unknown; known: {', '.join(names)}")
    if scenario.fingertip is not None and scenario.fingertip not in FINGERTIPS:
        raise InvalidParameterError(f"scenario fingertip must be one of {FINGERTIPS}, got {scenario.fingertip!r}")
    if scenario.pose is not None:
        for key in ("x", "y", "yaw"):
            _finite(getattr(scenario.pose, key), f"pose.{key}")
        _on_table(scenario.pose.x, scenario.pose.y, "pose")
        _within(scenario.pose.yaw, -MAX_YAW, MAX_YAW, "pose.yaw", "rad")
    seed = scenario.seed
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise InvalidParameterError(f"scenario seed must be an integer from 0 to {MAX_SEED}, got {seed!r}")
    if scenario.camera_height is not None:
        if _finite(scenario.camera_height, "camera_height") <= 0:
            raise InvalidParameterError(f"scenario camera_height must be positive, got {scenario.camera_height!r}")
        _within(scenario.camera_height, MIN_CAMERA_HEIGHT, MAX_CAMERA_HEIGHT, "camera_height", "m")
    if len(scenario.camera_xy) != 2:
        raise InvalidParameterError(f"scenario camera_xy must be [x, y], got {scenario.camera_xy!r}")
    for i, v in enumerate(scenario.camera_xy):
        _finite(v, f"camera_xy[{i}]")
    _on_table(*scenario.camera_xy, "camera_xy")
    _validate_directives(scenario.directives)
    mu = scenario.fingertip_friction
    if mu is not None and not (_finite(mu, "fingertip_friction") >= 0 and mu <= MAX_FRICTION):
        raise InvalidParameterError(f"scenario fingertip_friction must be from 0 to {MAX_FRICTION}, got {mu!r}")
    cell = scenario.fingertip_contact_cell
    if _finite(cell, "fingertip_contact_cell") != 0:
        _within(cell, MIN_CONTACT_CELL, MAX_CONTACT_CELL, "fingertip_contact_cell (or 0)", "m")
    k = scenario.supersampling
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= 8:
        raise InvalidParameterError(f"scenario supersampling must be an integer from 1 to 8, got {k!r}")
    for key, allowed in PLANT_CHOICES.items():
        value = getattr(scenario.plant_config, key)
        if value not in allowed:
            raise InvalidParameterError(f"scenario plant_config.{key} must be one of {', '.join(map(repr, allowed))}, "
                                        f"got {value!r}")
    step = _finite(scenario.plant_config.time_step, "plant_config.time_step")
    if step <= 0:
        raise InvalidParameterError(f"scenario plant_config.time_step must be > 0 (a discrete plant), got {step!r}")
    _within(step, MIN_TIME_STEP, MAX_TIME_STEP, "plant_config.time_step", "s")
    for key in ("penetration_allowance", "stiction_tolerance", "sap_near_rigid_threshold"):
        if not _finite(getattr(scenario.plant_config, key), f"plant_config.{key}") > 0:
            raise InvalidParameterError(f"scenario plant_config.{key} must be > 0, "
                                        f"got {getattr(scenario.plant_config, key)!r}")
    period = _finite(scenario.visualization.publish_period, "visualization.publish_period")
    if not period > 0:
        raise InvalidParameterError(f"scenario visualization.publish_period must be > 0 s, got {period!r}")
    _validate_camera(scenario.palm_camera, k)


def _validate_camera(camera: CameraConfig, supersampling: int) -> None:
    for key in ("width", "height"):
        side = getattr(camera, key)
        if side < 1 or side * supersampling > MAX_RENDER_SIDE:
            raise InvalidParameterError(f"scenario palm_camera.{key} must be from 1 to "
                                        f"{MAX_RENDER_SIDE // supersampling} pixels at supersampling "
                                        f"{supersampling} (at most {MAX_RENDER_SIDE} rendered), got {side!r}")
    near, far = (_within(getattr(camera, key), MIN_CLIP_DISTANCE, MAX_CLIP_DISTANCE, f"palm_camera.{key}", "m")
                 for key in ("clipping_near", "clipping_far"))
    if not 0 < near < far:
        raise InvalidParameterError(f"scenario palm_camera clipping needs 0 < clipping_near < clipping_far, "
                                    f"got {near!r}, {far!r}")
    z_near, z_far = (_within(getattr(camera, key), MIN_CLIP_DISTANCE, MAX_CLIP_DISTANCE, f"palm_camera.{key}", "m")
                     for key in ("z_near", "z_far"))
    if not 0 < z_near < z_far:
        raise InvalidParameterError(f"scenario palm_camera depth range needs 0 < z_near < z_far, "
                                    f"got {z_near!r}, {z_far!r}")
    if isinstance(camera.focal, CameraConfig.FovDegrees):
        for axis in ("x", "y"):
            fov = getattr(camera.focal, axis)
            if fov is not None and not MIN_FOV_DEG <= _finite(fov, f"palm_camera.focal.{axis}") < 180:
                raise InvalidParameterError(f"scenario palm_camera field of view {axis} must be in "
                                            f"[{MIN_FOV_DEG:g}, 180) deg, got {fov!r}")
    else:
        for axis in ("x", "y"):
            f = getattr(camera.focal, axis)
            if f is not None and not 0 < _finite(f, f"palm_camera.focal.{axis}") <= MAX_FOCAL_PX:
                raise InvalidParameterError(f"scenario palm_camera focal length {axis} must be in "
                                            f"(0, {MAX_FOCAL_PX:g}] pixels, got {f!r}")
    for key, side in (("center_x", camera.width), ("center_y", camera.height)):
        if getattr(camera, key) is not None:
            _within(getattr(camera, key), 0.0, float(side), f"palm_camera.{key} (in the image)", "pixels")
    fps = _finite(camera.fps, "palm_camera.fps")
    if not fps > 0:
        raise InvalidParameterError(f"scenario palm_camera.fps must be > 0, got {fps!r}")
    for key in ("X_PB", "X_BC", "X_BD"):
        _validate_transform(getattr(camera, key), f"palm_camera.{key}")
    if not (isinstance(camera.renderer_class, RenderEngineVtkParams)
            or camera.renderer_class in ("", "RenderEngineVtk")):
        raise InvalidParameterError(f"scenario palm_camera.renderer_class must be RenderEngineVtk (the station's "
                                    f"renderer), got {camera.renderer_class!r}")
    if not camera.rgb or not camera.depth:
        raise InvalidParameterError("scenario palm_camera must render both rgb and depth (the vision and the "
                                    "placement of edges need both)")


def _validate_transform(transform, what: str) -> None:
    """A fixed, finite pose within ``MAX_CAMERA_OFFSET`` of the frame it is set on."""
    import numpy as np

    try:
        X = transform.GetDeterministicValue().GetAsMatrix4()
    except (RuntimeError, ValueError) as error:
        raise InvalidParameterError(f"scenario {what} must be a fixed transform: {_first_line(error)}") from None
    if not np.isfinite(X).all():
        raise InvalidParameterError(f"scenario {what} must hold finite numbers, got {X[:3, 3].tolist()} m")
    if not np.linalg.norm(X[:3, 3]) <= MAX_CAMERA_OFFSET:
        raise InvalidParameterError(f"scenario {what}.translation must be within {MAX_CAMERA_OFFSET:g} m, "
                                    f"got {X[:3, 3].tolist()}")


def with_changes(scenario: Scenario, **changes) -> Scenario:
    """A copy of ``scenario`` with some fields replaced (validated)."""
    out = dataclasses.replace(scenario, **changes)
    validate_scenario(out)
    return out
