"""Concave and non-concave segments of many edges or pieces at once (method.md 1.6).

The same runs, in the same order, as :func:`..edges_from_mask.split_segments` applied to
each sequence of curvatures in turn, computed for all of them together: the sequences are
laid end to end, every run gets a number from a cumulative count of where the labels change
(within a sequence; on a closed edge the run before the first change is the last one, which
wraps past the end), and each run's length, label and extremes are gathered per run number.
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.geometry.edges import CONCAVE, NON_CONCAVE
from drakegrasp.vision.filters import gaussian_filter1d

#: Label of the points of a convex corner (dropped), as in the readable code.
CORNER = -1
#: Slack (in units of s) when the shortest concave run is counted in points, as in
#: :func:`..edges_from_mask.concave_mask`.
RUN_COUNT_SLACK = 1e-9


class Sequences:
    """Sequences of ``lengths`` (> 0) points laid end to end: for every element, its
    sequence, its index within it, and its neighbour ``shift`` places on (cyclically, or -1
    past an end)."""

    def __init__(self, lengths, closed: bool):
        self.lengths = np.asarray(lengths, dtype=np.int64)
        self.closed = closed
        self.starts = np.concatenate([[0], np.cumsum(self.lengths)[:-1]]).astype(np.int64)
        self.seq = np.repeat(np.arange(len(self.lengths)), self.lengths)
        self.local = np.arange(int(self.lengths.sum())) - self.starts[self.seq]
        self.n = self.lengths[self.seq]

    def neighbour(self, shift: int) -> np.ndarray:
        j = self.local + shift
        if self.closed:
            return self.starts[self.seq] + np.mod(j, self.n)
        return np.where((j >= 0) & (j < self.n), self.starts[self.seq] + j, -1)

    def runs(self, label: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Maximal runs of equal ``label``: each element's run number (runs numbered in the
        readable code's order: by sequence, then as :func:`..edges_from_mask.cyclic_runs` or
        ``open_runs`` list them), and every run's first element and length."""
        before = self.neighbour(-1)
        change = np.ones(len(label), dtype=bool)
        has = before >= 0
        change[has] = label[has] != label[before[has]]
        if self.closed:  # an edge without a change is one run from its first point
            changes = np.bincount(self.seq, weights=change, minlength=len(self.lengths))
            change[self.starts[changes == 0]] = True
        count = np.cumsum(change)  # runs begun so far, over all sequences
        first_run = count[self.starts] - change[self.starts]  # runs before each sequence
        total = count[self.starts + self.lengths - 1] - first_run
        run = count - 1 - first_run[self.seq]  # within the sequence, from 0; -1 before the first change
        if self.closed:
            run = np.where(run < 0, total[self.seq] - 1, run)
        offset = np.concatenate([[0], np.cumsum(total)[:-1]])
        run = run + offset[self.seq]
        starts = np.flatnonzero(change)
        length = np.bincount(run, minlength=len(starts))
        return run, starts, length


def widened(flag: np.ndarray, seqs: Sequences, points: int) -> np.ndarray:
    """:func:`..edges_from_mask._widened` of every sequence."""
    out = flag.copy()
    for shift in range(1, points + 1):
        for s in (shift, -shift):
            neighbour = seqs.neighbour(s)
            ok = neighbour >= 0
            if seqs.closed:  # the readable code shifts by at most the edge's own length
                ok &= shift <= seqs.n
            out[ok] |= flag[neighbour[ok]]
    return out


def _smoothed(curvature: np.ndarray, corner: np.ndarray, seqs: Sequences, sigma: float) -> np.ndarray:
    """The normalized convolution of the curvature over the points that are not corners."""
    mode = "wrap" if seqs.closed else "constant"
    weight = (~corner).astype(float)
    out = curvature.copy()
    for start, n in zip(seqs.starts, seqs.lengths):
        if n:
            part = slice(start, start + n)
            with np.errstate(invalid="ignore", divide="ignore"):
                out[part] = (gaussian_filter1d(curvature[part] * weight[part], sigma, mode)
                             / gaussian_filter1d(weight[part], sigma, mode))
    return out


def split_all(curvature: np.ndarray, lengths, params: VisionParams, window: int,
              closed: bool) -> list[list[tuple[str, np.ndarray]]]:
    """:func:`..edges_from_mask.split_segments` (kind, local point indices) of each sequence
    of ``curvature`` (the sequences laid end to end, of ``lengths`` points)."""
    lengths = np.asarray(lengths, dtype=np.int64)
    out = [[] for _ in lengths]
    nonempty = np.flatnonzero(lengths > 0)
    if len(nonempty) == 0:
        return out
    for i, runs in zip(nonempty, _split_nonempty(curvature, lengths[nonempty], params, window, closed)):
        out[i] = runs
    return out


def _split_nonempty(curvature: np.ndarray, lengths: np.ndarray, params: VisionParams, window: int,
                    closed: bool) -> list[list[tuple[str, np.ndarray]]]:
    seqs = Sequences(lengths, closed)
    corner = widened(curvature < -params.kappa_corner(), seqs, params.corner_margin(window))
    smooth = curvature
    if params.curvature_smoothing_points > 0 and len(curvature):
        smooth = _smoothed(curvature, corner, seqs, params.curvature_smoothing_points)
    # concave: runs of kappa > epsilon_exit that reach epsilon, long enough (or a whole edge)
    low = smooth > params.concave_exit_epsilon()
    run, starts, length = seqs.runs(low)
    reaches = np.bincount(run, weights=smooth > params.epsilon(), minlength=len(starts)) > 0
    min_points = math.ceil(params.min_concave_run_length(window) / params.spacing - RUN_COUNT_SLACK)
    whole = closed & (length == seqs.n[starts])
    concave_run = low[starts] & reaches & (whole | (length >= min_points))
    label = np.where(concave_run[run], 1, 0)
    label[corner & (label == 0)] = CORNER
    run, starts, length = seqs.runs(label)
    out = [[] for _ in seqs.lengths]
    for r in np.flatnonzero((label[starts] != CORNER) & (length >= params.min_segment_points)):
        first = int(starts[r])
        s = int(seqs.seq[first])
        n, local = int(seqs.lengths[s]), int(seqs.local[first])
        idx = np.arange(local, local + int(length[r]))
        out[s].append((CONCAVE if label[first] == 1 else NON_CONCAVE, idx % n if closed else idx))
    return out
