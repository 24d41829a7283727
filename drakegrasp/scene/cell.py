"""Build the cell: Puma arm, nine-axis hand, table, part and palm camera, from a :class:`Scenario`.

``add_cell(builder, scenario)`` adds a finalized MultibodyPlant (discrete, SAP,
strict hydroelastic contact: compliant fingertips and table, rigid part
mesh, so no pair falls back to point contact), its SceneGraph with a
headless VTK renderer, and the palm camera (RgbdSensor) to a DiagramBuilder.
The arm's default posture puts the palm camera at the scenario's first-image
pose, looking straight down; the fingers are parked at the palm's corners,
retracted, out of the camera's view. ``make_scene(scenario)`` wraps that in
a Diagram that holds every joint at its default position.

World W coincides with the table-top frame T (origin at the middle of the
top face, z up). The part frame P is the part's body frame (z = 0 on the
table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (ClippingRange, ColorRenderCamera, DepthRange, DepthRenderCamera, LightParameter,
                              MakeRenderEngineVtk, RenderCameraCore, RenderEngineVtkParams)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from drakegrasp import parts
from drakegrasp.errors import DrakeGraspError, InvalidParameterError, UnknownExampleError
from drakegrasp.scene import hand, model_files, puma
from drakegrasp.scene.arm_ik import solve_arm_ik
from drakegrasp.scene.scenario import Scenario, first_image_height, part_pose

#: Name of the scene graph's renderer.
RENDERER = "drakegrasp_vtk"
#: Lights of the renderer: a head light along the camera's axis and four
#: directional lights from the sides, LIGHT_ELEVATION above the horizon, that
#: light the vertical walls of steps and holes (which would otherwise render
#: as dark lines across the part). Intensity of each light.
#: An upward face receives about 3.8 times LIGHT_INTENSITY, so the arm and
#: the pedestal are painted with albedos of 0.05 or less to stay dark.
LIGHT_ELEVATION = math.radians(45.0)
LIGHT_INTENSITY = 1.0
#: Parked finger positions p_HF (m) in the palm for the first image: the palm's
#: corners, retracted, far outside the camera's view of the part.
PARKED_FINGERTIPS = ((hand.FINGER_REACH_XY[0], 0.0), (-hand.FINGER_REACH_XY[0], hand.FINGER_REACH_XY[1]),
                     (-hand.FINGER_REACH_XY[0], -hand.FINGER_REACH_XY[1]))
#: Camera heights above the table (m) tried, upwards, when the automatic
#: first-image height is out of the arm's reach: with the default mount the
#: Puma cannot look straight down with its wrist a little below its shoulder
#: (camera heights of about 0.6 to 0.9 m over the table's middle).
FALLBACK_CAMERA_HEIGHTS = (1.0, 1.1, 1.2, 1.3)
#: The arm's pedestal (visual only): radius (m) and colour.
PEDESTAL_RADIUS = 0.2
PEDESTAL_RGBA = np.array([0.04, 0.04, 0.045, 1.0])
#: Model instance names.
ARM_MODEL = "puma762"
TABLE_MODEL = "table"
PART_BODY = "part"
TABLE_TOP_FRAME = "table_top"


@dataclass
class Cell:
    """Handles to what :func:`add_cell` built, and the resolved scenario values.

    ``X_TP`` is the part's pose on the table, ``X_TC_first`` the palm camera's
    pose for the first image, ``q_arm`` (rad) the arm posture that realizes it
    and ``q_hand`` (m) the parked finger joints.
    """

    scenario: Scenario
    plant: object
    scene_graph: object
    camera: object
    arm: object
    hand: object
    table: object
    part: object
    part_body: object
    fingertip: str
    finger_radius: float
    planner_finger_radius: float
    part_height: float
    X_TP: RigidTransform
    X_TC_first: RigidTransform
    q_arm: np.ndarray
    q_hand: np.ndarray

    @property
    def table_frame(self):
        return self.plant.GetFrameByName(TABLE_TOP_FRAME, self.table)

    @property
    def camera_frame(self):
        return self.plant.GetFrameByName(hand.CAMERA_FRAME, self.hand)

    def arm_joints(self):
        return [self.plant.GetJointByName(n, self.arm) for n in puma.ARM_JOINTS]

    def hand_joints(self):
        return [self.plant.GetJointByName(n, self.hand) for n in hand.hand_joint_names()]


@dataclass(frozen=True)
class ResolvedPart:
    """A scenario's part after lookup: planar shape, body height (m) and default fingertip."""

    name: str
    shape: object
    height: float
    default_fingertip: str
    planner_finger_radius: float
    is_real_part: bool


def resolve_part(name: str, scale: float) -> ResolvedPart:
    """Look up a real part or built-in example, scaled by ``scale``."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise InvalidParameterError(f"scale must be a positive number, got {scale!r}")
    if name in parts.PARTS:
        spec = parts.PARTS[name]
        return ResolvedPart(name, spec.shape.scaled(scale), spec.height * scale, spec.fingertip,
                            spec.finger_radius * scale, True)
    from drakegrasp.examples import get_example

    if name not in model_files.part_model_names():
        raise UnknownExampleError(f"unknown part or example {name!r}; known: "
                                  f"{', '.join(model_files.part_model_names())}")
    example = get_example(name, scale)
    return ResolvedPart(name, example.shape, example.height, "grooved", example.finger_radius, False)


def _parser(plant) -> Parser:
    parser = Parser(plant)
    parser.package_map().Add(model_files.PACKAGE_NAME, str(model_files.models_dir()))
    return parser


def _diagonal(shape) -> float:
    x0, y0, x1, y1 = shape.bounds()
    return math.hypot(x1 - x0, y1 - y0)


def add_cell(builder: DiagramBuilder, scenario: Scenario) -> Cell:
    """Add the cell of ``scenario`` to ``builder`` (plant finalized; commands left unconnected)."""
    scenario.camera.validate()
    resolved = resolve_part(scenario.part, scenario.scale)
    fingertip = scenario.fingertip or resolved.default_fingertip
    if fingertip not in hand.FINGERTIPS:
        raise InvalidParameterError(f"fingertip must be one of {hand.FINGERTIPS}, got {fingertip!r}")

    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=scenario.time_step, discrete_contact_approximation="sap",
                             contact_model="hydroelastic"), builder)
    arm, hand_model, table, part = _add_models(plant, scenario, fingertip)
    plant.Finalize()

    # Default state: parked fingers, part on the table, arm posture for the first image.
    p_HF = np.array([(x, y, hand.FINGER_HOMES[i][2]) for i, (x, y) in enumerate(PARKED_FINGERTIPS)])
    q_hand = hand.fingertip_joint_positions(p_HF)
    for name, q in zip(hand.hand_joint_names(), q_hand):
        plant.GetJointByName(name, hand_model).set_default_translation(float(q))
    x0, y0, x1, y1 = resolved.shape.bounds()
    pose = part_pose(scenario, _diagonal(resolved.shape), (0.5 * (x0 + x1), 0.5 * (y0 + y1)))
    X_TP = RigidTransform(RollPitchYaw(0, 0, pose.yaw), [pose.x, pose.y, 0.0])
    part_body = plant.GetBodyByName(PART_BODY, part)
    plant.SetDefaultFloatingBaseBodyPose(part_body, X_TP)

    outline_P = np.asarray(resolved.shape.polygon(1e-3).exterior.coords)
    corners_T = outline_P @ X_TP.rotation().matrix()[:2, :2].T + X_TP.translation()[:2]
    height = first_image_height(scenario, _diagonal(resolved.shape), resolved.height,
                                hand.RETRACTED_TIP_BELOW_CAMERA, resolved.is_real_part, corners_T)
    X_TC_first, q_arm = _first_image_posture(plant, scenario, height, arm, hand_model, table)

    camera = _add_camera(builder, plant, scene_graph, hand_model, scenario)
    return Cell(scenario, plant, scene_graph, camera, arm, hand_model, table, part, part_body, fingertip,
                parts.FINGERTIP_RADIUS[fingertip], resolved.planner_finger_radius, resolved.height,
                X_TP, X_TC_first, q_arm, q_hand)


def _add_models(plant, scenario: Scenario, fingertip: str):
    """Parse arm, hand, table and part; weld the table (T = W), the arm's mount and the hand."""
    parser = _parser(plant)
    mount = scenario.arm
    package = f"package://{model_files.PACKAGE_NAME}"
    if mount.base_height == puma.DEFAULT_BASE_HEIGHT:
        (arm,) = parser.AddModels(url=f"{package}/{model_files.ARM_URDF}")
    else:
        (arm,) = parser.AddModelsFromString(puma.puma_urdf(mount.base_height), "urdf")
    (hand_model,) = parser.AddModels(url=f"{package}/{model_files.hand_sdf_path(fingertip)}")
    (table,) = parser.AddModels(url=f"{package}/{model_files.TABLE_SDF}")
    (part,) = parser.AddModelsFromString(model_files.part_sdf(scenario.part, scenario.scale), "sdf")

    world = plant.world_frame()
    plant.WeldFrames(world, plant.GetFrameByName(TABLE_TOP_FRAME, table), RigidTransform())
    X_TM = RigidTransform(RollPitchYaw(0, 0, mount.yaw), [mount.x, mount.y, mount.z])
    plant.WeldFrames(world, plant.GetFrameByName(puma.ARM_LINKS[0], arm), X_TM)
    # The palm's +Z points back along the flange: H = flange turned half a turn about x.
    plant.WeldFrames(plant.GetFrameByName(puma.ARM_LINKS[-1], arm),
                     plant.GetFrameByName(hand.PALM_BODY, hand_model),
                     RigidTransform(RotationMatrix.MakeXRotation(math.pi)))
    _add_pedestal(plant, X_TM)
    _check_position_controlled(plant, (arm, hand_model))
    return arm, hand_model, table, part


def _first_image_posture(plant, scenario: Scenario, height: float, arm, hand_model, table):
    """X_TC for the first image and the arm posture (set as the arm's default) that realizes it.

    A height the user chose is kept or refused; an automatic one may rise to
    the next height the arm reaches (the part then looks smaller).
    """
    context = plant.CreateDefaultContext()
    arm_joints = [plant.GetJointByName(n, arm) for n in puma.ARM_JOINTS]
    frames = (plant.GetFrameByName(TABLE_TOP_FRAME, table), plant.GetFrameByName(puma.ARM_LINKS[0], arm),
              plant.GetFrameByName(puma.ARM_LINKS[-1], arm), plant.GetFrameByName(hand.CAMERA_FRAME, hand_model))
    heights = [height]
    if scenario.camera_height is None:
        heights += [h for h in FALLBACK_CAMERA_HEIGHTS if h > height]
    for attempt, height in enumerate(heights):
        X_TC = RigidTransform(RotationMatrix.MakeXRotation(math.pi),
                              [scenario.camera_xy[0], scenario.camera_xy[1], height])
        try:
            q_arm = solve_arm_ik(plant, context, arm_joints, scenario.arm.base_height, *frames, X_TC)
            break
        except DrakeGraspError:
            if attempt == len(heights) - 1:
                raise
    for joint, q in zip(arm_joints, q_arm):
        joint.set_default_angle(float(q))
    return X_TC, q_arm


def _add_pedestal(plant, X_TM: RigidTransform) -> None:
    """A dark column (visual only) from the floor up to the arm's mount."""
    from pydrake.geometry import Cylinder

    floor = -(model_files.TABLE_THICKNESS + model_files.TABLE_LEG_HEIGHT)
    height = X_TM.translation()[2] - floor
    if height <= 0:
        return
    center = X_TM.translation() - [0.0, 0.0, height / 2]
    plant.RegisterVisualGeometry(plant.world_body(), RigidTransform(center), Cylinder(PEDESTAL_RADIUS, height),
                                 "arm_pedestal", PEDESTAL_RGBA)


def _check_position_controlled(plant, models) -> None:
    """Every actuator of the arm and the hand carries in-plant PD gains (from its model file)."""
    from pydrake.multibody.tree import JointActuatorIndex

    for i in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        if actuator.model_instance() in models and not actuator.has_controller():
            raise RuntimeError(f"actuator {actuator.name()} has no drake:controller_gains")


def _lights() -> list:
    lights = [LightParameter(type="directional", frame="camera", direction=[0.0, 0.0, 1.0],
                             intensity=LIGHT_INTENSITY)]
    c, z = math.cos(LIGHT_ELEVATION), -math.sin(LIGHT_ELEVATION)
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        lights.append(LightParameter(type="directional", frame="world", direction=[c * dx, c * dy, z],
                                     intensity=LIGHT_INTENSITY))
    return lights


def _add_camera(builder, plant, scene_graph, hand_model, scenario: Scenario):
    """The palm camera: an RgbdSensor on the palm at the frame ``palm_camera``, black background."""
    if not scene_graph.HasRenderer(RENDERER):
        scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams(
            default_clear_color=[0.0, 0.0, 0.0], lights=_lights())))
    intrinsics = scenario.camera
    k = intrinsics.supersampling  # rendered samples per pixel and axis, averaged in render_palm_camera
    core = RenderCameraCore(RENDERER, CameraInfo(k * intrinsics.width, k * intrinsics.height, intrinsics.fov_y),
                            ClippingRange(intrinsics.near, intrinsics.far), RigidTransform())
    palm = plant.GetBodyByName(hand.PALM_BODY, hand_model)
    X_HC = plant.GetFrameByName(hand.CAMERA_FRAME, hand_model).GetFixedPoseInBodyFrame()
    sensor = builder.AddSystem(RgbdSensor(
        parent_id=plant.GetBodyFrameIdOrThrow(palm.index()), X_PB=X_HC,
        color_camera=ColorRenderCamera(core, show_window=False),
        depth_camera=DepthRenderCamera(core, DepthRange(intrinsics.near, intrinsics.far))))
    sensor.set_name("palm_camera")
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


@dataclass
class Scene:
    """A built Diagram and the :class:`Cell` inside it."""

    diagram: object
    cell: Cell


def hold_default_positions(builder: DiagramBuilder, cell: Cell) -> None:
    """Connect constant desired states that hold the arm and the fingers where they start."""
    plant = cell.plant
    for model, q in ((cell.arm, cell.q_arm), (cell.hand, cell.q_hand)):
        source = builder.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(len(q))])))
        builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(model))


def make_scene(scenario: Scenario, meshcat=None) -> Scene:
    """The cell of ``scenario`` as a Diagram whose arm and fingers hold their default positions.

    With a ``meshcat`` (pydrake.geometry.Meshcat), a MeshcatVisualizer draws
    the cell's illustration geometry, published once in the default state.
    """
    builder = DiagramBuilder()
    cell = add_cell(builder, scenario)
    hold_default_positions(builder, cell)
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer

        MeshcatVisualizer.AddToBuilder(builder, cell.scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name(f"drakegrasp_cell_{scenario.part}")
    if meshcat is not None:
        diagram.ForcedPublish(diagram.CreateDefaultContext())
    return Scene(diagram, cell)
