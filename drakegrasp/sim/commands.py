"""Commanded positions for the station's inputs, as trajectories that Python replaces phase by phase."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem
from pydrake.trajectories import PiecewisePolynomial


def smooth_move(start_time: float, duration: float, q_start, q_end) -> PiecewisePolynomial:
    """A cubic from q_start to q_end over ``duration`` (s), at rest at both ends."""
    q_start, q_end = np.asarray(q_start, float), np.asarray(q_end, float)
    zero = np.zeros((len(q_start), 1))
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [start_time, start_time + max(duration, 1e-3)], np.column_stack([q_start, q_end]), zero, zero)


def linear_move(start_time: float, duration: float, q_start, q_end) -> PiecewisePolynomial:
    """A constant-speed move from q_start to q_end over ``duration`` (s) (a guarded move)."""
    return PiecewisePolynomial.FirstOrderHold([start_time, start_time + max(duration, 1e-3)],
                                              np.column_stack([np.asarray(q_start, float), np.asarray(q_end, float)]))


def through(start_time: float, durations, waypoints) -> PiecewisePolynomial:
    """A smooth path through ``waypoints`` (columns), ``durations`` (s) between them, at rest at both ends."""
    times = start_time + np.concatenate([[0.0], np.cumsum(np.maximum(durations, 1e-3))])
    samples = np.column_stack(waypoints)
    zero = np.zeros((samples.shape[0], 1))
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, samples, zero, zero)


class CommandSource(LeafSystem):
    """Outputs ``puma.position`` (6) and ``hand.position`` (9) from trajectories held here.

    Between phases the caller replaces a trajectory (:meth:`set_arm`, :meth:`set_hand`); before
    its start and after its end a trajectory holds its end values. One source serves one
    simulation at a time (the trajectories are not part of the context).
    """

    def __init__(self, q_arm, q_hand):
        super().__init__()
        self.arm = PiecewisePolynomial(np.asarray(q_arm, float).reshape(-1, 1))
        self.hand = PiecewisePolynomial(np.asarray(q_hand, float).reshape(-1, 1))
        self.DeclareVectorOutputPort("puma.position", len(q_arm), lambda c, o: o.SetFromVector(self.arm_at(
            c.get_time())))
        self.DeclareVectorOutputPort("hand.position", len(q_hand), lambda c, o: o.SetFromVector(self.hand_at(
            c.get_time())))

    @staticmethod
    def _at(trajectory: PiecewisePolynomial, t: float, derivative: int = 0) -> np.ndarray:
        t = min(max(t, trajectory.start_time()), trajectory.end_time())
        if derivative:
            return trajectory.EvalDerivative(t, derivative).ravel()
        return trajectory.value(t).ravel()

    def arm_at(self, t: float) -> np.ndarray:
        return self._at(self.arm, t)

    def hand_at(self, t: float, derivative: int = 0) -> np.ndarray:
        return self._at(self.hand, t, derivative)

    def set_arm(self, trajectory: PiecewisePolynomial) -> None:
        self.arm = trajectory

    def set_hand(self, trajectory: PiecewisePolynomial) -> None:
        self.hand = trajectory
