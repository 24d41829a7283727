"""The cell as a station a simulator can drive: :func:`make_station` wires a Diagram from a Scenario.

The diagram holds a MultibodyPlant (the scenario's ``plant_config``) with the
cell's model directives (table, pedestal, Puma 762 on its mount, the nine-axis
hand under the flange, the part), its SceneGraph with a headless VTK renderer,
and the palm camera. Its ports are exported by name:

======================  =====  ==============================================
input                   size   meaning
======================  =====  ==============================================
``puma.position``       6      desired arm joint angles (rad)
``hand.position``       9      desired finger axes (m): finger1_x, finger1_y,
                               finger1_z, finger2_x, ... (joint positions)
======================  =====  ==============================================

and, optional, ``applied_spatial_force``: the plant's external loads on bodies
(a list of ExternallyAppliedSpatialForce; the full check's disturbances).

outputs: ``puma.state_estimated`` (12: angles, rates), ``hand.state_estimated``
(18), ``palm_camera.rgb_image`` and ``palm_camera.depth_image`` (at the
camera's resolution, supersampling averaged), ``contact_results``,
``body_poses``, ``query_object``.

The arm and the fingers follow the commanded positions through the plant's
own PD control (``drake:controller_gains`` in their model files): the desired
velocities come from a discrete derivative of the commanded positions, and a
feed-forward actuation cancels gravity (:class:`GravityCompensation`), so the
arm does not sag. By default the arm holds the first image's posture (the palm
camera above the part, looking straight down) and the fingers are parked at
the palm's corners, out of the camera's view; :meth:`Station.hold_defaults`
fixes the inputs there. World W coincides with the table frame T in the
shipped directives; the part frame P is the part's body frame (z = 0 on the
table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import MakeRenderEngineVtk
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import AddDirectives, ModelDirective, ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import StateInterpolatorWithDiscreteDerivative
from pydrake.systems.sensors import RgbdSensor

from drakegrasp.catalog import get_example, is_real_part
from drakegrasp.catalog.settings import grasp_settings
from drakegrasp.cell.arm_ik import solve_arm_ik
from drakegrasp.cell.first_image import first_image_height, part_pose
from drakegrasp.cell.scenario import RANDOM_XY_FRACTION, RANDOM_YAW_RANGE, Scenario
from drakegrasp.cell.scenario_loading import validate_scenario
from drakegrasp.cell.station_systems import GravityCompensation, SupersampledColor
from drakegrasp.errors import DrakeGraspError, ModelFileError
from drakegrasp.hardware import hand, package, puma
from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS
from drakegrasp.modelgen import default_fingertip

#: Camera heights above the table (m) tried, upwards, when the automatic first-image height is out
#: of the arm's reach: the Puma cannot look straight down with its wrist a little below its
#: shoulder (camera heights of about 0.6 to 0.9 m over the table's middle).
FALLBACK_CAMERA_HEIGHTS = (1.0, 1.1, 1.2, 1.3)
#: Chord error (fraction of the radius) of the outline used to place the first image.
OUTLINE_CHORD_ERROR_FRACTION = 1e-3
#: Lights of the renderer: a head light along the camera's axis and four directional lights
#: from the sides, LIGHT_ELEVATION above the horizon, that light the vertical walls of steps
#: and holes (which would otherwise render as dark lines across the part). An upward face
#: receives about 3.8 times LIGHT_INTENSITY, so the arm and pedestal are painted dark.
LIGHT_ELEVATION = math.radians(45.0)
LIGHT_INTENSITY = 1.0


@dataclass
class CellLayout:
    """What the station resolved from its scenario: handles, fingertips, poses and default positions.

    ``X_TP`` is the part's pose on the table, ``X_TC_first`` the palm camera's pose for the first
    image, ``q_arm`` (rad) the arm posture that realizes it and ``q_hand`` (m) the parked finger
    joints; ``finger_radius`` (m) is the fingertips', ``planner_finger_radius`` (m) the planner's R_f
    for this part and fingertip (:func:`~drakegrasp.catalog.settings.grasp_settings`).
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
        return self.plant.GetFrameByName(package.TABLE_TOP_FRAME, self.table)

    @property
    def camera_frame(self):
        return self.plant.GetFrameByName(hand.CAMERA_FRAME, self.hand)


def make_parser(plant) -> Parser:
    """A Parser for ``plant`` that knows the ``drakegrasp`` package."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package.package_xml_path()))
    return parser


def cell_directives(scenario: Scenario) -> list:
    """The scenario's model directives: its own, or the shipped cell for its part and fingertip."""
    if scenario.directives:
        return list(scenario.directives)
    fingertip = scenario.fingertip or default_fingertip(scenario.part)
    if fingertip == default_fingertip(scenario.part):
        files = [package.cell_directives_path(scenario.part)]
    else:
        files = [package.base_cell_directives_path(fingertip), package.part_directives_path(scenario.part)]
    return [ModelDirective(add_directives=AddDirectives(file=package.url(f))) for f in files]


class Station(Diagram):
    """The cell of a :class:`Scenario` as a Diagram (see the module docstring); ``cell`` holds the layout."""

    def __init__(self, scenario: Scenario, meshcat=None):
        super().__init__()
        validate_scenario(scenario)
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
        try:
            ProcessModelDirectives(ModelDirectives(directives=cell_directives(scenario)), plant, make_parser(plant))
        except RuntimeError as error:
            raise ModelFileError(f"cell of part {scenario.part!r}: {str(error).strip().splitlines()[0]}") from None
        instances = _instances(plant, scenario.part)
        if scenario.fingertip_contact_cell > 0:
            _register_fingertip_contact(plant, scene_graph, instances["part"], scenario)
        _check_position_controlled(plant, (instances["arm"], instances["hand"]))
        _set_servo_gains(plant, scenario, instances)
        plant.Finalize()
        _filter_collisions(plant, scene_graph, instances)
        if scenario.fingertip_friction is not None:
            _set_fingertip_friction(plant, scene_graph, instances["hand"], scenario.fingertip_friction)
        self.cell = _lay_out(scenario, plant, scene_graph, instances)
        self.cell.camera = _add_camera(builder, plant, scene_graph, self.cell)
        self._wire(builder, plant, scene_graph)
        if meshcat is not None:
            from pydrake.visualization import ApplyVisualizationConfig

            ApplyVisualizationConfig(scenario.visualization, builder, meshcat=meshcat)
        builder.BuildInto(self)
        self.set_name(f"drakegrasp_station_{scenario.part}")

    def _wire(self, builder, plant, scene_graph) -> None:
        cell = self.cell
        step = plant.time_step()
        models = (("puma", cell.arm, cell.q_arm), ("hand", cell.hand, cell.q_hand))
        gravity = builder.AddSystem(GravityCompensation(plant, [m for _, m, _ in models]))
        gravity.set_name("gravity_compensation")
        builder.Connect(plant.get_state_output_port(), gravity.get_input_port())
        for i, (name, model, q0) in enumerate(models):
            interpolator = builder.AddSystem(StateInterpolatorWithDiscreteDerivative(len(q0), step, True))
            interpolator.set_name(f"{name}.desired_state")
            builder.Connect(interpolator.get_output_port(), plant.get_desired_state_input_port(model))
            builder.Connect(gravity.get_output_port(i), plant.get_actuation_input_port(model))
            builder.ExportInput(interpolator.get_input_port(), f"{name}.position")
            builder.ExportOutput(plant.get_state_output_port(model), f"{name}.state_estimated")
        camera = cell.camera
        k = cell.scenario.supersampling
        if k > 1:
            color = builder.AddSystem(SupersampledColor(camera.default_color_render_camera(),
                                                        camera.default_parent_frame_id(), camera.default_X_PB(), k))
            color.set_name("palm_camera.supersampling")
            builder.Connect(camera.color_image_output_port(), color.GetInputPort("rgb_image"))
            builder.Connect(scene_graph.get_query_output_port(), color.GetInputPort("query_object"))
            rgb = color.GetOutputPort("rgb_image")
        else:
            rgb = camera.color_image_output_port()
        depth = camera.depth_image_32F_output_port()
        name = cell.scenario.palm_camera.name
        builder.ExportOutput(rgb, f"{name}.rgb_image")
        builder.ExportOutput(depth, f"{name}.depth_image")
        builder.ExportInput(plant.get_applied_spatial_force_input_port(), "applied_spatial_force")
        builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
        builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
        builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")

    def hold_defaults(self, context) -> None:
        """Fix the position inputs at the default posture (the first image's) in a station context."""
        self.GetInputPort("puma.position").FixValue(context, self.cell.q_arm)
        self.GetInputPort("hand.position").FixValue(context, self.cell.q_hand)

    def plant_context(self, context):
        """The plant's context inside this station's context, or inside a root context that holds it."""
        try:
            return self.GetSubsystemContext(self.cell.plant, context)
        except RuntimeError:
            return self.cell.plant.GetMyContextFromRoot(context)


def make_station(scenario: Scenario, meshcat=None) -> Station:
    """The station of ``scenario`` (a Diagram; see :class:`Station`). With a ``meshcat``, the
    scenario's visualization config draws the cell there."""
    return Station(scenario, meshcat)


def _instances(plant, part: str) -> dict:
    names = {"table": package.TABLE_MODEL, "arm": package.ARM_MODEL, "hand": package.HAND_MODEL, "part": part}
    out = {}
    for key, name in names.items():
        if not plant.HasModelInstanceNamed(name):
            raise ModelFileError(f"the cell's directives add no model instance named {name!r} (the {key})")
        out[key] = plant.GetModelInstanceByName(name)
    return out


def _set_fingertip_friction(plant, scene_graph, hand_instance, mu: float) -> None:
    """Replace the Coulomb friction (static and dynamic ``mu``) of every fingertip's collision
    geometry in the scene graph's model (the plant reads friction from the geometries'
    proximity properties when it computes contact)."""
    from pydrake.geometry import ProximityProperties, RoleAssign
    from pydrake.multibody.plant import CoulombFriction

    inspector = scene_graph.model_inspector()
    for i in range(1, hand.N_FINGERS + 1):
        for geometry in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", hand_instance)):
            properties = ProximityProperties(inspector.GetProximityProperties(geometry))
            properties.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu, mu))
            scene_graph.AssignRole(plant.get_source_id(), geometry, properties, RoleAssign.kReplace)


def _register_fingertip_contact(plant, scene_graph, part_instance, scenario: Scenario) -> None:
    """Give the part its fingertip contact mesh (:mod:`drakegrasp.cell.contact_mesh`, at the
    scenario's ``fingertip_contact_cell``), with the contact properties of the model file's mesh."""
    from pydrake.geometry import ProximityProperties
    from pydrake.math import RigidTransform as Pose

    from drakegrasp.cell.contact_mesh import FINGERTIP_CONTACT_GEOMETRY, drake_mesh

    body = plant.GetBodyByName(package.PART_BODY, part_instance)
    inspector = scene_graph.model_inspector()
    full = [g for g in plant.GetCollisionGeometriesForBody(body)
            if inspector.GetName(g).endswith(package.PART_MESH_COLLISION)]
    if len(full) != 1:
        raise ModelFileError(f"part {scenario.part!r}: its model has no collision geometry named "
                             f"{package.PART_MESH_COLLISION!r} for the fingertips")
    properties = ProximityProperties(inspector.GetProximityProperties(full[0]))
    plant.RegisterCollisionGeometry(body, Pose(), drake_mesh(scenario.part, scenario.fingertip_contact_cell),
                                    FINGERTIP_CONTACT_GEOMETRY, properties)


def _filter_collisions(plant, scene_graph, instances) -> None:
    """Keep the part's collision geometries to their partners, and the hand's carriages apart.

    The part's full mesh meets the fingertips (and the palm), never the table; its coarse foot
    meets the table only (modelgen/part_sdf.py says why). Where the part has a fingertip contact
    mesh (:mod:`drakegrasp.cell.contact_mesh`), that mesh alone meets the fingertips, and the
    full mesh the palm and carriages. The palm and the finger carriages meet
    the part and the table, not the hand itself (the slides overlap by design, and a retracted
    fingertip reaches up into the carriages' layer); the fingertips still meet each other.
    """
    from drakegrasp.cell.contact_mesh import FINGERTIP_CONTACT_GEOMETRY

    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

    inspector = scene_graph.model_inspector()

    def geometries(model, keep=lambda name: True):
        ids = []
        for index in plant.GetBodyIndices(model):
            ids += [g for g in plant.GetCollisionGeometriesForBody(plant.get_body(index))
                    if keep(inspector.GetName(g))]
        return GeometrySet(ids)

    part_mesh = geometries(instances["part"], lambda n: n.endswith(package.PART_MESH_COLLISION))
    part_foot = geometries(instances["part"], lambda n: n.endswith(package.PART_FOOT_COLLISION))
    slides = GeometrySet([g for index in plant.GetBodyIndices(instances["hand"])
                          if "finger" not in plant.get_body(index).name() or "carriage" in plant.get_body(index).name()
                          for g in plant.GetCollisionGeometriesForBody(plant.get_body(index))])
    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration()
                  .ExcludeBetween(part_mesh, geometries(instances["table"]))
                  .ExcludeBetween(part_foot, geometries(instances["hand"]))
                  .ExcludeBetween(slides, geometries(instances["hand"])))
    contact = [g for index in plant.GetBodyIndices(instances["part"])
               for g in plant.GetCollisionGeometriesForBody(plant.get_body(index))
               if inspector.GetName(g).endswith(FINGERTIP_CONTACT_GEOMETRY)]
    if contact:
        tips = GeometrySet([g for i in range(1, hand.N_FINGERS + 1) for g in
                            plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", instances["hand"]))])
        manager.Apply(CollisionFilterDeclaration()
                      .ExcludeBetween(part_mesh, tips)
                      .ExcludeBetween(GeometrySet(contact), geometries(instances["table"]))
                      .ExcludeBetween(GeometrySet(contact), slides))


def _actuators(plant, model) -> list:
    """The joint actuators of ``model`` in actuator order (also before Finalize, when the plant's
    per-instance index lists are still empty)."""
    from pydrake.multibody.tree import JointActuatorIndex

    return [a for a in (plant.get_joint_actuator(JointActuatorIndex(i)) for i in range(plant.num_actuators()))
            if a.model_instance() == model]


def _set_servo_gains(plant, scenario: Scenario, instances) -> None:
    """The scenario's servo gains on the arm's and the hand's actuators (before Finalize)."""
    from pydrake.multibody.tree import PdControllerGains

    for actuator, gains in zip(_actuators(plant, instances["arm"]), scenario.arm_servos):
        actuator.set_controller_gains(PdControllerGains(p=gains.p, d=gains.d))
    for actuator in _actuators(plant, instances["hand"]):
        actuator.set_controller_gains(PdControllerGains(p=scenario.finger_servo.p, d=scenario.finger_servo.d))


def _check_position_controlled(plant, models) -> None:
    """Every actuator of the arm and the hand carries in-plant PD gains (from its model file)."""
    for model in models:
        actuators = _actuators(plant, model)
        if not actuators:
            raise ModelFileError(f"model {plant.GetModelInstanceName(model)!r} has no actuators")
        for actuator in actuators:
            if not actuator.has_controller():
                raise ModelFileError(f"actuator {actuator.name()} has no drake:controller_gains")


def _lay_out(scenario: Scenario, plant, scene_graph, instances) -> CellLayout:
    """Default positions: parked fingers, the part posed on the table, the first image's arm posture."""
    example = get_example(scenario.part)
    fingertip = scenario.fingertip or default_fingertip(scenario.part)
    p_HF = np.array([(x, y, hand.FINGER_HOMES[i][2]) for i, (x, y) in enumerate(hand.PARKED_XY)])
    q_hand = hand.fingertip_joint_positions(p_HF)
    for name, q in zip(hand.hand_joint_names(), q_hand):
        plant.GetJointByName(name, instances["hand"]).set_default_translation(float(q))

    x0, y0, x1, y1 = example.shape.bounds()
    diagonal = math.hypot(x1 - x0, y1 - y0)
    x, y, yaw = part_pose(scenario.pose, scenario.seed, scenario.camera_xy, diagonal,
                          (0.5 * (x0 + x1), 0.5 * (y0 + y1)), RANDOM_XY_FRACTION, RANDOM_YAW_RANGE)
    X_TP = RigidTransform(RollPitchYaw(0, 0, yaw), [x, y, 0.0])
    part_body = plant.GetBodyByName(package.PART_BODY, instances["part"])
    context = plant.CreateDefaultContext()
    table_frame = plant.GetFrameByName(package.TABLE_TOP_FRAME, instances["table"])
    X_WT = table_frame.CalcPoseInWorld(context)
    plant.SetDefaultFloatingBaseBodyPose(part_body, X_WT @ X_TP)

    outline_P = np.asarray(example.shape.polygon(OUTLINE_CHORD_ERROR_FRACTION).exterior.coords)
    corners_T = outline_P @ X_TP.rotation().matrix()[:2, :2].T + X_TP.translation()[:2]
    camera = scenario.palm_camera
    fov_y = 2.0 * math.atan(0.5 * camera.height / camera.focal_y())
    height = first_image_height(scenario.camera_height, scenario.camera_xy, fov_y, camera.width / camera.height,
                                diagonal, example.height, hand.RETRACTED_TIP_BELOW_CAMERA,
                                is_real_part(scenario.part), corners_T, scenario.part)
    X_TC, q_arm = _first_image_posture(plant, context, scenario, height, instances, table_frame)
    planner_radius = grasp_settings(scenario.part, fingertip).finger_radius
    return CellLayout(scenario, plant, scene_graph, None, instances["arm"], instances["hand"], instances["table"],
                      instances["part"], part_body, fingertip, FINGERTIP_RADIUS[fingertip], planner_radius,
                      example.height, X_TP, X_TC, q_arm, q_hand)


def _first_image_posture(plant, context, scenario: Scenario, height: float, instances, table_frame):
    """X_TC for the first image and the arm posture (set as the arm's default) that realizes it.

    A height the user chose is kept or refused; an automatic one may rise to the next height the
    arm reaches (the part then looks smaller).
    """
    arm, hand_model = instances["arm"], instances["hand"]
    arm_joints = [plant.GetJointByName(n, arm) for n in puma.ARM_JOINTS]
    frames = (table_frame, plant.GetFrameByName(puma.ARM_LINKS[0], arm),
              plant.GetFrameByName(puma.ARM_LINKS[-1], arm), plant.GetFrameByName(hand.CAMERA_FRAME, hand_model))
    heights = [height]
    if scenario.camera_height is None:
        heights += [h for h in FALLBACK_CAMERA_HEIGHTS if h > height]
    for attempt, height in enumerate(heights):
        X_TC = RigidTransform(RotationMatrix.MakeXRotation(math.pi),
                              [scenario.camera_xy[0], scenario.camera_xy[1], height])
        try:
            q_arm = solve_arm_ik(plant, context, *frames, X_TC)
            break
        except DrakeGraspError:
            if attempt == len(heights) - 1:
                raise
    for joint, q in zip(arm_joints, q_arm):
        joint.set_default_angle(float(q))
    return X_TC, q_arm


def render_lights() -> list:
    """The renderer's lights (see LIGHT_ELEVATION)."""
    from pydrake.geometry import LightParameter

    lights = [LightParameter(type="directional", frame="camera", direction=[0.0, 0.0, 1.0],
                             intensity=LIGHT_INTENSITY)]
    c, z = math.cos(LIGHT_ELEVATION), -math.sin(LIGHT_ELEVATION)
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        lights.append(LightParameter(type="directional", frame="world", direction=[c * dx, c * dy, z],
                                     intensity=LIGHT_INTENSITY))
    return lights


def _add_camera(builder, plant, scene_graph, cell: CellLayout):
    """The palm camera: an RgbdSensor at the scenario's ``palm_camera`` config, rendering colour
    and depth with one sample per pixel; the station's colour output supersamples it k x k
    (k = supersampling) where that can change a pixel (:class:`SupersampledColor`; part1's first
    image 1.5 to 1.6 times faster than the whole view at k = 3, ``drakegrasp bench --scene-planning``).
    The vision reads depth at pixel centres only (rendering it k x k finer cost 1.6 s at k = 3)."""
    from pydrake.geometry import RenderEngineVtkParams

    config = _render_config(cell.scenario, supersampling=1)
    if not scene_graph.HasRenderer(config.renderer_name):
        params = config.renderer_class if isinstance(config.renderer_class, RenderEngineVtkParams) \
            else RenderEngineVtkParams()
        if not params.lights:
            params.lights = render_lights()
        params.default_clear_color = [config.background.r(), config.background.g(), config.background.b()]
        scene_graph.AddRenderer(config.renderer_name, MakeRenderEngineVtk(params))
    base = config.X_PB.base_frame or f"{package.HAND_MODEL}::{hand.CAMERA_FRAME}"
    frame = _frame(plant, base)
    X_PB = frame.GetFixedPoseInBodyFrame() @ config.X_PB.GetDeterministicValue()
    color, depth = config.MakeCameras()
    sensor = builder.AddSystem(RgbdSensor(parent_id=plant.GetBodyFrameIdOrThrow(frame.body().index()),
                                          X_PB=X_PB, color_camera=color, depth_camera=depth))
    sensor.set_name(config.name)
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def _render_config(scenario: Scenario, supersampling: int | None = None):
    """The camera config at the rendered resolution (k times the image's, same field of view)."""
    import copy

    config = copy.deepcopy(scenario.palm_camera)
    k = scenario.supersampling if supersampling is None else supersampling
    fx, fy = config.focal_x(), config.focal_y()
    config.width, config.height = k * config.width, k * config.height
    from pydrake.systems.sensors import CameraConfig

    config.focal = CameraConfig.FocalLength(x=k * fx, y=k * fy)
    if config.center_x is not None:
        config.center_x = k * config.center_x + (k - 1) / 2
    if config.center_y is not None:
        config.center_y = k * config.center_y + (k - 1) / 2
    return config


def _frame(plant, scoped_name: str):
    model, _, name = scoped_name.rpartition("::")
    if model and not plant.HasModelInstanceNamed(model):
        raise ModelFileError(f"palm_camera X_PB.base_frame {scoped_name!r}: no model instance {model!r}")
    instance = plant.GetModelInstanceByName(model) if model else None
    if (instance is not None and not plant.HasFrameNamed(name, instance)) or \
            (instance is None and not plant.HasFrameNamed(name)):
        raise ModelFileError(f"palm_camera X_PB.base_frame {scoped_name!r}: no such frame")
    return plant.GetFrameByName(name, instance) if instance is not None else plant.GetFrameByName(name)
