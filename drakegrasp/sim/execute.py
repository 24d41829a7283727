"""Executing a grasp in the station: first image -> plan -> execution plan -> probe -> grasp -> lift.

:func:`execute` builds the station of a scenario with a :class:`~.commands.CommandSource` on
its position inputs, plans through the palm camera's first image, plans the execution
(:mod:`drakegrasp.execution`) on what the camera saw (the edge model's material, heights from
the depth image), and simulates the paper's Fig. 7 sequence finger by finger: arm to the
probing pose, then for each finger (all together where their moves stay apart,
:mod:`drakegrasp.sim.probing`) Probe -> guarded move down until the servo's force estimate
passes ``probe_force`` (Contact made; its height recorded) -> Retract -> Drop; then all fingers
Approach -> Grasp; then a lift of ``lift_height``. A monitor (:mod:`drakegrasp.sim.monitor`)
watches every step: a fingertip touching the part or another fingertip before Grasp (but the
probing finger on the part's top) is recorded, and during the lift the part's largest
displacement relative to the palm (slip). The arm's path to the probing pose is checked before
it is simulated (:mod:`drakegrasp.sim.arm_paths`).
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
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from drakegrasp.execution.facts import fingertip_of, part_facts
from drakegrasp.execution.palm import arm_posture
from drakegrasp.execution.params import ExecutionParams
from drakegrasp.execution.plan import ExecutionPlan, plan_execution
from drakegrasp.sim.arm_paths import path_collisions, straight_path
from drakegrasp.sim.commands import CommandSource, smooth_move, through
from drakegrasp.sim.disturbance import DisturbanceSource
from drakegrasp.sim.monitor import ExecutionMonitor
from drakegrasp.sim.probing import FINGER_SPEED, MIN_MOVE_TIME, ProbeRecord, duration, probe_fingers
from drakegrasp.sim.touching import TouchRecord

#: Speed of the arm's free moves (rad/s); the fingers' are ``drakegrasp.sim.probing.FINGER_SPEED``.
ARM_SPEED = 1.0
#: Speed (m/s) of the fingers' last move, from the approach positions onto the part: a third of
#: the free moves', so that the servos meet the part gently.
GRASP_SPEED = FINGER_SPEED / 3
#: The pause (s) after the grasp before the lift.
SETTLE_TIME = 0.3
#: Speed (m/s) of the straight lift (80 mm in 1 s; never shorter than ``MIN_MOVE_TIME``) and its
#: waypoints (closed-form IK at each); ``ExecutionParams.lift_hold`` is the hold after it.
LIFT_SPEED = 0.08
LIFT_WAYPOINTS = 9
#: Clearance (m) checked along the lift: the fingertips start it just above the table
#: (ExecutionParams.table_clearance), the palm well above the part.
LIFT_PATH_CLEARANCE = 1e-3
#: A part counts as lifted when its origin rose at least this fraction of the palm's lift.
LIFTED_FRACTION = 0.875
#: Time (s) the part is left to settle on the table before the first probe where the arm starts
#: at the probing pose. The arm's transit from the first image's posture touches nothing (its
#: path is checked before, :func:`~drakegrasp.sim.arm_paths.path_collisions`) and nothing it does
#: reaches the part resting on the table, so it is simulated only for a Meshcat recording: it was
#: 3.4 s of part3's 9.7 s simulated, 12.7 of its 41 s of wall time. A part comes to rest on the
#: compliant table within 0.2 s (tests/sim/test_sim_station.py).
ARM_TRANSIT_SETTLE_TIME = 0.4
#: Pause (s) after a simulated transit of the arm to the probing pose, before the first probe.
ARM_TRANSIT_PAUSE = 0.1
#: How many of the camera plan's best grasps execution planning may try, best first.
GRASPS_TRIED = 20


@dataclass
class ExecutionResult:
    """The camera plan, the execution plan (probed heights filled in), the probes and the outcome."""

    camera_plan: object
    plan: ExecutionPlan
    probes: list[ProbeRecord] = field(default_factory=list)
    probing: Optional[str] = None
    """How the fingers probed: ``"together"`` or ``"one at a time"`` (:mod:`drakegrasp.sim.probing`;
    None: not probed)."""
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
    verification: Optional[dict] = None
    """With ``execute --verify planar``: the loop's candidates (the chosen one and why each better
    one was passed over: not executable, or not held in the planar check); None otherwise."""
    touching: Optional[TouchRecord] = None
    """The touch localisation's record (:mod:`drakegrasp.sim.touching`; None: no touches made)."""
    correction_applied: str = ""
    """Whether the grasp was carried by the touches' correction: "yes", or why not ("" without touches)."""

    def to_dict(self) -> dict:
        execution = self.plan.to_dict()
        truth = {p.finger: p.true_height for p in self.probes}
        for finger in execution["fingers"]:
            finger["true_height"] = truth.get(finger["finger"])
        return {"plan": self.camera_plan.camera.to_dict(), "execution": execution,
                "probes": [p.to_dict() for p in self.probes], "probing": self.probing,
                "outcome": {"lifted": self.lifted, "lift_height_m": self.lift_height_m, "slip_m": self.slip_m,
                            "touches_before_grasp": self.touches_before_grasp,
                            "lift_path_collisions": self.lift_path_collisions, "message": self.message,
                            "lift_record": self.lift_record},
                **({"verification": self.verification} if self.verification is not None else {}),
                "touching": None if self.touching is None else {**self.touching.to_dict(),
                                                                "correction_applied": self.correction_applied},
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
    z_seen = np.nan_to_num(image.table_heights(), nan=0.0)  # the height seen at each pixel (row, column)
    z_all = z_seen.ravel()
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
            z = float(z_seen[v, u])
        return z

    return height_at, top


@dataclass
class _Rig:
    """The diagram of an execution: the station, the command source on its position inputs, and
    the load source on the part (no load until a schedule is set)."""

    diagram: object
    station: object
    source: CommandSource
    loads: DisturbanceSource


@dataclass
class _Perception:
    """What the first image gave: the camera plan, the part's facts and the fingertip it is held
    with, and the heights the depth image reads (``height_at(p_T)``, the top's estimate, m)."""

    camera_plan: object
    facts: object
    tip: object
    height_at: Callable
    top: float


class _Simulation:
    """The simulated execution: the simulator with the monitor on it, and the moves it runs."""

    def __init__(self, rig: _Rig, probe_force: float):
        self.station, self.source, self.loads = rig.station, rig.source, rig.loads
        self.cell = rig.station.cell
        self.watch = ExecutionMonitor(rig.station, rig.diagram, rig.source, self.cell, probe_force)
        self.simulator = Simulator(rig.diagram)
        self.simulator.set_monitor(self.watch)
        self.context = self.simulator.get_mutable_context()

    def now(self) -> float:
        return self.context.get_time()

    def run(self, seconds: float) -> None:
        self.simulator.AdvanceTo(self.now() + seconds)

    def finish_hand_move(self, then: float = 0.0) -> None:
        """Simulate to the end of the fingers' trajectory, and ``then`` seconds more."""
        self.run(self.source.hand.end_time() - self.now() + then)

    def move_hand(self, trajectory) -> None:
        self.source.set_hand(trajectory)
        self.finish_hand_move()


def execute(scenario, params: ExecutionParams | None = None, planner_params=None, meshcat=None,
            after_lift: Optional[Callable[[HeldPart], None]] = None, rank: Optional[int] = None,
            perceive: Optional[Callable] = None, arm_transit: Optional[bool] = None,
            verify_top: Optional[int] = None) -> ExecutionResult:
    """Plan and execute the grasp of ``scenario``'s part in its station (see the module docstring);
    ``after_lift`` is called with the :class:`HeldPart` once the part is lifted. ``rank`` (1 =
    the planner's optimum) executes that grasp of the camera plan or none; by default the best
    executable one of the ``GRASPS_TRIED`` best. ``perceive(view) -> view`` turns the rendered
    first view into what the planner gets (a suite's camera errors: a noisy image, a believed
    camera pose that is off); everything is then planned on what it returns.
    ``arm_transit`` simulates the arm's move to the probing pose (by default only with
    ``meshcat``; see ``ARM_TRANSIT_SETTLE_TIME``). ``verify_top`` K (``execute --verify planar``)
    executes the first of the planner's K best grasps that the cell can execute and that the
    planar check holds (:mod:`drakegrasp.sim.verified_execution`); the result's
    ``verification`` says why each better one was passed over."""
    params = params or ExecutionParams()
    timings = {}
    t0 = time.perf_counter()
    rig = _build(scenario, meshcat)
    seen = _first_image_and_plans(scenario, rig.station, planner_params, perceive)
    timings["first_image_and_plans"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    plan, verification = _plan_execution(seen, rig.station.cell, params, rank, verify_top)
    timings["execution_planning"] = time.perf_counter() - t1
    result = ExecutionResult(seen.camera_plan, plan, timings_s=timings, verification=verification)
    if not plan.executable:
        result.message = f"no executable grasp: {plan.reason}"
        return result
    t_check = time.perf_counter()
    collisions = _arm_path_collisions(rig.station, plan)
    timings["arm_path_check"] = time.perf_counter() - t_check
    if collisions:
        result.message = "the arm's path to the probing pose is not clear: " + "; ".join(collisions[:3])
        return result

    sim = _Simulation(rig, params.probe_force)
    if meshcat is not None:  # the recording opens framed on the part and the fingers
        from drakegrasp.sim.recording import frame_cell

        meshcat.StartRecording()
        frame_cell(meshcat, rig.station.cell, plan.palm.X_TH, recording=True)
    t2 = time.perf_counter()
    _to_probing_pose(sim, plan.palm.q_arm, arm_transit or (arm_transit is None and meshcat is not None))
    X_PT = np.linalg.inv(sim.cell.X_TP.GetAsMatrix4())
    if plan.touches is not None and plan.touches.planned:
        _touch_and_correct(sim, scenario.part, plan, seen, params, X_PT, result)
        timings["touching"] = time.perf_counter() - t2
    offset = None if result.touching is None else result.touching.depth_offset
    result.probes, probed, q_hand, result.probing = probe_fingers(sim, scenario.part, plan, seen, params, X_PT,
                                                                  depth_offset=offset)
    if len(probed) < len(plan.fingers):
        result.message = f"finger {result.probes[len(probed)].finger}'s probe found no surface within " \
                         f"{params.probe_depth * 1e3:.0f} mm"
    timings["simulated_probing_s"] = sim.now()
    timings["probing"] = time.perf_counter() - t2 - timings.get("touching", 0.0)
    if len(probed) == len(plan.fingers):
        plan.fingers[:] = probed
        grasp = _grasp(sim, plan, q_hand)
        timings["grasp"] = time.perf_counter() - t2 - timings["probing"] - timings.get("touching", 0.0)
        result.lifted, result.lift_height_m, result.slip_m = _lift(sim, plan, params, grasp, result)
        result.message = ("lifted" if result.lifted else "not lifted") + \
            f" {result.lift_height_m * 1e3:.1f} mm, slip {result.slip_m * 1e3:.2f} mm"
        timings["lift"] = time.perf_counter() - t2 - timings.get("touching", 0.0) - timings["probing"] - timings["grasp"]
        timings["simulated_lift_end_s"] = sim.now()
        if result.lifted and after_lift is not None:
            after_lift(_held_part(sim, plan, params, grasp))
    result.touches_before_grasp = list(sim.watch.touches)
    timings["simulation"] = time.perf_counter() - t2
    timings["simulated_s"] = sim.now()
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    return result


def _build(scenario, meshcat) -> _Rig:
    """The scenario's station with a command source on its position inputs and a load source on
    its applied force input."""
    from drakegrasp.cell.station import make_station

    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario, meshcat))
    cell = station.cell
    source = builder.AddSystem(CommandSource(cell.q_arm, cell.q_hand))
    builder.Connect(source.GetOutputPort("puma.position"), station.GetInputPort("puma.position"))
    builder.Connect(source.GetOutputPort("hand.position"), station.GetInputPort("hand.position"))
    loads = builder.AddSystem(DisturbanceSource(cell.part_body.index(), cell.part_body.default_com(), ()))
    builder.Connect(loads.GetOutputPort("spatial_forces"), station.GetInputPort("applied_spatial_force"))
    return _Rig(builder.Build(), station, source, loads)


def _first_image_and_plans(scenario, station, planner_params, perceive) -> _Perception:
    """The first image (through ``perceive`` if given), the part's facts with the top the depth
    image reads, and the plan through the palm camera."""
    from drakegrasp.cell.camera import view_of
    from drakegrasp.cell.camera_planning import plan_through_camera

    cell = station.cell
    view = view_of(station)
    if perceive is not None:
        view = perceive(view)
    tip = fingertip_of(cell.fingertip)
    height_at, top = depth_heights(view.image)
    facts = part_facts(scenario.part, cell.part_body.default_mass(), cell.fingertip, top,
                       fingertip_friction=scenario.fingertip_friction)
    camera_plan = plan_through_camera(scenario, planner_params, view=view)
    return _Perception(camera_plan, facts, tip, height_at, top)


def _plan_execution(seen: _Perception, cell, params: ExecutionParams, rank: Optional[int],
                    verify_top: Optional[int]) -> tuple[ExecutionPlan, Optional[dict]]:
    """The execution plan, in T, of the best executable of the camera plan's ``GRASPS_TRIED`` best
    grasps (or of the grasp of ``rank`` alone; or, with ``verify_top``, of the first of that many
    that is executable and holds in the planar check), and the verification loop's dict (None
    without ``verify_top``)."""
    from drakegrasp.planning import ranked_grasps

    camera_plan = seen.camera_plan
    if verify_top is not None:
        from drakegrasp.sim.verified_execution import verified_execution_plan

        plan, loop = verified_execution_plan(camera_plan, seen.facts, seen.tip, seen.height_at, params, cell.q_arm,
                                             verify_top)
        return plan, loop.to_dict()
    shift = camera_plan.X_T_camera_model[:2, 3]
    grasps = [(np.array([f.contact for f in g.fingers]) + shift, np.array([f.normal for f in g.fingers]))
              for g in ranked_grasps(camera_plan.camera, GRASPS_TRIED if rank is None else rank)]
    if rank is not None:
        grasps = grasps[rank - 1:rank]
    plan = plan_execution(grasps, camera_plan.material_T(), seen.facts, seen.tip, seen.height_at, params, q_reference=cell.q_arm)
    if rank is not None and plan.grasp_rank is not None:
        plan.grasp_rank += rank - 1
    if rank is not None and not grasps:
        plan.reason = f"there is no immobilizing grasp of rank {rank}"
    return plan, None


def _touch_and_correct(sim: _Simulation, part: str, plan: ExecutionPlan, seen: _Perception, params: ExecutionParams,
                       X_PT: np.ndarray, result: ExecutionResult) -> None:
    """The touches (:func:`~drakegrasp.sim.touching.touch_part`), then the grasp's finger plans
    carried by their correction where it can be (:func:`~drakegrasp.execution.touch_plan.corrected_plan`);
    ``result.touching`` and ``result.correction_applied`` say what happened."""
    from drakegrasp.execution.touch_plan import corrected_plan
    from drakegrasp.sim.touching import touch_part

    material_T = seen.camera_plan.material_T()
    result.touching = touch_part(sim, part, plan, seen, params, X_PT, material_T)
    localisation = result.touching.localisation
    if localisation.correction is None:
        result.correction_applied = f"no correction: {localisation.reason}"
        return
    fingers, why = corrected_plan(plan.fingers, localisation, plan.palm.X_TH, seen.tip, params)
    if fingers is None:
        result.correction_applied = f"not applied: {why}"
        return
    plan.fingers[:] = fingers
    result.correction_applied = "yes"


def _arm_path_collisions(station, plan: ExecutionPlan) -> list[str]:
    """What the hand comes close to on the arm's straight path (in joint space) from the first
    image's posture to the probing pose."""
    cell = station.cell
    return path_collisions(station, straight_path(cell.q_arm, plan.palm.q_arm), cell.q_hand)


def _to_probing_pose(sim: _Simulation, q_probe, transit: bool) -> None:
    """The arm to the probing pose: moved there in the simulation only with ``transit`` (for a
    recording), else set there and the part left to settle (``ARM_TRANSIT_SETTLE_TIME``)."""
    cell, source = sim.cell, sim.source
    if transit:
        source.set_arm(smooth_move(sim.now(), duration(q_probe - cell.q_arm, ARM_SPEED), cell.q_arm, q_probe))
        sim.run(source.arm.end_time() - sim.now() + ARM_TRANSIT_PAUSE)
    else:
        cell.plant.SetPositions(cell.plant.GetMyMutableContextFromRoot(sim.context), cell.arm, q_probe)
        source.set_arm(PiecewisePolynomial(np.asarray(q_probe, float).reshape(-1, 1)))
        sim.run(ARM_TRANSIT_SETTLE_TIME)


def _grasp(sim: _Simulation, plan: ExecutionPlan, q_hand: np.ndarray) -> np.ndarray:
    """All fingers to their approach positions, then onto the part at ``GRASP_SPEED``, and a pause
    of ``SETTLE_TIME``: the hand's joint positions of the grasp."""
    approach = plan.hand_joint_positions("approach")
    grasp = plan.hand_joint_positions("grasp")
    sim.move_hand(smooth_move(sim.now(), duration(approach - q_hand, FINGER_SPEED), q_hand, approach))
    sim.watch.check_touches = False  # from here on the fingertips touch the part on purpose
    sim.source.set_hand(smooth_move(sim.now(), duration(grasp - approach, GRASP_SPEED), approach, grasp))
    sim.finish_hand_move(then=SETTLE_TIME)
    return grasp


def _lift(sim: _Simulation, plan: ExecutionPlan, params: ExecutionParams, q_hand: np.ndarray,
          result: ExecutionResult) -> tuple[bool, float, float]:
    """Lift the palm straight up by ``lift_height``: (lifted, the part's rise (m), slip (m)). The
    lift's postures are checked first (the palm and carriages against the part, the fingertips
    against the table); what comes close is recorded in ``result.lift_path_collisions``."""
    cell, source, watch = sim.cell, sim.source, sim.watch
    context = sim.context
    plant_context = cell.plant.GetMyContextFromRoot(context)
    z0 = float(cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body).translation()[2])
    q = [source.arm_at(context.get_time())]
    for s in np.linspace(0.0, 1.0, LIFT_WAYPOINTS)[1:]:
        X = plan.palm.X_TH.copy()
        X[2, 3] += s * params.lift_height
        q.append(arm_posture(X, q[-1]))
    t = time.perf_counter()
    result.lift_path_collisions = path_collisions(sim.station, np.array(q), q_hand, skip_tips_on_part=True,
                                                  clearance=LIFT_PATH_CLEARANCE)
    result.timings_s["lift_path_check"] = time.perf_counter() - t
    watch.slip_from = watch.X_HP(context)
    watch.lift_forces = watch.finger_forces(context)
    lift_time = max(MIN_MOVE_TIME, params.lift_height / LIFT_SPEED)
    source.set_arm(through(context.get_time(), [lift_time / (LIFT_WAYPOINTS - 1)] * (LIFT_WAYPOINTS - 1), q))
    sim.simulator.AdvanceTo(source.arm.end_time() + params.lift_hold)
    plant_context = cell.plant.GetMyContextFromRoot(context)
    rise = float(cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body).translation()[2]) - z0
    slip = watch.slip
    watch.slip_from = None
    result.lift_record = watch.lift_record
    return rise >= LIFTED_FRACTION * params.lift_height, rise, slip


def _held_part(sim: _Simulation, plan: ExecutionPlan, params: ExecutionParams, grasp: np.ndarray) -> HeldPart:
    """The simulation handed on after the lift, the palm ``lift_height`` above its grasp pose."""
    X_TH = plan.palm.X_TH.copy()
    X_TH[2, 3] += params.lift_height
    return HeldPart(sim.simulator, sim.station, sim.source, sim.loads, plan, params, sim.source.arm_at(sim.now()),
                    grasp, X_TH, sim.watch)
