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


def _simulate(scenario: Scenario, q_hand_offset: np.ndarray, duration: float):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drakegrasp.scene.cell import add_cell

    builder = DiagramBuilder()
    cell = add_cell(builder, scenario)
    q_cmd = cell.q_hand + q_hand_offset
    for model, q in ((cell.arm, cell.q_arm), (cell.hand, q_cmd)):
        source = builder.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(len(q))])))
        builder.Connect(source.get_output_port(), cell.plant.get_desired_state_input_port(model))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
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
