"""The station: named ports; the arm and the nine finger axes follow commands; the part rests on the table."""

from __future__ import annotations

import numpy as np
import pytest

from drakegrasp.cell.scenario import PlanarPose, Scenario
from drakegrasp.hardware import hand, puma
from drakegrasp.hardware.fingertips import FINGERTIPS

pytestmark = pytest.mark.sim

#: The issue's tracking targets after 1 s of simulated time: finger axes within 0.1 mm of the
#: command, arm joints within 1 mrad.
TRACK_DURATION = 1.0
FINGER_TOLERANCE = 1e-4
ARM_TOLERANCE = 1e-3
#: With gravity compensated, an arm holding its posture stays within this (rad) of it.
ARM_HOLD_TOLERANCE = 1e-5
#: Largest motion (m) of a part resting on the compliant table.
REST_TOLERANCE = 1e-4
#: Exported ports and their sizes (None: abstract-valued).
INPUTS = {"puma.position": 6, "hand.position": 9, "applied_spatial_force": None}
OUTPUTS = {"puma.state_estimated": 12, "hand.state_estimated": 18, "palm_camera.rgb_image": None,
           "palm_camera.depth_image": None, "contact_results": None, "body_poses": None, "query_object": None}


def _simulate(station, q_arm, q_hand, duration, then=(), stop=None):
    """Simulate ``station`` with the position inputs fixed at q_arm, q_hand for ``duration`` s, then
    each (q_hand, duration) of ``then``; ``stop(station, context)`` ends those phases early."""
    from pydrake.systems.analysis import Simulator

    context = station.CreateDefaultContext()
    station.GetInputPort("puma.position").FixValue(context, q_arm)
    station.GetInputPort("hand.position").FixValue(context, q_hand)
    simulator = Simulator(station, context)
    simulator.AdvanceTo(duration)
    for q, more in then:
        station.GetInputPort("hand.position").FixValue(context, q)
        simulator.AdvanceTo(context.get_time() + more)
        if stop is not None and stop(station, context):
            break
    return context


def test_station_exports_its_ports_by_name(station_part2_grooved):
    station = station_part2_grooved
    for name, size in INPUTS.items():
        port = station.GetInputPort(name)
        if size is not None:
            assert port.size() == size
    for name, size in OUTPUTS.items():
        port = station.GetOutputPort(name)
        if size is not None:
            assert port.size() == size
    assert station.num_input_ports() == len(INPUTS) and station.num_output_ports() == len(OUTPUTS)


@pytest.mark.parametrize("fingertip", FINGERTIPS)
def test_arm_and_finger_axes_reach_commanded_positions_within_one_second(fingertip, make_cached_station):
    """Commands drawn at random inside the joint ranges, away from the part: the PD servos in the
    plant bring every axis there within the targets."""
    station = make_cached_station(Scenario(part="part2", pose=PlanarPose(0.0, 0.0, 0.3), fingertip=fingertip))
    rng = np.random.default_rng(5 if fingertip == "grooved" else 6)
    cell = station.cell
    q_arm = cell.q_arm + rng.uniform(-0.1, 0.1, 6)
    lo = np.array([lim[0] for i in range(1, 4) for lim in hand.finger_joint_limits(i)])
    hi = np.array([lim[1] for i in range(1, 4) for lim in hand.finger_joint_limits(i)])
    q_hand = rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo))
    q_hand[2::3] = rng.uniform(-0.03, -0.005, 3)  # fingertips stay high above the part
    context = _simulate(station, q_arm, q_hand, TRACK_DURATION)
    x_arm = station.GetOutputPort("puma.state_estimated").Eval(context)
    x_hand = station.GetOutputPort("hand.state_estimated").Eval(context)
    np.testing.assert_array_less(np.abs(x_arm[:6] - q_arm), ARM_TOLERANCE)
    np.testing.assert_array_less(np.abs(x_hand[:9] - q_hand), FINGER_TOLERANCE)
    # The fingertip frames are where the palm-frame formula puts them.
    plant, plant_context = cell.plant, station.plant_context(context)
    palm = plant.GetFrameByName(hand.PALM_BODY, cell.hand)
    for i in range(1, 4):
        tip = plant.GetFrameByName(f"finger{i}", cell.hand)
        p_HF = plant.CalcRelativeTransform(plant_context, palm, tip).translation()
        np.testing.assert_allclose(p_HF, np.asarray(hand.FINGER_HOMES[i - 1]) + q_hand[3 * (i - 1):3 * i],
                                   atol=FINGER_TOLERANCE)


def test_gravity_is_compensated_so_the_arm_holds_its_posture(station_part2_grooved):
    station = station_part2_grooved
    cell = station.cell
    context = _simulate(station, cell.q_arm, cell.q_hand, 0.3)
    q = station.GetOutputPort("puma.state_estimated").Eval(context)[:6]
    np.testing.assert_array_less(np.abs(q - cell.q_arm), ARM_HOLD_TOLERANCE)
    assert len(cell.q_arm) == len(puma.ARM_JOINTS)


@pytest.mark.parametrize("part", ["part3", "plate-holes"])
def test_part_rests_on_the_table_with_hydroelastic_contact(part, make_cached_station):
    station = make_cached_station(Scenario(part=part, pose=PlanarPose(0.02, 0.01, -0.5)))
    cell = station.cell
    context = _simulate(station, cell.q_arm, cell.q_hand, 0.2)
    plant_context = station.plant_context(context)
    X_TP = cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body)
    np.testing.assert_allclose(X_TP.translation(), cell.X_TP.translation(), atol=REST_TOLERANCE)
    contact = station.GetOutputPort("contact_results").Eval(context)
    assert contact.num_point_pair_contacts() == 0
    assert contact.num_hydroelastic_contacts() >= 1
    total = sum(contact.hydroelastic_contact_info(i).F_Ac_W().translational()[2]
                for i in range(contact.num_hydroelastic_contacts()))
    weight = cell.part_body.default_mass() * 9.81
    assert abs(abs(total) - weight) < 0.05 * weight


#: How far (m) a fingertip pressing on a part's top may sink below it
#: (compliant fingertip and table under the finger's effort limit).
PROBE_SINK_TOLERANCE = 2e-3
#: Guarded move: commanded speed (m/s).
PROBE_SPEED = 0.2
#: Contact force (N) between fingertip and part that ends the guarded move.
PROBE_FORCE = 2.0


@pytest.mark.parametrize("part, fingertip", [("part3", "plain"), ("part1", "grooved")])
def test_a_finger_lowered_onto_the_part_stops_on_its_top(part, fingertip):
    """A guarded move down, driven through the station's input by a trajectory source: finger 1
    descends at PROBE_SPEED until it feels the part, at the height of the part's top."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, EventStatus
    from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from drakegrasp.catalog import parts
    from drakegrasp.cell.station import make_station

    spec = parts.PARTS[part]
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(Scenario(part=part, pose=PlanarPose(0.0, 0.0, 0.0),
                                                      fingertip=fingertip, camera_height=0.12)))
    cell = station.cell
    # Finger 1 from its parked place (palm x = 0.17 m) to palm x = 0.12 m (T x = 0.12 m: part1's
    # tab at 24 mm, part3's top at 40 mm), then down by the whole Z stroke at PROBE_SPEED.
    over, down = cell.q_hand.copy(), cell.q_hand.copy()
    over[0] = down[0] = cell.q_hand[0] - 0.05
    down[2] = cell.q_hand[2] - hand.FINGER_Z_STROKE
    times = [0.0, 0.1, 0.1 + hand.FINGER_Z_STROKE / PROBE_SPEED]
    moves = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        times, np.column_stack([cell.q_hand, over, down]))))
    arm = builder.AddSystem(ConstantVectorSource(cell.q_arm))
    builder.Connect(moves.get_output_port(), station.GetInputPort("hand.position"))
    builder.Connect(arm.get_output_port(), station.GetInputPort("puma.position"))
    diagram = builder.Build()
    tip_geometries = set(cell.plant.GetCollisionGeometriesForBody(cell.plant.GetBodyByName("finger1", cell.hand)))
    part_geometries = set(cell.plant.GetCollisionGeometriesForBody(cell.part_body))

    def touched(context) -> bool:
        contact = station.GetOutputPort("contact_results").Eval(station.GetMyContextFromRoot(context))
        for i in range(contact.num_hydroelastic_contacts()):
            info = contact.hydroelastic_contact_info(i)
            pair = {info.contact_surface().id_M(), info.contact_surface().id_N()}
            if pair & tip_geometries and pair & part_geometries:
                if np.linalg.norm(info.F_Ac_W().translational()) > PROBE_FORCE:
                    return True
        return False

    simulator = Simulator(diagram)
    simulator.set_monitor(lambda context: EventStatus.ReachedTermination(diagram, "touched")
                          if touched(context) else EventStatus.DidNothing())
    simulator.AdvanceTo(times[-1])
    context = simulator.get_context()
    assert touched(context), "the finger never touched the part"
    plant_context = cell.plant.GetMyContextFromRoot(context)
    tip = cell.plant.GetFrameByName("finger1", cell.hand)
    p_T = cell.plant.CalcRelativeTransform(plant_context, cell.table_frame, tip).translation()
    top = spec.height if part == "part3" else 24e-3  # part1: its raised tab under x = 0.12 m
    assert top - PROBE_SINK_TOLERANCE <= p_T[2] <= top + 1e-4
    X_TP = cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body)
    np.testing.assert_allclose(X_TP.translation()[:2], cell.X_TP.translation()[:2], atol=1e-3)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_the_fast_pixel_binning_is_the_exact_mean(k):
    from drakegrasp.cell.station_systems import block_means, block_means_exact

    samples = np.random.default_rng(k).integers(0, 256, (48 * k + 1, 64 * k + 1, 4), dtype=np.uint8)
    exact = block_means_exact(samples, k)
    means = samples[:48 * k, :64 * k].reshape(48, k, 64, k, 4).mean(axis=(1, 3))
    np.testing.assert_array_equal(exact, np.rint(means).astype(np.uint8))
    np.testing.assert_array_equal(block_means(samples, k), exact)


def test_servo_gains_come_from_the_scenario_before_the_plant_is_finalized():
    """A softer finger servo set in the scenario is the one the plant uses: it follows a commanded
    move (a stiff one would too), and its following error under a steady load is load over gain."""
    from drakegrasp.cell.scenario import ServoGains
    from drakegrasp.cell.station import make_station

    station = make_station(Scenario(part="square-1", pose=PlanarPose(0.0, 0.0, 0.0),
                                    finger_servo=ServoGains(2.0e4, 300.0)))
    plant, cell = station.cell.plant, station.cell
    gains = [plant.get_joint_actuator(i).get_controller_gains() for i in plant.GetJointActuatorIndices(cell.hand)]
    assert {(g.p, g.d) for g in gains} == {(2.0e4, 300.0)}
    arm = [plant.get_joint_actuator(i).get_controller_gains().p for i in plant.GetJointActuatorIndices(cell.arm)]
    assert arm == [p for p, _ in puma.ARM_PD_GAINS]
    q_hand = cell.q_hand.copy()
    q_hand[2] -= 0.02
    context = _simulate(station, cell.q_arm, q_hand, 0.5)
    assert abs(station.GetOutputPort("hand.state_estimated").Eval(context)[2] - q_hand[2]) < FINGER_TOLERANCE


def test_the_fingertips_meet_the_gridded_contact_mesh_and_nothing_else_of_the_part(station_part2_grooved,
                                                                                   make_cached_station):
    from drakegrasp.cell.contact_mesh import FINGERTIP_CONTACT_GEOMETRY
    from drakegrasp.hardware import package

    def geometries(station):
        cell, plant = station.cell, station.cell.plant
        inspector = station.GetOutputPort("query_object").Eval(station.CreateDefaultContext()).inspector()
        part = {inspector.GetName(g).rpartition("::")[2]: g
                for g in plant.GetCollisionGeometriesForBody(cell.part_body)}
        tips = [g for i in range(1, hand.N_FINGERS + 1)
                for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", cell.hand))]
        palm = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(hand.PALM_BODY, cell.hand))
        return inspector, part, tips, palm

    inspector, part, tips, palm = geometries(station_part2_grooved)
    contact, full = part[FINGERTIP_CONTACT_GEOMETRY], part[package.PART_MESH_COLLISION]
    assert all(not inspector.CollisionFiltered(contact, g) and inspector.CollisionFiltered(full, g) for g in tips)
    assert all(inspector.CollisionFiltered(contact, g) and not inspector.CollisionFiltered(full, g) for g in palm)
    # a cell of 0: the model file's mesh meets the fingertips, as before
    inspector, part, tips, _ = geometries(make_cached_station(Scenario(part="part2", pose=PlanarPose(0.0, 0.0, 0.3),
                                                                       fingertip="grooved", fingertip_contact_cell=0.0)))
    assert FINGERTIP_CONTACT_GEOMETRY not in part
    assert all(not inspector.CollisionFiltered(part[package.PART_MESH_COLLISION], g) for g in tips)
