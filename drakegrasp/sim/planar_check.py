"""The planar check: does a grasp hold the part when the fingers squeeze and the part is pushed?

It tests the planner's second-order verdict itself, in a MultibodyPlant of its own (discrete,
solved by SAP in its own approximation, a linear Kelvin-Voigt contact with a relaxation time;
hydroelastic contact, no table, no gravity in the plane):

- the part on a ``PlanarJoint`` (x, y, yaw) to the world, its true non-convex shape a rigid
  hydroelastic mesh: a catalog part at its own size loads ``models/parts/<name>.sdf`` (only its
  ``collision`` mesh meets the fingertips); any other shape (scaled, from an image, made in
  Python) gets its prism mesh built in memory (``drakegrasp.geometry.mesh``, Drake's
  ``InMemoryMesh``: no file is written). Mass properties from the mesh and a density;
- one frictionless compliant-hydroelastic cylinder of the planner's finger radius per finger,
  each on two prismatic joints (x, y) from the world held by in-plant PD servos (SAP treats
  them implicitly, so a stiff servo costs no stability), commanded from its grasp point g into
  the part by its preload's depth (:class:`GripCommand`);
- a settling phase (the preload ramps up, no load), then the disturbances of
  :func:`drakegrasp.sim.disturbance.disturbance_schedule`, each ramped, held and released,
  applied by a :class:`~drakegrasp.sim.disturbance.DisturbanceSource`.

Loads are sized from the part: force m a, torque m a r_g (r_g its radius of gyration), and the
time unit is T0 = sqrt(r_g / a); see :class:`~drakegrasp.verification.planar_params.PlanarCheckParams`.
:meth:`PlanarCheck.check` returns a :class:`~drakegrasp.verification.verdict.PlanarVerdict`;
"the part escaped" is a verdict, not an exception. A PlanarCheck is built once per part and
fingertip and checks any number of grasps (the plant lives in the diagram, the grasp in the
context).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import (AddCompliantHydroelasticProperties, AddContactMaterial, AddRigidHydroelasticProperties,
                              CollisionFilterDeclaration, Cylinder, GeometrySet, InMemoryMesh, Mesh,
                              MeshcatVisualizer, MeshcatVisualizerParams, ProximityProperties, Rgba, Role)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import (FixedOffsetFrame, PdControllerGains, PlanarJoint, PrismaticJoint,
                                    RotationalInertia, SpatialInertia, UnitInertia)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from drakegrasp.catalog import CATALOG, PARTS, get_example
from drakegrasp.catalog.bodies import EXAMPLE_DENSITY, part_prisms
from drakegrasp.catalog.parts import BODY_CHORD_ERROR_FRACTION, prisms_of
from drakegrasp.errors import InvalidParameterError
from drakegrasp.geometry.mesh import MassProperties, mesh_mass_properties, obj_text, prisms_mesh
from drakegrasp.hardware import package
from drakegrasp.sim.disturbance import DisturbanceSource, disturbance_schedule
from drakegrasp.verification.planar_params import PART_FRICTION, PlanarCheckParams
from drakegrasp.verification.verdict import (MOBILE, DisturbanceMetrics, GraspGeometry, LoadScales, NotSimulated,
                                             PlanarVerdict, SettleMetrics, judge)

#: The part's collision geometry that meets the fingertips in a catalog part's SDF (its other
#: collision geometry, the coarse foot, is for the table).
PART_MESH_COLLISION = "collision"
#: Least preload of a finger, as a fraction of the mean, where the normals do not balance.
MIN_PRELOAD_FRACTION = 0.1
#: Frames per second (of simulated time) of a check's Meshcat recording; the visualizer
#: publishes at the same rate.
RECORDING_FRAMES_PER_SECOND = 64.0
#: How a check given a Meshcat draws its diagram: the collision geometry only (the part's true
#: shape that meets the fingertips, and the fingertips; no visual meshes, which would only make a
#: recording larger), shown from the start, at the recording's rate, under this Meshcat path.
RECORDING_VISUALIZER = MeshcatVisualizerParams(publish_period=1.0 / RECORDING_FRAMES_PER_SECOND,
                                               role=Role.kProximity, prefix="planar_check",
                                               default_color=Rgba(0.75, 0.75, 0.78, 1.0), visible_by_default=True)


@dataclass(frozen=True)
class PartBody:
    """The part's 3D body for the check: from the catalog's SDF (``sdf_url``) or an in-memory OBJ
    (``obj``), its mass properties in P, the height range (m) its sides span, and the height of the
    side a fingertip meets (the sheet thickness of a sheet part)."""

    name: str
    sdf_url: Optional[str]
    obj: Optional[str]
    mass_properties: MassProperties
    density: float
    z_range: tuple[float, float]
    side_height: float

    @property
    def source(self) -> str:
        return "catalog model" if self.sdf_url else "prism mesh built in memory"


def part_body(model=None, example=None, params: Optional[PlanarCheckParams] = None) -> PartBody:
    """The body of a built-in ``example`` (an :class:`~drakegrasp.catalog.Example`, scaled or
    not: the catalog's 3D build), else of ``model``'s material polygon (or a non-catalog
    example's shape) extruded to ``params.part_height`` (m) (the example's own height); a
    ``params.density`` (kg/m^3) overrides the catalog's."""
    params = params or PlanarCheckParams()
    k = _catalog_scale(example)
    if k is not None:
        prisms, catalog_density = part_prisms(example.name)
        rho = params.density or catalog_density
        mesh = prisms_mesh(prisms, scale=k)
        spec = PARTS.get(example.name)
        side = spec.thickness * k if spec is not None and spec.kind == "sheet" else example.height
        z = (float(mesh.vertices[:, 2].min()), float(mesh.vertices[:, 2].max()))
        sdf, obj = (package.url(package.part_sdf_path(example.name)), None) if k == 1.0 else \
            (None, obj_text(mesh, example.name))
        return PartBody(example.name, sdf, obj, mesh_mass_properties(mesh, rho), rho, z, side)
    if example is not None:
        polygon, name, h = example.shape.polygon(BODY_CHORD_ERROR_FRACTION), example.name, example.height
    elif model is not None:
        polygon, name, h = model.material, "part", params.part_height
    else:
        raise InvalidParameterError("part_body needs an example or an edge model")
    rho = params.density or EXAMPLE_DENSITY
    mesh = prisms_mesh(prisms_of(polygon, 0.0, h))
    return PartBody(name, None, obj_text(mesh, name), mesh_mass_properties(mesh, rho), rho, (0.0, h), h)


def _catalog_scale(example) -> Optional[float]:
    """The scale k at which ``example`` is the catalog's shape of its name, or None."""
    if example is None or example.name not in CATALOG:
        return None
    base = get_example(example.name)
    if base.shape == example.shape:
        return 1.0
    k = float(f"{example.spacing / base.spacing:.12g}")
    return k if get_example(example.name, scale=k).shape == example.shape else None


def preload_fractions(grasp: GraspGeometry, length: float) -> tuple[np.ndarray, float]:
    """Each finger's share of the preload (mean 1) and how far the push forces -f_i n_i miss
    balancing (|net wrench| / sum f, moments over ``length`` m). Three fingers whose pushes
    positively span the plane squeeze with the forces that balance as forces (f_i proportional
    to n_{i+1} x n_{i+2}: only the moment is left for the part's settling to balance), as the
    planner's settled model (:mod:`drakegrasp.planning.settling`) squeezes; other grasps with the
    least-squares equilibrium. Every finger gets at least MIN_PRELOAD_FRACTION."""
    from scipy.optimize import lsq_linear

    c, nrm = np.asarray(grasp.contacts), np.asarray(grasp.normals)
    centre = c.mean(axis=0)
    moments = ((c[:, 0] - centre[0]) * nrm[:, 1] - (c[:, 1] - centre[1]) * nrm[:, 0]) / length
    W = np.vstack([nrm[:, 0], nrm[:, 1], moments])
    n = len(c)
    if n == 3:
        F = np.array([nrm[(i + 1) % 3, 0] * nrm[(i + 2) % 3, 1] - nrm[(i + 1) % 3, 1] * nrm[(i + 2) % 3, 0]
                      for i in range(3)])
        if np.all(F > 0) or np.all(F < 0):
            f = np.maximum(F / F.mean(), MIN_PRELOAD_FRACTION)
            f /= f.mean()
            return f, float(np.linalg.norm(W @ f) / f.sum())
    reg = 1e-3
    A = np.vstack([W, math.sqrt(reg) * np.eye(n)])
    b = np.concatenate([np.zeros(3), math.sqrt(reg) * np.ones(n)])
    f = lsq_linear(A, b, bounds=(MIN_PRELOAD_FRACTION * 0.5, np.inf)).x
    f = np.maximum(f / f.mean(), MIN_PRELOAD_FRACTION)
    f /= f.mean()
    return f, float(np.linalg.norm(W @ f) / f.sum())


class GripCommand(LeafSystem):
    """Desired state of the finger servos: each finger from its grasp point g_i into the part by
    its depth d_i along -n_i, the depth ramping smoothly from 0 over ``ramp`` (s).

    The grasp is a numeric parameter of the context ([g (2n), depth vector (2n)]), so one
    diagram serves any grasp. Output ``desired_state`` [x0, y0, x1, y1, ..., and their rates].
    """

    def __init__(self, n_fingers: int, ramp: float):
        super().__init__()
        self._n, self._ramp = n_fingers, ramp
        self.DeclareNumericParameter(BasicVector(np.zeros(4 * n_fingers)))
        self.DeclareVectorOutputPort("desired_state", 4 * n_fingers, self._calc)

    def set_grasp(self, context, grasp_points, depth_vectors) -> None:
        """Store g (n x 2, m) and the depth vectors d_i n_i (n x 2, m) in this system's context."""
        value = np.concatenate([np.asarray(grasp_points, float).reshape(-1),
                                np.asarray(depth_vectors, float).reshape(-1)])
        context.get_mutable_numeric_parameter(0).SetFromVector(value)

    def _calc(self, context, output) -> None:
        p = context.get_numeric_parameter(0).get_value()
        g, d = p[:2 * self._n], p[2 * self._n:]
        s = min(max(context.get_time() / self._ramp, 0.0), 1.0)
        level, rate = s * s * (3 - 2 * s), (6 * s * (1 - s) / self._ramp if s < 1.0 else 0.0)
        output.SetFromVector(np.concatenate([g - level * d, -rate * d]))


class PlanarCheck:
    """The planar check of one part with ``n_fingers`` fingertips of radius ``finger_radius`` (m).

    ``meshcat`` (optional, a ``pydrake.geometry.Meshcat``): draw the diagram there
    (:data:`RECORDING_VISUALIZER`) and record each check; without it the diagram has no
    visualizer at all."""

    def __init__(self, body: PartBody, finger_radius: float, n_fingers: int = 3,
                 params: Optional[PlanarCheckParams] = None, meshcat=None):
        t0 = time.perf_counter()
        self.body, self.finger_radius, self.n_fingers = body, float(finger_radius), int(n_fingers)
        self.meshcat = meshcat
        self.params = p = params or PlanarCheckParams()
        mp = body.mass_properties
        self.mass = mp.mass
        self.inertia_zz = float(mp.I_SScm_P[2, 2])
        self.radius_of_gyration = math.sqrt(self.inertia_zz / self.mass)
        self.force = self.mass * p.disturbance_acceleration
        self.torque = self.force * self.radius_of_gyration
        self.time_unit = math.sqrt(self.radius_of_gyration / p.disturbance_acceleration)
        self.time_step = p.time_step * self.time_unit
        self.mean_preload = p.grip_ratio * self.force
        R = self.finger_radius
        flat = body.side_height * (4.0 / 3.0) * math.sqrt(2.0 / R)  # F = E flat delta^1.5 on a flat side
        if p.hydroelastic_modulus is None:
            self.modulus = self.mean_preload / (flat * (p.preload_penetration * R) ** 1.5)
        else:
            self.modulus = p.hydroelastic_modulus
        self.preload_depth = (self.mean_preload / (self.modulus * flat)) ** (2.0 / 3.0)
        self.servo_stiffness = p.servo_stiffness or self.mean_preload / (p.servo_deflection * R)
        self.finger_mass = p.finger_mass_ratio * self.mass
        T = self.time_unit
        self.settle_end = p.settle_time * T
        self.schedule = disturbance_schedule(self.settle_end, self.force, self.torque, p.n_force_directions,
                                             p.load_ramp * T, p.load_hold * T, p.rest_time * T)
        self._fallbacks: list[PlanarCheck] = []
        self._build()
        self.build_time_s = time.perf_counter() - t0

    def _build(self) -> None:
        p, body, R = self.params, self.body, self.finger_radius
        builder = DiagramBuilder()
        config = MultibodyPlantConfig(time_step=self.time_step, contact_model="hydroelastic",
                                      discrete_contact_approximation=p.contact_approximation,
                                      sap_near_rigid_threshold=p.near_rigid_threshold)
        plant, scene_graph = AddMultibodyPlant(config, builder)
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
        part = self._add_part(plant, scene_graph)
        mp = body.mass_properties
        T = self.time_unit
        # The joint's frames are at the centre of mass (F on the world where the planned pose puts
        # it), so that q = 0 is the planned pose and its damping acts on the centre of mass's motion
        # and the rotation about it: every rigid motion of the part then decays at part_damping / T0.
        c = np.array([mp.p_PScm[0], mp.p_PScm[1], 0.0])
        com = plant.AddFrame(FixedOffsetFrame("part_com", part.body_frame(), RigidTransform(c)))
        planned = plant.AddFrame(FixedOffsetFrame("planned_com", plant.world_frame(), RigidTransform(c)))
        joint = plant.AddJoint(PlanarJoint("part_in_plane", planned, com,
                                           damping=[p.part_damping * self.mass / T] * 2
                                           + [p.part_damping * self.inertia_zz / T]))
        fingers = plant.AddModelInstance("fingertips")
        z0, z1 = body.z_range
        length = (z1 - z0) + 2.0 * R
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(p.fingertip_resolution * R, self.modulus, props)
        mu = p.fingertip_friction
        AddContactMaterial(dissipation=p.hunt_crossley_dissipation, friction=CoulombFriction(mu, mu),
                           properties=props)
        props.AddProperty("material", "relaxation_time", p.contact_relaxation_time * self.time_unit)
        m_f = self.finger_mass
        tip_ids = []
        for i in range(self.n_fingers):
            carriage = plant.AddRigidBody(f"finger{i}_carriage", fingers,
                                          SpatialInertia(m_f, np.zeros(3), UnitInertia.SolidSphere(R)))
            tip = plant.AddRigidBody(f"finger{i}_tip", fingers,
                                     SpatialInertia.SolidCylinderWithMass(m_f, R, length, [0.0, 0.0, 1.0]))
            axes = (plant.AddJoint(PrismaticJoint(f"finger{i}_x", plant.world_frame(), carriage.body_frame(),
                                                  [1.0, 0.0, 0.0])),
                    plant.AddJoint(PrismaticJoint(f"finger{i}_y", carriage.body_frame(), tip.body_frame(),
                                                  [0.0, 1.0, 0.0])))
            for axis, moving in zip(axes, (2.0 * m_f, m_f)):
                actuator = plant.AddJointActuator(f"{axis.name()}_servo", axis)
                kd = 2.0 * p.servo_damping_ratio * math.sqrt(self.servo_stiffness * moving)
                actuator.set_controller_gains(PdControllerGains(p=self.servo_stiffness, d=kd))
            tip_ids.append(plant.RegisterCollisionGeometry(tip, RigidTransform([0.0, 0.0, 0.5 * (z0 + z1)]),
                                                           Cylinder(R, length), f"finger{i}_tip", props))
        plant.Finalize()
        manager = scene_graph.collision_filter_manager()
        manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(tip_ids)))
        others = [g for g in plant.GetCollisionGeometriesForBody(part) if g not in self._part_geometry]
        if others:
            manager.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(others), GeometrySet(tip_ids)))
        disturbance = builder.AddSystem(DisturbanceSource(part.index(), mp.p_PScm, self.schedule))
        disturbance.set_name("disturbance")
        builder.Connect(disturbance.get_output_port(), plant.get_applied_spatial_force_input_port())
        grip = builder.AddSystem(GripCommand(self.n_fingers, self.settle_end / 3.0))
        grip.set_name("grip_command")
        builder.Connect(grip.get_output_port(), plant.get_desired_state_input_port(fingers))
        if self.meshcat is not None:
            MeshcatVisualizer.AddToBuilder(builder, scene_graph, self.meshcat, RECORDING_VISUALIZER)
        self.diagram = builder.Build()
        self.plant, self.scene_graph, self.part, self.joint = plant, scene_graph, part, joint
        self.fingers, self.grip, self.disturbance = fingers, grip, disturbance
        self._tip_index = {gid: i for i, gid in enumerate(tip_ids)}

    def _add_part(self, plant, scene_graph):
        body = self.body
        if body.sdf_url:
            parser = Parser(plant)
            parser.package_map().AddPackageXml(str(package.package_xml_path()))
            instance, = parser.AddModels(url=body.sdf_url)
            part = plant.GetBodyByName(package.PART_BODY, instance)
            inspector = scene_graph.model_inspector()
            ids = plant.GetCollisionGeometriesForBody(part)
            self._part_geometry = [g for g in ids if inspector.GetName(g).split("::")[-1] == PART_MESH_COLLISION]
            self._part_geometry = self._part_geometry or ids
            return part
        instance = plant.AddModelInstance(body.name)
        mp = body.mass_properties
        part = plant.AddRigidBody(package.PART_BODY, instance, SpatialInertia.MakeFromCentralInertia(
            mp.mass, mp.p_PScm, _rotational_inertia(mp.I_SScm_P)))
        props = ProximityProperties()
        AddRigidHydroelasticProperties(props)
        AddContactMaterial(friction=CoulombFriction(PART_FRICTION, PART_FRICTION), properties=props)
        mesh = Mesh(InMemoryMesh(mesh_file=MemoryFile(body.obj, ".obj", f"{body.name}.obj")))
        self._part_geometry = [plant.RegisterCollisionGeometry(part, RigidTransform(), mesh, PART_MESH_COLLISION,
                                                               props)]
        return part

    # --- one grasp --------------------------------------------------------------------------

    def check(self, grasp: GraspGeometry) -> PlanarVerdict:
        """Simulate ``grasp`` (in the model's frame, which is the world's here) and judge it.

        Where SAP fails to converge, the grasp is simulated again with the parameters'
        ``fallback_approximation``, then at the time step divided by ``retry_step_divisor`` (each a
        plant of its own, built on first need); the verdict says which contact model and step it
        comes from. Raises :class:`NotSimulated` if every try fails. A check built with a ``meshcat`` also records the simulation there (replacing
        any earlier recording) and publishes it, so that ``meshcat.StaticHtml()`` holds it."""
        if self.meshcat is None:
            return self._simulate(grasp)
        self.meshcat.DeleteRecording()
        self.meshcat.StartRecording(RECORDING_FRAMES_PER_SECOND, set_visualizations_while_recording=False)
        try:
            return self._simulate(grasp)
        finally:
            self.meshcat.StopRecording()
            self.meshcat.PublishRecording()

    def _simulate(self, grasp: GraspGeometry) -> PlanarVerdict:
        t_wall, t_cpu = time.perf_counter(), time.process_time()
        failures = []
        for attempt in self._attempts():
            try:
                verdict = attempt._check(grasp, t_wall, t_cpu)
            except RuntimeError as error:
                if "failed to converge" not in str(error):
                    raise
                failures.append(f"{attempt.params.contact_approximation} at {attempt.params.time_step:g} T0: "
                                f"{str(error).splitlines()[0]}")
                continue
            return replace(verdict, wall_time_s=time.perf_counter() - t_wall, cpu_time_s=time.process_time() - t_cpu)
        raise NotSimulated(f"the contact simulation of {self.body.name} did not converge ({'; '.join(failures)})")

    def _attempts(self):
        """This check, then (built on first need) the fallback contact model's and the smaller step's."""
        yield self
        p = self.params
        tries = []
        if p.fallback_approximation not in (None, p.contact_approximation):
            tries.append(replace(p, contact_approximation=p.fallback_approximation))
        if p.retry_step_divisor > 1:
            tries.append(replace(p, time_step=p.time_step / p.retry_step_divisor))
        for k, params in enumerate(tries):
            if k == len(self._fallbacks):
                self._fallbacks.append(PlanarCheck(self.body, self.finger_radius, self.n_fingers,
                                                   replace(params, fallback_approximation=None,
                                                           retry_step_divisor=1), self.meshcat))
            yield self._fallbacks[k]

    def _check(self, grasp: GraspGeometry, t_wall: float, t_cpu: float) -> PlanarVerdict:
        if len(grasp.grasp_points) != self.n_fingers:
            raise InvalidParameterError(f"this check has {self.n_fingers} fingers, the grasp has "
                                        f"{len(grasp.grasp_points)}")
        p = self.params
        shares, residual_eq = preload_fractions(grasp, self.radius_of_gyration)
        preloads = shares * self.mean_preload
        g, n = np.asarray(grasp.grasp_points, float), np.asarray(grasp.normals, float)
        depth = preloads / self.servo_stiffness + self.preload_depth * shares ** (2.0 / 3.0)
        context = self.diagram.CreateDefaultContext()
        plant_context = self.plant.GetMyContextFromRoot(context)
        self.plant.SetPositions(plant_context, self.fingers, g.reshape(-1))
        self.grip.set_grasp(self.grip.GetMyContextFromRoot(context), g, depth[:, None] * n)
        if self.body.sdf_url:  # the model file's inertia is the catalog density's: use the body's own
            self._set_mass(plant_context)
        simulator = Simulator(self.diagram, context)
        simulator.Initialize()
        tracker = _Tracker(self, grasp, plant_context, preloads)
        escaped = tracker.run(simulator, 0.0, self.settle_end, reference=np.zeros(3))
        q_settled = tracker.pose()
        settle = SettleMetrics(*_moved(tracker, np.zeros(3), q_settled), tuple(float(f) for f in tracker.forces()),
                               bool(np.all(tracker.forces() > p.min_contact_force * preloads)))
        disturbances, escaped_during = [], "settling" if escaped else None
        if not escaped:
            for d in self.schedule:
                metrics = tracker.disturb(simulator, d, q_settled)
                disturbances.append(metrics)
                if metrics.escaped:
                    escaped_during = d.name
                    break
        residual = None
        if escaped_during is None:
            t = context.get_time()
            if not tracker.run(simulator, t, t + p.final_rest_time * self.time_unit, q_settled):
                residual = _moved(tracker, q_settled, tracker.pose())
            else:
                escaped_during = "final rest"
        scales = LoadScales(self.mass, self.inertia_zz, self.radius_of_gyration, self.force, self.torque,
                            self.time_unit, self.time_step, tuple(float(f) for f in preloads), self.modulus,
                            self.servo_stiffness, residual_eq)
        verdict, reasons = judge(settle, disturbances, scales, p, n_expected=len(self.schedule),
                                 escaped_settling=escaped, residual=residual)
        if escaped_during == "final rest":
            reasons = reasons + ("escaped after the last release",)
            verdict = MOBILE
        return PlanarVerdict(verdict, reasons, settle, tuple(disturbances), scales,
                             None if residual is None else residual[0], None if residual is None else residual[1],
                             escaped_during, float(context.get_time()), time.perf_counter() - t_wall,
                             p.contact_approximation, time.process_time() - t_cpu)

    def _set_mass(self, plant_context) -> None:
        mp = self.body.mass_properties
        self.part.SetSpatialInertiaInBodyFrame(plant_context, SpatialInertia.MakeFromCentralInertia(
            mp.mass, mp.p_PScm, _rotational_inertia(mp.I_SScm_P)))


def _rotational_inertia(I: np.ndarray) -> RotationalInertia:
    return RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])


def _moved(tracker: "_Tracker", q_from: np.ndarray, q_to: np.ndarray) -> tuple[float, float]:
    """Largest displacement (m) of the tracked points and the rotation (rad) between two poses."""
    return tracker.displacement(q_from, q_to), abs(float(q_to[2] - q_from[2]))


class _Tracker:
    """Steps the simulator and reads the part's pose and each finger's contact force."""

    def __init__(self, check: PlanarCheck, grasp: GraspGeometry, plant_context, preloads: np.ndarray):
        self.check, self.plant_context, self.preloads = check, plant_context, preloads
        self.com = check.body.mass_properties.p_PScm[:2].copy()
        #: The tracked points (contacts and centre of mass) from the centre of mass, in P.
        self.arms = [(float(x), float(y)) for x, y in np.vstack([np.asarray(grasp.contacts, float), self.com])
                     - self.com]
        r_g, p = check.radius_of_gyration, check.params
        self.escape = (p.escape_displacement * r_g, p.escape_rotation)

    def pose(self) -> np.ndarray:
        joint, context = self.check.joint, self.plant_context
        x, y = joint.get_translation(context)
        return np.array([x, y, joint.get_rotation(context)])

    def displacement(self, q_from, q_to) -> float:
        """Largest displacement (m) of the tracked points between two poses q = (x, y, yaw) of the
        centre of mass (from its planned place) and of the part's rotation about it."""
        dc, ds = math.cos(q_to[2]) - math.cos(q_from[2]), math.sin(q_to[2]) - math.sin(q_from[2])
        dx, dy = q_to[0] - q_from[0], q_to[1] - q_from[1]
        return max(math.hypot(dx + dc * px - ds * py, dy + ds * px + dc * py) for px, py in self.arms)

    def forces(self) -> np.ndarray:
        results = self.check.plant.get_contact_results_output_port().Eval(self.plant_context)
        out = np.zeros(self.check.n_fingers)
        index = self.check._tip_index
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            finger = index.get(surface.id_M(), index.get(surface.id_N()))
            if finger is not None:
                out[finger] += np.linalg.norm(info.F_Ac_W().translational())
        return out

    def run(self, simulator, t_start: float, t_end: float, reference: np.ndarray, on_sample=None) -> bool:
        """Advance from t_start to t_end step by step; True (and stop) when the part escapes."""
        dt = self.check.time_step
        steps = max(1, int(round((t_end - t_start) / dt)))
        for k in range(1, steps + 1):
            simulator.AdvanceTo(t_start + (t_end - t_start) * k / steps)
            q = self.pose()
            if on_sample is not None:
                on_sample(simulator.get_context().get_time(), q)
            if self.displacement(reference, q) > self.escape[0] or abs(q[2] - reference[2]) > self.escape[1]:
                return True
        return False

    def disturb(self, simulator, d, q0: np.ndarray) -> DisturbanceMetrics:
        """Run one disturbance (load, hold, release, rest) and measure it from the settled pose q0."""
        peak = [0.0, 0.0]
        least = np.full(self.check.n_fingers, np.inf)

        def sample(t, q):
            peak[0] = max(peak[0], self.displacement(q0, q))
            peak[1] = max(peak[1], abs(q[2] - q0[2]))
            if t <= d.unloaded_at + 1e-12:
                np.minimum(least, self.forces() / self.preloads, out=least)

        escaped = self.run(simulator, d.start, d.released_at, q0, sample)
        q_held = self.pose()
        if not escaped:
            escaped = self.run(simulator, d.released_at, d.end, q0, sample)
        q_end = self.pose()
        if d.kind == "force":
            u = np.array([math.cos(d.direction), math.sin(d.direction)])
            along = float(u @ (q_held[:2] - q0[:2]))
        else:
            along = float(d.direction * (q_held[2] - q0[2]))
        stiffness = d.magnitude / along if along > 0 and not escaped else 0.0
        least = np.where(np.isfinite(least), least, 0.0)
        p = self.check.params
        return DisturbanceMetrics(d.name, d.kind, d.direction, d.magnitude, peak[0], peak[1],
                                  self.displacement(q0, q_end), abs(float(q_end[2] - q0[2])), stiffness,
                                  tuple(float(x) for x in least), bool(np.all(least > p.min_contact_force)),
                                  escaped)
