"""The lifted part in a plant of the hand and the part alone, for the full check's held phases.

Once the cell has lifted the part (:func:`drakegrasp.sim.execute.execute`), what the full check
asks of it (settle, loads, shake) involves the hand and the part only: the table is out of
contact and the arm holds the palm still. :class:`HandPlant` is that plant: the hand's model
with its palm welded to the world at the palm's pose at the hand-off, its nine finger axes on
the cell's PD servos commanded to the grasp, gravity compensated (a constant: the palm does not
turn), and the part a free body with the cell's mass properties and collision geometries (the
same shapes, poses and contact properties, and the same collision filters, read from the cell's
scene graph). The state is handed over as it is: the finger axes' positions and velocities,
the part's pose and its velocity relative to the palm.

The shake moves the palm on a horizontal circle. Here the palm stays welded and the shake is its
inertial load: in the palm's frame, which translates without turning, every body of mass m feels
-m a_WH(t) at its centre of mass (d'Alembert), exactly as if the palm moved. The palm's path is
the cell's (the same waypoints, a smooth spline through them in x and y), its acceleration that
spline's second derivative (:class:`HeldLoads`).

Without the table and the arm the plant's step can be longer than the cell's
(``FullCheckParams.held_time_step``, ``friction_held_time_step``); the plant is also small
enough to copy its state, so that the margins (:mod:`drakegrasp.sim.margins`) can start each
ramp from the settled grasp. It has no visualizer: a Meshcat recording of the full check shows
the cell up to the hand-off. At the cell's own step it gives the cell's motions (part3's worst
creep under the nominal loads 172 um here, 173 um in the cell).
"""

from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, RoleAssign
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlant, ExternallyAppliedSpatialForce, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drakegrasp.cell.station import make_parser
from drakegrasp.hardware import hand, package
from drakegrasp.sim.commands import through
from drakegrasp.sim.disturbance import DisturbanceSource
from drakegrasp.verification.full import FullCheckParams


def shake_offsets(p: FullCheckParams) -> np.ndarray:
    """The palm's shake path: (n + 1) x 2 offsets (m, x and y in T) from where it holds the part,
    at equal times 1 / (f n) apart, n = ``shake_waypoints_per_cycle`` x ``shake_cycles``; the
    radius ramps up over the first half turn and down over the last, and the path ends where it
    began."""
    n = p.shake_waypoints_per_cycle
    total = n * p.shake_cycles
    out = np.zeros((total + 1, 2))
    for k in range(1, total):
        s = k / n  # turns done
        envelope = min(1.0, 2.0 * s, 2.0 * (p.shake_cycles - s))
        theta = 2 * math.pi * s
        out[k] = p.shake_amplitude * envelope * np.array([math.cos(theta), math.sin(theta)])
    return out


class HeldLoads(DisturbanceSource):
    """The part's disturbance schedule (:class:`DisturbanceSource`) and, while a palm motion is
    set, its inertial load on every free body: -m a_WH(t) at the body's centre of mass, with
    a_WH(t) (m/s^2, in W) the palm's translational acceleration."""

    def __init__(self, part_index, p_PoPcm_P, bodies):
        #: (body index, mass kg, p_BoBcm_B m) of every body that is not welded to the palm.
        self._bodies = tuple(bodies)
        self._palm_acceleration: Optional[Callable[[float], np.ndarray]] = None
        super().__init__(part_index, p_PoPcm_P, ())

    def set_palm_acceleration(self, acceleration: Optional[Callable[[float], np.ndarray]]) -> None:
        """``acceleration(t) -> a_WH`` (3,) of the moving palm, or None once it is still."""
        self._palm_acceleration = acceleration

    def _calc(self, context, output) -> None:
        super()._calc(context, output)
        if self._palm_acceleration is None:
            return
        a = np.asarray(self._palm_acceleration(context.get_time()), float)
        forces = list(output.get_value())
        for index, mass, p_BoBcm_B in self._bodies:
            inertial = ExternallyAppliedSpatialForce()
            inertial.body_index = index
            inertial.p_BoBq_B = p_BoBcm_B
            inertial.F_Bq_W = SpatialForce(tau=np.zeros(3), f=-mass * a)
            forces.append(inertial)
        output.set_value(forces)


class HandPlant:
    """The hand holding the part after the lift (see the module docstring), built from a
    :class:`~drakegrasp.sim.execute.HeldPart` at the hand-off. Its ``simulator`` continues from
    the cell's time; ``loads`` is its :class:`HeldLoads`."""

    def __init__(self, held, time_step: float):
        cell = held.station.cell
        self.cell = cell
        cell_plant = cell.plant
        cell_context = cell_plant.GetMyContextFromRoot(held.simulator.get_context())
        cell_palm = cell_plant.GetBodyByName(hand.PALM_BODY, cell.hand)
        X_WH = cell_plant.EvalBodyPoseInWorld(cell_context, cell_palm)
        self.X_WH = X_WH

        builder = DiagramBuilder()
        config = MultibodyPlantConfig(time_step=time_step,
                                      discrete_contact_approximation=cell.scenario.plant_config.
                                      discrete_contact_approximation,
                                      contact_model=cell.scenario.plant_config.contact_model)
        plant, scene_graph = AddMultibodyPlant(config, builder)
        self.plant, self.scene_graph = plant, scene_graph
        self.hand = make_parser(plant).AddModels(url=package.url(package.hand_sdf_path(cell.fingertip)))[0]
        self.palm = plant.GetBodyByName(hand.PALM_BODY, self.hand)
        plant.WeldFrames(plant.world_frame(), self.palm.body_frame(), X_WH)
        part_instance = plant.AddModelInstance(cell.scenario.part)
        self.part_body = plant.AddRigidBody(package.PART_BODY, part_instance,
                                            cell.part_body.default_spatial_inertia())
        gains = PdControllerGains(p=cell.scenario.finger_servo.p, d=cell.scenario.finger_servo.d)
        for index in plant.GetJointActuatorIndices(self.hand):
            plant.get_joint_actuator(index).set_controller_gains(gains)
        self._copy_part_geometry(cell)
        plant.Finalize()
        self._copy_contact_properties_and_filters(cell)

        n = plant.num_positions(self.hand)
        q_cell = cell_plant.GetPositions(cell_context, cell.hand)
        if len(q_cell) != n:
            raise RuntimeError(f"the cell's hand has {len(q_cell)} axes, its model file {n}")
        desired = builder.AddSystem(ConstantVectorSource(np.concatenate([np.asarray(held.q_hand, float),
                                                                         np.zeros(n)])))
        builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(self.hand))
        scratch = plant.CreateDefaultContext()
        plant.SetPositions(scratch, self.hand, q_cell)
        tau_g = plant.CalcGravityGeneralizedForces(scratch)
        rows = [plant.get_joint_actuator(i).joint().velocity_start() for i in plant.GetJointActuatorIndices(self.hand)]
        gravity = builder.AddSystem(ConstantVectorSource(-tau_g[rows]))
        builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(self.hand))
        moving = [plant.get_body(i) for i in plant.GetBodyIndices(self.hand) if plant.get_body(i).index() !=
                  self.palm.index()] + [self.part_body]
        self.loads = builder.AddSystem(HeldLoads(self.part_body.index(), self.part_body.default_com(),
                                                 [(b.index(), b.default_mass(), b.default_com()) for b in moving]))
        builder.Connect(self.loads.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
        self.diagram = builder.Build()

        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.context.SetTime(held.simulator.get_context().get_time())
        plant_context = plant.GetMyContextFromRoot(self.context)
        plant.SetPositions(plant_context, self.hand, q_cell)
        plant.SetVelocities(plant_context, self.hand, cell_plant.GetVelocities(cell_context, cell.hand))
        plant.SetFreeBodyPose(plant_context, self.part_body, cell_plant.EvalBodyPoseInWorld(cell_context,
                                                                                           cell.part_body))
        V_WP = cell_plant.EvalBodySpatialVelocityInWorld(cell_context, cell.part_body)
        V_WH = cell_plant.EvalBodySpatialVelocityInWorld(cell_context, cell_palm)
        p_HP_W = (cell_plant.EvalBodyPoseInWorld(cell_context, cell.part_body).translation() - X_WH.translation())
        # The part's velocity relative to the palm, in W: the palm is still here.
        w = V_WP.rotational() - V_WH.rotational()
        v = V_WP.translational() - V_WH.translational() - np.cross(V_WH.rotational(), p_HP_W)
        plant.SetFreeBodySpatialVelocity(plant_context, self.part_body, SpatialVelocity(w, v))
        self.simulator.Initialize()
        self.tips = {i: set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", self.hand)))
                     for i in range(1, hand.N_FINGERS + 1)}
        self.part = set(plant.GetCollisionGeometriesForBody(self.part_body))

    # -- building ------------------------------------------------------------------------------

    def _copy_part_geometry(self, cell) -> None:
        """The cell part's collision geometries but the table's foot, as they are there."""
        inspector = cell.scene_graph.model_inspector()
        for g in cell.plant.GetCollisionGeometriesForBody(cell.part_body):
            name = inspector.GetName(g).rpartition("::")[2]
            if name == package.PART_FOOT_COLLISION:
                continue
            self.plant.RegisterCollisionGeometry(self.part_body, inspector.GetPoseInFrame(g), inspector.GetShape(g),
                                                 name, inspector.GetProximityProperties(g))

    def _geometry_pairs(self, cell) -> dict:
        """Cell geometry id -> this plant's, matched by body and geometry name."""
        cell_inspector = cell.scene_graph.model_inspector()
        inspector = self.scene_graph.model_inspector()

        def named(plant, bodies, ins):
            return {(plant.get_body(i).name(), ins.GetName(g).rpartition("::")[2]): g
                    for i in bodies for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))}

        here = named(self.plant, list(self.plant.GetBodyIndices(self.hand)) + [self.part_body.index()], inspector)
        there = named(cell.plant, list(cell.plant.GetBodyIndices(cell.hand)) + [cell.part_body.index()],
                      cell_inspector)
        return {there[key]: g for key, g in here.items() if key in there}

    def _copy_contact_properties_and_filters(self, cell) -> None:
        """The cell's contact properties on every geometry (its fingertip friction among them) and
        its collision filters between them."""
        pairs = self._geometry_pairs(cell)
        cell_inspector = cell.scene_graph.model_inspector()
        source = self.plant.get_source_id()
        for there, here in pairs.items():
            self.scene_graph.AssignRole(source, here, cell_inspector.GetProximityProperties(there), RoleAssign.kReplace)
        declaration = CollisionFilterDeclaration()
        ids = list(pairs.items())
        for k, (a_there, a_here) in enumerate(ids):
            for b_there, b_here in ids[k + 1:]:
                if cell_inspector.CollisionFiltered(a_there, b_there):
                    declaration.ExcludeBetween(GeometrySet(a_here), GeometrySet(b_here))
        self.scene_graph.collision_filter_manager().Apply(declaration)

    # -- what the full check reads ---------------------------------------------------------------

    def contact_results(self):
        return self.plant.get_contact_results_output_port().Eval(self.plant.GetMyContextFromRoot(self.context))

    def X_HP(self) -> np.ndarray:
        """The part's pose in the palm frame (4x4)."""
        plant_context = self.plant.GetMyContextFromRoot(self.context)
        return (self.X_WH.inverse() @ self.plant.EvalBodyPoseInWorld(plant_context, self.part_body)).GetAsMatrix4()

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """(X_HP, R_WH) now, as 4x4 and 3x3 arrays (the palm is welded)."""
        return self.X_HP(), self.X_WH.rotation().matrix()

    def start_shake(self, p: FullCheckParams) -> float:
        """Put the shake's inertial load on (the cell's palm path, :func:`shake_offsets`, as a smooth
        spline in x and y); the time (s) it ends."""
        offsets = shake_offsets(p)
        start = self.context.get_time()
        step = 1.0 / (p.shake_frequency * p.shake_waypoints_per_cycle)
        path = through(start, [step] * (len(offsets) - 1), [np.array([x, y, 0.0]) for x, y in offsets])
        end = path.end_time()

        def palm_acceleration(t: float) -> np.ndarray:
            if not start <= t <= end:
                return np.zeros(3)
            return path.EvalDerivative(t, 2).ravel()

        self.loads.set_palm_acceleration(palm_acceleration)
        return end

    def stop_shake(self) -> None:
        self.loads.set_palm_acceleration(None)
