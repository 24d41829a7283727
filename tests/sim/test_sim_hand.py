"""The hand's nine axes hold commanded positions; the part rests on the table (hydroelastic contact)."""

from __future__ import annotations

import numpy as np
import pytest

from drakegrasp.scene import hand
from drakegrasp.scene.scenario import PlanarPose, Scenario

pytestmark = pytest.mark.sim

#: Simulated time (s) of the holding test; the finger PD settles in ~10 ms.
HOLD_DURATION = 0.3
#: Largest error (m) of a finger axis at the end: gravity on a Z slide over
#: the PD stiffness is 2e-5 m.
HOLD_TOLERANCE = 5e-5
#: Largest drift (rad) of an arm joint under gravity with the in-plant PD.
ARM_DRIFT_TOLERANCE = 2e-3
#: Largest motion (m) of a part resting on the compliant table.
REST_TOLERANCE = 1e-4
#: Finger moves commanded from the parked positions (m, palm frame).
FINGER_MOVES = np.array([[-0.03, 0.02, -0.02], [0.04, -0.01, -0.05], [0.02, 0.03, -0.08]])


def _simulate(scenario: Scenario, q_hand_offset: np.ndarray, duration: float, then=None, stop=None):
    """Simulate the cell with the fingers commanded to ``q_hand + q_hand_offset`` for ``duration`` s.

    ``then``: optional further (offset, duration) phases, each a new command;
    ``stop(cell, plant_context)`` ends the phases early when it returns True.
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drakegrasp.scene.cell import add_cell

    builder = DiagramBuilder()
    cell = add_cell(builder, scenario)
    q_cmd = cell.q_hand + q_hand_offset
    sources = []
    for model, q in ((cell.arm, cell.q_arm), (cell.hand, q_cmd)):
        source = builder.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(len(q))])))
        builder.Connect(source.get_output_port(), cell.plant.get_desired_state_input_port(model))
        sources.append(source)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    for offset, more in then or ():
        q_cmd = cell.q_hand + offset
        hand_source = sources[1]
        hand_source.get_mutable_source_value(hand_source.GetMyMutableContextFromRoot(
            simulator.get_mutable_context())).set_value(np.concatenate([q_cmd, np.zeros(9)]))
        simulator.AdvanceTo(simulator.get_context().get_time() + more)
        if stop is not None and stop(cell, cell.plant.GetMyContextFromRoot(simulator.get_context())):
            break
    plant_context = cell.plant.GetMyContextFromRoot(simulator.get_context())
    return cell, plant_context, q_cmd


@pytest.mark.parametrize("fingertip", hand.FINGERTIPS)
def test_nine_finger_axes_hold_commanded_positions(fingertip):
    scenario = Scenario(part="part2", pose=PlanarPose(0.0, 0.0, 0.3), fingertip=fingertip)
    cell, context, q_cmd = _simulate(scenario, FINGER_MOVES.reshape(-1), HOLD_DURATION)
    q_hand = cell.plant.GetPositions(context, cell.hand)
    np.testing.assert_allclose(q_hand, q_cmd, atol=HOLD_TOLERANCE)
    np.testing.assert_allclose(cell.plant.GetPositions(context, cell.arm), cell.q_arm, atol=ARM_DRIFT_TOLERANCE)
    # The fingertip frames are where the palm-frame formula puts them.
    palm = cell.plant.GetFrameByName(hand.PALM_BODY, cell.hand)
    for i in range(1, 4):
        tip = cell.plant.GetFrameByName(f"finger{i}", cell.hand)
        p_HF = cell.plant.CalcRelativeTransform(context, palm, tip).translation()
        expected = np.asarray(hand.FINGER_HOMES[i - 1]) + q_cmd[3 * (i - 1):3 * i]
        np.testing.assert_allclose(p_HF, expected, atol=HOLD_TOLERANCE)


@pytest.mark.parametrize("part", ["part3", "plate-holes"])
def test_part_rests_on_the_table_with_hydroelastic_contact(part):
    scenario = Scenario(part=part, pose=PlanarPose(0.02, 0.01, -0.5))
    cell, context, _ = _simulate(scenario, np.zeros(9), 0.2)
    X_TP = cell.plant.EvalBodyPoseInWorld(context, cell.part_body)
    np.testing.assert_allclose(X_TP.translation(), cell.X_TP.translation(), atol=REST_TOLERANCE)
    contact = cell.plant.get_contact_results_output_port().Eval(context)
    assert contact.num_point_pair_contacts() == 0
    assert contact.num_hydroelastic_contacts() >= 1
    total = sum(contact.hydroelastic_contact_info(i).F_Ac_W().translational()[2]
                for i in range(contact.num_hydroelastic_contacts()))
    weight = cell.part_body.default_mass() * 9.81
    assert abs(abs(total) - weight) < 0.05 * weight


#: How far (m) a fingertip pressing on a part's top may sink below it
#: (compliant fingertip and table under the finger's effort limit).
PROBE_SINK_TOLERANCE = 2e-3
#: Guarded move: commanded speed (m/s) and command step (m).
PROBE_SPEED = 0.2
PROBE_STEP = 2e-3
#: Contact force (N) between fingertip and part that ends the guarded move.
PROBE_FORCE = 2.0


@pytest.mark.parametrize("part, fingertip", [("part3", "plain"), ("part1", "grooved")])
def test_a_finger_lowered_onto_the_part_stops_on_its_top(part, fingertip):
    """A guarded move down: finger 1 descends until it feels the part, at the height of the part's top."""
    from drakegrasp import parts

    spec = parts.PARTS[part]
    scenario = Scenario(part=part, pose=PlanarPose(0.0, 0.0, 0.0), fingertip=fingertip, camera_height=0.12)
    # Finger 1 from its parked place (palm x = 0.17 m) to palm x = 0.12 m (T x = 0.12 m: part1's
    # tab at 24 mm, part3's top at 40 mm), then down by the whole Z stroke.
    over = np.zeros(9)
    over[0] = -0.05
    # Down slowly (a guarded move at PROBE_SPEED), in steps of PROBE_STEP: a stiff
    # finger jumping the whole stroke would cross a 1.5 mm sheet within one time step.
    phases = []
    for z in np.arange(PROBE_STEP, hand.FINGER_Z_STROKE + PROBE_STEP / 2, PROBE_STEP):
        down = over.copy()
        down[2] = -z
        phases.append((down, PROBE_STEP / PROBE_SPEED))
    tip_geometries = set()

    def touched(cell, context) -> bool:
        if not tip_geometries:
            tip_body = cell.plant.GetBodyByName("finger1", cell.hand)
            tip_geometries.update(cell.plant.GetCollisionGeometriesForBody(tip_body))
        part_geometries = set(cell.plant.GetCollisionGeometriesForBody(cell.part_body))
        contact = cell.plant.get_contact_results_output_port().Eval(context)
        for i in range(contact.num_hydroelastic_contacts()):
            surface = contact.hydroelastic_contact_info(i).contact_surface()
            pair = {surface.id_M(), surface.id_N()}
            if pair & tip_geometries and pair & part_geometries:
                if np.linalg.norm(contact.hydroelastic_contact_info(i).F_Ac_W().translational()) > PROBE_FORCE:
                    return True
        return False

    cell, context, _ = _simulate(scenario, over, 0.1, then=phases, stop=touched)
    assert touched(cell, context), "the finger never touched the part"
    tip = cell.plant.GetFrameByName("finger1", cell.hand)
    p_T = cell.plant.CalcRelativeTransform(context, cell.table_frame, tip).translation()
    top = spec.height if part == "part3" else 24e-3  # part1: its raised tab under x = 0.12 m
    assert top - PROBE_SINK_TOLERANCE <= p_T[2] <= top + 1e-4
    X_TP = cell.plant.EvalBodyPoseInWorld(context, cell.part_body)
    np.testing.assert_allclose(X_TP.translation()[:2], cell.X_TP.translation()[:2], atol=1e-3)
