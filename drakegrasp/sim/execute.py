"""Executing a grasp in the station: first image -> plan -> execution plan -> probe -> grasp -> lift.

:func:`execute` builds the station of a scenario with a :class:`~.commands.CommandSource` on
its position inputs, plans through the palm camera's first image, plans the execution
(:mod:`drakegrasp.execution`) on what the camera saw (the edge model's material, heights from
the depth image), and simulates the paper's Fig. 7 sequence finger by finger: arm to the
probing pose, then for each finger Probe -> guarded move down until the servo's force estimate
passes ``probe_force`` (Contact made; its height recorded) -> Retract -> Drop; then all fingers
Approach -> Grasp; then a lift of ``lift_height``. A monitor watches every step: a fingertip
touching the part or another fingertip before Grasp (but the probing finger on the part's top)
is recorded, and during the lift the part's largest displacement relative to the palm (slip).
A ``after_lift`` callback gets the simulation with the part held up (:class:`HeldPart`): the
full check (:mod:`drakegrasp.sim.full_check`) loads and shakes it there. The diagram carries a
:class:`~drakegrasp.sim.disturbance.DisturbanceSource` on the part for it, with no load until a
schedule is set.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.trajectories import PiecewisePolynomial

from drakegrasp.execution.palm import arm_posture, to_palm
from drakegrasp.execution.facts import fingertip_of, part_facts
from drakegrasp.execution.params import ExecutionParams
from drakegrasp.execution.plan import ExecutionPlan, plan_execution
from drakegrasp.execution.positions import with_probed_height
from drakegrasp.hardware import hand
from drakegrasp.sim.commands import CommandSource, linear_move, smooth_move, through
from drakegrasp.sim.disturbance import DisturbanceSource

#: Speeds of the free moves: arm joints (rad/s) and finger axes (m/s).
ARM_SPEED = 1.0
FINGER_SPEED = 0.3
#: Shortest duration (s) of a move, and the pause (s) after the grasp before the lift.
MIN_MOVE_TIME = 0.15
SETTLE_TIME = 0.3
#: Time (s) to lift, waypoints of the straight lift (closed-form IK at each), hold after it.
LIFT_TIME = 1.0
LIFT_WAYPOINTS = 9
HOLD_TIME = 0.3
#: Clearance (m) the hand keeps from the table and the part along the arm's paths, and the
#: postures checked along each path.
ARM_PATH_CLEARANCE = 5e-3
ARM_PATH_SAMPLES = 25
#: Clearance (m) checked along the lift: the fingertips start it just above the table
#: (ExecutionParams.table_clearance), the palm well above the part.
LIFT_PATH_CLEARANCE = 1e-3
#: A part counts as lifted when its origin rose at least this fraction of the palm's lift.
LIFTED_FRACTION = 0.875
#: Force (N) of a fingertip's contact that counts as a touch in the checks.
TOUCH_FORCE = 0.05
#: Time (s) the part is left to settle on the table before the first probe where the arm starts
#: at the probing pose. The arm's transit from the first image's posture touches nothing (its
#: path is checked before, :func:`path_collisions`) and nothing it does reaches the part resting
#: on the table, so it is simulated only for a Meshcat recording: it was 3.4 s of part3's 9.7 s
#: simulated, 12.7 of its 41 s of wall time. A part comes to rest on the compliant table within
#: 0.2 s (tests/sim/test_sim_station.py).
ARM_TRANSIT_SETTLE_TIME = 0.4
#: How far (m) the part moves relative to the palm during the lift before the monitor records
#: how it moved (down out of the fingers, or in the plane) and how hard each finger still presses
#: on it (:attr:`ExecutionResult.lift_record`): a groove's half width, and the full check's
#: largest displacement under a load.
LIFT_RECORD_DISPLACEMENT = 2e-3


@dataclass
class ProbeRecord:
    """One finger's guarded move: the height found (m, fingertip bottom in T), the part's true top
    there (from its model at the pose it was put down in), the largest servo force (N), how long it
    took (s), and the height of the part's top surface under the probe at that moment (m, from
    the simulated part's pose: a part pressed at an overhang tilts a little under the probe)."""

    finger: int
    probed_height: Optional[float]
    true_height: float
    max_force: float
    seconds: float
    surface_height: Optional[float] = None

    def to_dict(self) -> dict:
        return {"finger": self.finger, "probed_height": self.probed_height, "true_height": self.true_height,
                "surface_height": self.surface_height,
                "error": None if self.probed_height is None else self.probed_height - self.true_height,
                "max_force": self.max_force, "seconds": self.seconds}


@dataclass
class ExecutionResult:
    """The camera plan, the execution plan (probed heights filled in), the probes and the outcome."""

    camera_plan: object
    plan: ExecutionPlan
    probes: list[ProbeRecord] = field(default_factory=list)
    lifted: bool = False
    lift_height_m: float = 0.0
    slip_m: float = 0.0
    touches_before_grasp: list[str] = field(default_factory=list)
    lift_path_collisions: list[str] = field(default_factory=list)
    timings_s: dict = field(default_factory=dict)
    message: str = ""
    lift_record: Optional[dict] = None
    """Where the part moved ``LIFT_RECORD_DISPLACEMENT`` relative to the palm during the lift (None
    if it never did): ``time`` (s), ``down`` (m, along -Z of the palm), ``in_plane`` (m, in the
    palm's plane), ``force_fractions`` (each finger's contact force then, as a fraction of its
    force when the lift began, in finger order)."""

    def to_dict(self) -> dict:
        execution = self.plan.to_dict()
        truth = {p.finger: p.true_height for p in self.probes}
        for finger in execution["fingers"]:
            finger["true_height"] = truth.get(finger["finger"])
        return {"plan": self.camera_plan.camera.to_dict(), "execution": execution,
                "probes": [p.to_dict() for p in self.probes],
                "outcome": {"lifted": self.lifted, "lift_height_m": self.lift_height_m, "slip_m": self.slip_m,
                            "touches_before_grasp": self.touches_before_grasp,
                            "lift_path_collisions": self.lift_path_collisions, "message": self.message,
                            "lift_record": self.lift_record},
                "timings_s": self.timings_s}


@dataclass
class HeldPart:
    """The simulation after the lift, as a check after it drives it: the simulator, the station,
    the command source (the arm at ``q_arm``, the fingers at ``q_hand``, the palm at ``X_TH``), the
    part's load source, the executed plan and its parameters, and the monitor (its ``slip``)."""

    simulator: Simulator
    station: object
    commands: CommandSource
    loads: DisturbanceSource
    plan: ExecutionPlan
    params: ExecutionParams
    q_arm: np.ndarray
    q_hand: np.ndarray
    X_TH: np.ndarray
    watch: object


def depth_heights(image):
    """``height_at(p_T) -> z`` (m) from a palm camera image looking down, and the top's estimate."""
    rows, cols = np.mgrid[0:image.depth.shape[0], 0:image.depth.shape[1]]
    every = image.pixel_to_table_depth(np.column_stack([cols.ravel(), rows.ravel()]).astype(float))
    z_all = np.nan_to_num(every[:, 2], nan=0.0)
    top = float(np.quantile(z_all[z_all > 1e-4], 0.999)) if np.any(z_all > 1e-4) else 0.0
    X_CT = np.linalg.inv(image.X_TC)
    k = image.intrinsics

    def height_at(p_T) -> float:
        z = 0.0
        for _ in range(3):  # the pixel seeing p_T depends on the height there: iterate
            p_C = X_CT[:3, :3] @ np.array([p_T[0], p_T[1], z]) + X_CT[:3, 3]
            u = int(round(k.fx * p_C[0] / p_C[2] + k.cx))
            v = int(round(k.fy * p_C[1] / p_C[2] + k.cy))
            if not (0 <= u < k.width and 0 <= v < k.height):
                return 0.0
            z = float(np.nan_to_num(image.pixel_to_table_depth(np.array([[u, v]], float))[0, 2], nan=0.0))
        return z

    return height_at, top


class _Watch:
    """The per-step monitor: guarded-move stop, touches before Grasp, slip during the lift."""

    def __init__(self, station, diagram, source: CommandSource, cell):
        self.station, self.diagram, self.source, self.cell = station, diagram, source, cell
        plant = cell.plant
        self.tips = {i: set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", cell.hand)))
                     for i in range(1, 4)}
        self.part = set(plant.GetCollisionGeometriesForBody(cell.part_body))
        self.guarded: Optional[int] = None
        self.guarded_from = 0.0
        self.allowed_touch: Optional[int] = None
        self.check_touches = True
        self.touches: list[str] = []
        self.max_force = 0.0
        self.slip_from = None
        self.slip = 0.0
        self.lift_forces: Optional[np.ndarray] = None
        self.lift_record: Optional[dict] = None
        servo = cell.scenario.finger_servo
        self.gains = (servo.p, servo.d)
        self.time_step = plant.time_step()

    def z_force(self, context, finger: int) -> float:
        """The servo's force estimate (N) on finger's z axis, positive when pushed up: its PD law on
        the following error. With the commanded velocity fed forward and gravity compensated it is
        nil in a free move at constant speed; a touch stops the finger, and the damping term rises
        at once (the paper's "the finger stops moving", as a force). The state at t answers the
        command the plant's last discrete step read, at t minus one time step."""
        x = self.station.GetOutputPort("hand.state_estimated").Eval(self.station.GetMyContextFromRoot(context))
        i = 3 * (finger - 1) + 2
        t = context.get_time() - self.time_step
        q_cmd, v_cmd = self.source.hand_at(t)[i], self.source.hand_at(t, 1)[i]
        return -(self.gains[0] * (q_cmd - x[i]) + self.gains[1] * (v_cmd - x[9 + i]))

    def __call__(self, context):
        if self.check_touches:
            self._touches(context)
        if self.slip_from is not None:
            d_H = self._X_HP(context)[:3, 3] - self.slip_from[:3, 3]
            self.slip = max(self.slip, float(np.linalg.norm(d_H)))
            if self.lift_record is None and self.slip > LIFT_RECORD_DISPLACEMENT:
                self._record_lift(context, d_H)
        if self.guarded is not None and context.get_time() >= self.guarded_from:
            force = self.z_force(context, self.guarded)
            self.max_force = max(self.max_force, force)
            if force > self.probe_force:
                return EventStatus.ReachedTermination(self.diagram, "contact made")
        return EventStatus.DidNothing()

    def finger_forces(self, context) -> np.ndarray:
        """Each finger's contact force magnitude (N) on the part, in finger order."""
        results = self.station.GetOutputPort("contact_results").Eval(self.station.GetMyContextFromRoot(context))
        return finger_forces(results, self.tips, self.part)

    def _record_lift(self, context, d_H: np.ndarray) -> None:
        forces = self.finger_forces(context)
        start = np.where(self.lift_forces > 0, self.lift_forces, np.inf)
        self.lift_record = {"time": context.get_time(), "down": float(-d_H[2]),
                            "in_plane": float(np.linalg.norm(d_H[:2])),
                            "force_fractions": [float(f) for f in forces / start]}

    def _X_HP(self, context) -> np.ndarray:
        plant, cell = self.cell.plant, self.cell
        plant_context = plant.GetMyContextFromRoot(context)
        palm = plant.GetBodyByName(hand.PALM_BODY, cell.hand)
        return (plant.EvalBodyPoseInWorld(plant_context, palm).inverse()
                @ plant.EvalBodyPoseInWorld(plant_context, cell.part_body)).GetAsMatrix4()

    def _touches(self, context) -> None:
        results = self.station.GetOutputPort("contact_results").Eval(self.station.GetMyContextFromRoot(context))
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            if np.linalg.norm(info.F_Ac_W().translational()) < TOUCH_FORCE:
                continue
            pair = {info.contact_surface().id_M(), info.contact_surface().id_N()}
            fingers = [i for i, ids in self.tips.items() if pair & ids]
            if len(fingers) == 2:
                self._note(f"fingertips {fingers[0]} and {fingers[1]} touched at t = {context.get_time():.3f} s")
            elif fingers and pair & self.part and fingers[0] != self.allowed_touch:
                self._note(f"fingertip {fingers[0]} touched the part at t = {context.get_time():.3f} s")

    def _note(self, text: str) -> None:
        kind = text.split(" at t")[0]
        if not any(t.startswith(kind) for t in self.touches):
            self.touches.append(text)


def finger_forces(results, tips: dict, part: set) -> np.ndarray:
    """Each finger's contact force magnitude (N) on the part from a ``ContactResults``, in the order
    of ``tips`` (finger -> its collision geometry ids; ``part``: the part's)."""
    fingers = sorted(tips)
    out = np.zeros(len(fingers))
    for k in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(k)
        pair = {info.contact_surface().id_M(), info.contact_surface().id_N()}
        if pair & part:
            for j, i in enumerate(fingers):
                if pair & tips[i]:
                    out[j] += float(np.linalg.norm(info.F_Ac_W().translational()))
    for k in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(k)
        pair = {info.point_pair().id_A, info.point_pair().id_B}
        if pair & part:
            for j, i in enumerate(fingers):
                if pair & tips[i]:
                    out[j] += float(np.linalg.norm(info.contact_force()))
    return out


def path_collisions(station, q_arms, q_hand, skip_tips_on_part: bool = False,
                    clearance: float = None) -> list[str]:
    """Where a path of arm postures (rows, rad) with the fingers at ``q_hand`` brings the hand
    within ``clearance`` (m; default ARM_PATH_CLEARANCE) of the table or the part, by signed
    distances from the query object (meshes count as their convex hulls there: conservative)."""
    clearance = ARM_PATH_CLEARANCE if clearance is None else clearance
    cell = station.cell
    plant, inspector = cell.plant, cell.scene_graph.model_inspector()
    context = station.CreateDefaultContext()
    plant_context = station.plant_context(context)
    hand_ids = {g for i in plant.GetBodyIndices(cell.hand) for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))}
    tip_ids = {g for i in range(1, 4) for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", cell.hand))}
    table_ids = {g for i in plant.GetBodyIndices(cell.table) for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))}
    part_ids = set(plant.GetCollisionGeometriesForBody(cell.part_body))
    plant.SetPositions(plant_context, cell.hand, q_hand)
    found = []
    for k, q in enumerate(q_arms):
        plant.SetPositions(plant_context, cell.arm, q)
        query = station.GetOutputPort("query_object").Eval(context)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(clearance):
            ids = {pair.id_A, pair.id_B}
            if not ids & hand_ids or not ids & (table_ids | part_ids) or pair.distance >= clearance:
                continue
            if skip_tips_on_part and ids & tip_ids and ids & part_ids:
                continue
            names = " and ".join(sorted(inspector.GetName(g) for g in ids))
            found.append(f"{names} {pair.distance * 1e3:.1f} mm apart at sample {k} of {len(q_arms)}")
    return found


def _samples(q_from, q_to, count: int = None) -> np.ndarray:
    count = count or ARM_PATH_SAMPLES
    return np.array([q_from + s * (q_to - q_from) for s in np.linspace(0.0, 1.0, count)])


def _duration(delta, speed: float) -> float:
    return max(MIN_MOVE_TIME, float(np.max(np.abs(delta))) / speed)


#: How many of the camera plan's best grasps execution planning may try, best first.
GRASPS_TRIED = 20


def execute(scenario, params: ExecutionParams | None = None, planner_params=None, meshcat=None,
            after_lift: Optional[Callable[[HeldPart], None]] = None, rank: Optional[int] = None,
            perceive: Optional[Callable] = None, arm_transit: Optional[bool] = None) -> ExecutionResult:
    """Plan and execute the grasp of ``scenario``'s part in its station (see the module docstring);
    ``after_lift`` is called with the :class:`HeldPart` once the part is lifted. ``rank`` (1 =
    the planner's optimum) executes that grasp of the camera plan or none; by default the best
    executable one of the ``GRASPS_TRIED`` best. ``perceive(view) -> view`` turns the rendered
    first view into what the planner gets (a suite's camera errors: a noisy image, a believed
    camera pose that is off); everything is then planned on what it returns.
    ``arm_transit`` simulates the arm's move to the probing pose (by default only with
    ``meshcat``; see ``ARM_TRANSIT_SETTLE_TIME``)."""
    from drakegrasp.catalog.bodies import top_height_at
    from drakegrasp.cell.camera import view_of
    from drakegrasp.cell.camera_planning import plan_through_camera
    from drakegrasp.cell.station import make_station
    from drakegrasp.planning import ranked_grasps

    params = params or ExecutionParams()
    timings = {}
    t0 = time.perf_counter()
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario, meshcat))
    cell = station.cell
    source = builder.AddSystem(CommandSource(cell.q_arm, cell.q_hand))
    builder.Connect(source.GetOutputPort("puma.position"), station.GetInputPort("puma.position"))
    builder.Connect(source.GetOutputPort("hand.position"), station.GetInputPort("hand.position"))
    loads = builder.AddSystem(DisturbanceSource(cell.part_body.index(), cell.part_body.default_com(), ()))
    builder.Connect(loads.GetOutputPort("spatial_forces"), station.GetInputPort("applied_spatial_force"))
    diagram = builder.Build()
    view = view_of(station)
    if perceive is not None:
        view = perceive(view)
    tip = fingertip_of(cell.fingertip)
    height_at, top = depth_heights(view.image)
    facts = part_facts(scenario.part, cell.part_body.default_mass(), cell.fingertip, top,
                       fingertip_friction=scenario.fingertip_friction)
    camera_plan = plan_through_camera(scenario, planner_params, view=view)
    timings["first_image_and_plans"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    shift = camera_plan.X_T_camera_model[:2, 3]
    grasps = [(np.array([f.contact for f in g.fingers]) + shift, np.array([f.normal for f in g.fingers]))
              for g in ranked_grasps(camera_plan.camera, GRASPS_TRIED if rank is None else rank)]
    if rank is not None:
        grasps = grasps[rank - 1:rank]
    import shapely.affinity

    material_T = shapely.affinity.translate(camera_plan.camera_model.material, *shift)
    plan = plan_execution(grasps, material_T, facts, tip, height_at, params, q_reference=cell.q_arm)
    if rank is not None and plan.grasp_rank is not None:
        plan.grasp_rank += rank - 1
    if rank is not None and not grasps:
        plan.reason = f"there is no immobilizing grasp of rank {rank}"
    timings["execution_planning"] = time.perf_counter() - t1
    result = ExecutionResult(camera_plan, plan, timings_s=timings)
    if not plan.executable:
        result.message = f"no executable grasp: {plan.reason}"
        return result
    t_check = time.perf_counter()
    collisions = path_collisions(station, _samples(cell.q_arm, plan.palm.q_arm), cell.q_hand)
    timings["arm_path_check"] = time.perf_counter() - t_check
    if collisions:
        result.message = "the arm's path to the probing pose is not clear: " + "; ".join(collisions[:3])
        return result

    X_PT = np.linalg.inv(cell.X_TP.GetAsMatrix4())
    watch = _Watch(station, diagram, source, cell)
    watch.probe_force = params.probe_force
    simulator = Simulator(diagram)
    simulator.set_monitor(watch)
    context = simulator.get_mutable_context()
    if meshcat is not None:  # the recording opens framed on the part and the fingers
        from drakegrasp.sim.recording import frame_cell

        meshcat.StartRecording()
        frame_cell(meshcat, cell, plan.palm.X_TH, recording=True)
    t2 = time.perf_counter()
    now = lambda: context.get_time()  # noqa: E731

    def run(seconds: float) -> None:
        simulator.AdvanceTo(now() + seconds)

    # arm to the probing pose: moved there only for a recording (see ARM_TRANSIT_SETTLE_TIME)
    q_probe = plan.palm.q_arm
    if arm_transit or (arm_transit is None and meshcat is not None):
        source.set_arm(smooth_move(now(), _duration(q_probe - cell.q_arm, ARM_SPEED), cell.q_arm, q_probe))
        run(source.arm.end_time() - now() + 0.1)
    else:
        cell.plant.SetPositions(cell.plant.GetMyMutableContextFromRoot(context), cell.arm, q_probe)
        source.set_arm(PiecewisePolynomial(np.asarray(q_probe, float).reshape(-1, 1)))
        run(ARM_TRANSIT_SETTLE_TIME)
    q_hand = cell.q_hand.copy()
    X_TH = plan.palm.X_TH
    probed = []
    for k, finger_plan in enumerate(plan.fingers):
        i = finger_plan.finger
        rows = slice(3 * (i - 1), 3 * i)

        def hand_target(name, plan_=finger_plan, i_=i):
            return to_palm(getattr(plan_, name), X_TH)[0] - np.asarray(hand.FINGER_HOMES[i_ - 1])

        above = hand_target("probe")
        waypoints = [q_hand[rows].copy(), np.array([q_hand[rows][0], q_hand[rows][1], above[2]]), above]
        moves = []
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            moves.append(_duration(b - a, FINGER_SPEED))
        source.set_hand(through(now(), moves, [np.concatenate([q_hand[:3 * (i - 1)], w, q_hand[3 * i:]])
                                               for w in waypoints]))
        run(source.hand.end_time() - now())
        q_hand[rows] = above
        # quickly down to just above the estimated top, then the guarded move at probe_speed
        z_row = 3 * (i - 1) + 2
        start_z = q_hand[z_row] - (finger_plan.probe[2] - finger_plan.height_estimate - params.probe_start_gap)
        if start_z < q_hand[z_row]:
            lower = q_hand.copy()
            lower[z_row] = start_z
            source.set_hand(smooth_move(now(), _duration(lower - q_hand, FINGER_SPEED), q_hand, lower))
            run(source.hand.end_time() - now())
            q_hand = lower
        bottom = q_hand.copy()
        bottom[z_row] -= q_hand[z_row] - start_z + params.probe_start_gap + params.probe_depth
        start = now()
        source.set_hand(linear_move(start, (q_hand[z_row] - bottom[z_row]) / params.probe_speed, q_hand, bottom))
        watch.guarded, watch.allowed_touch, watch.max_force = i, i, 0.0
        watch.guarded_from = start + params.probe_blanking
        simulator.AdvanceTo(source.hand.end_time())
        touched = watch.z_force(context, i) > params.probe_force
        watch.guarded = None
        plant_context = cell.plant.GetMyContextFromRoot(context)
        tip_frame = cell.plant.GetFrameByName(f"finger{i}", cell.hand)
        z = float(cell.plant.CalcRelativeTransform(plant_context, cell.table_frame, tip_frame).translation()[2])
        p_P = X_PT[:2, :2] @ np.asarray(finger_plan.probe[:2]) + X_PT[:2, 3]
        X_WP_now = cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body).GetAsMatrix4()
        p_W = X_WP_now @ np.array([*p_P, top_height_at(scenario.part, p_P), 1.0])
        record = ProbeRecord(i, z if touched else None, top_height_at(scenario.part, p_P), watch.max_force,
                             now() - start, float(p_W[2]))
        result.probes.append(record)
        if not touched:
            result.message = f"finger {i}'s probe found no surface within {params.probe_depth * 1e3:.0f} mm"
            break
        finger_plan = with_probed_height(finger_plan, z, facts, tip, params)
        probed.append(finger_plan)
        # retract, then drop beside the contact
        here = source.hand_at(now())
        retract = here.copy()
        retract[rows] = hand_target("retract", finger_plan)
        drop = retract.copy()
        drop[rows] = hand_target("drop", finger_plan)
        watch.allowed_touch = i
        source.set_hand(through(now(), [_duration(retract - here, FINGER_SPEED), _duration(drop - retract, FINGER_SPEED)],
                                [here, retract, drop]))
        run(source.hand.end_time() - now())
        watch.allowed_touch = None
        q_hand = drop
    timings["simulated_probing_s"] = now()
    timings["probing"] = time.perf_counter() - t2
    if len(probed) == len(plan.fingers):
        plan.fingers[:] = probed
        approach = plan.hand_joint_positions("approach")
        grasp = plan.hand_joint_positions("grasp")
        source.set_hand(smooth_move(now(), _duration(approach - q_hand, FINGER_SPEED), q_hand, approach))
        run(source.hand.end_time() - now())
        watch.check_touches = False  # from here on the fingertips touch the part on purpose
        source.set_hand(smooth_move(now(), _duration(grasp - approach, FINGER_SPEED / 3), approach, grasp))
        run(source.hand.end_time() - now() + SETTLE_TIME)
        timings["grasp"] = time.perf_counter() - t2 - timings["probing"]
        result.lifted, result.lift_height_m, result.slip_m = _lift(simulator, source, watch, station, plan, params,
                                                                   grasp, result)
        result.message = ("lifted" if result.lifted else "not lifted") + \
            f" {result.lift_height_m * 1e3:.1f} mm, slip {result.slip_m * 1e3:.2f} mm"
        timings["lift"] = time.perf_counter() - t2 - timings["probing"] - timings["grasp"]
        timings["simulated_lift_end_s"] = now()
        if result.lifted and after_lift is not None:
            X_TH = plan.palm.X_TH.copy()
            X_TH[2, 3] += params.lift_height
            after_lift(HeldPart(simulator, station, source, loads, plan, params, source.arm_at(now()), grasp,
                                X_TH, watch))
    result.touches_before_grasp = list(watch.touches)
    timings["simulation"] = time.perf_counter() - t2
    timings["simulated_s"] = now()
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    return result


def _lift(simulator, source, watch, station, plan, params, q_hand, result) -> tuple[bool, float, float]:
    """Lift the palm straight up by ``lift_height``: (lifted, the part's rise (m), slip (m)). The
    lift's postures are checked first (the palm and carriages against the part, the fingertips
    against the table); what comes close is recorded in ``result.lift_path_collisions``."""
    cell = station.cell
    context = simulator.get_mutable_context()
    plant_context = cell.plant.GetMyContextFromRoot(context)
    z0 = float(cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body).translation()[2])
    q = [source.arm_at(context.get_time())]
    for s in np.linspace(0.0, 1.0, LIFT_WAYPOINTS)[1:]:
        X = plan.palm.X_TH.copy()
        X[2, 3] += s * params.lift_height
        q.append(arm_posture(X, q[-1]))
    t = time.perf_counter()
    result.lift_path_collisions = path_collisions(station, np.array(q), q_hand, skip_tips_on_part=True,
                                                  clearance=LIFT_PATH_CLEARANCE)
    result.timings_s["lift_path_check"] = time.perf_counter() - t
    watch.slip_from = watch._X_HP(context)
    watch.lift_forces = watch.finger_forces(context)
    source.set_arm(through(context.get_time(), [LIFT_TIME / (LIFT_WAYPOINTS - 1)] * (LIFT_WAYPOINTS - 1), q))
    simulator.AdvanceTo(source.arm.end_time() + HOLD_TIME)
    plant_context = cell.plant.GetMyContextFromRoot(context)
    rise = float(cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body).translation()[2]) - z0
    slip = watch.slip
    watch.slip_from = None
    result.lift_record = watch.lift_record
    return rise >= LIFTED_FRACTION * params.lift_height, rise, slip
