"""The layers of :func:`armangle.paths.plan.plan_path`'s dynamic programme: the least cost of
every state of one pose over the reached states of the pose before it, the exact
continuation where the sampled graph breaks, and steps taken out of the graph.

Steps are taken out (:func:`forbid`) where a straight joint segment is found to collide
(``plan_path(collision=)``): the states are kept, and each state with a refused step gets
its best over the others within the bound. Steps are named by their joints, not by indices,
so that they are recognised in a layer computed again and among rescued states.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import _core
from armangle.collision.band import Refusal, refused
from armangle.paths.band import FeasibleBand
from armangle.paths.costs import PathCost
from armangle.paths.graph import States, admissible_states, best_per_target, step_pairs
from armangle.paths.local import Margin
from armangle.paths.start import StartMotion
from armangle.robots import JointLimits, SRSArm

__all__ = ["RESCUE_PER_STATE", "RESCUE_STATES", "Layer", "Refuse", "advance", "chain", "forbid",
           "refuse_steps", "rescue", "take_aux"]

#: Reached states whose exact admissible sets are computed where the sampled graph breaks.
RESCUE_STATES = 200
#: Samples of each of those sets that join the graph.
RESCUE_PER_STATE = 64

#: Which steps (q before (M, 7), q after (M, 7)) are refused, shape (M,).
Refuse = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.bool_]]


def take_aux(aux: NDArray[np.float64] | None, idx: NDArray[np.int64]) -> NDArray[np.float64] | None:
    """A cost's per-state data at the states ``idx`` (None stays None)."""
    return None if aux is None else aux[idx]


class Layer(NamedTuple):
    """One pose's states, its cost's data for them, each state's least cost and its best
    predecessor's index in the layer before (-1: none)."""

    states: States
    aux: NDArray[np.float64] | None
    cost: NDArray[np.float64]
    back: NDArray[np.int64]


def advance(cost: PathCost, prev: Layer, nxt: States, step: NDArray[np.float64],
             back_to: NDArray[np.int64] | None = None) -> Layer:
    """The least cost of each state of ``nxt`` over the reached states of ``prev`` within the
    bound (or only from ``back_to[j]`` when given, for rescued states)."""
    aux = cost.prepare(nxt.q)
    node = cost.node(nxt.q, aux)
    if back_to is None and cost.length_weight is not None:  # compiled, no pairs stored
        keys_from = prev.states.q
        key = int(np.argmax(np.ptp(keys_from, axis=0) / step))
        order = np.argsort(keys_from[:, key], kind="stable")
        node_to = np.zeros(nxt.size) if node is None else node
        best, back = _core.relax(keys_from, prev.cost, order, keys_from[order, key], key, nxt.q, node_to,
                                 step, float(cost.length_weight))
        return Layer(nxt, aux, best, back)
    if back_to is None:
        reached = np.flatnonzero(np.isfinite(prev.cost))
        ia, ib = step_pairs(prev.states.q[reached], nxt.q, step)
        ia = reached[ia]
    else:
        ia, ib = back_to, np.arange(nxt.size)
    c = prev.cost[ia] + cost.step(prev.states.q[ia], take_aux(prev.aux, ia), nxt.q[ib], take_aux(aux, ib))
    if node is not None:
        c = c + node[ib]
    best, back = best_per_target(ia, ib, c, nxt.size)
    return Layer(nxt, aux, best, back)


def rescue(arm: SRSArm, band: FeasibleBand, k: int, prev: Layer, step: NDArray[np.float64],
            limits: JointLimits, resolution: float, margin: Margin) -> tuple[States, NDArray[np.int64], int]:
    """Samples of the exact admissible sets of pose k from the cheapest reached states."""
    reached = np.flatnonzero(np.isfinite(prev.cost))
    reached = reached[np.argsort(prev.cost[reached], kind="stable")][:RESCUE_STATES]
    parts, backs = [], []
    for i in reached:
        s = admissible_states(arm, band.plane, k, prev.states.q[i], step, limits, resolution, margin)
        s = s.take(band.keep(s.pose, s.psi, s.gc))
        if s.size > RESCUE_PER_STATE:  # evenly along the set, its ends kept
            s = s.take(np.unique(np.linspace(0, s.size - 1, RESCUE_PER_STATE).round().astype(np.int64)))
        if s.size:
            parts.append(s)
            backs.append(np.full(s.size, i, np.int64))
    return States.concat(parts), (np.concatenate(backs) if backs else np.zeros(0, np.int64)), len(reached)


def forbid(cost: PathCost, prev: Layer, layer: Layer, refuse: Refuse, step: NDArray[np.float64]
           ) -> tuple[Layer, int]:
    """``layer`` without the steps from ``prev`` that ``refuse`` names: every state with a
    refused step within the bound gets its least cost over the other reached states of
    ``prev`` (inf where none is left); the others keep theirs. Also returns how many steps
    were refused."""
    reached = np.flatnonzero(np.isfinite(prev.cost))
    ia, jb = step_pairs(prev.states.q[reached], layer.states.q, step)
    ia = reached[ia]
    bad = refuse(prev.states.q[ia], layer.states.q[jb])
    if not bad.any():
        return layer, 0
    targets = np.unique(jb[bad])
    keep = np.isin(jb, targets) & ~bad
    ia, jb = ia[keep], jb[keep]
    c = prev.cost[ia] + cost.step(prev.states.q[ia], take_aux(prev.aux, ia), layer.states.q[jb],
                                  take_aux(layer.aux, jb))
    node = cost.node(layer.states.q[jb], take_aux(layer.aux, jb))
    if node is not None:
        c = c + node
    best, back = best_per_target(ia, jb, c, layer.states.size)
    new_cost, new_back = layer.cost.copy(), layer.back.copy()
    new_cost[targets], new_back[targets] = best[targets], back[targets]
    return Layer(layer.states, layer.aux, new_cost, new_back), int(bad.sum())


def refuse_steps(refusals: list[Refusal]) -> Refuse | None:
    """The steps the refusals take out of a layer (None: no refusal)."""
    if not refusals:
        return None

    def refuse(qa: NDArray[np.float64], qb: NDArray[np.float64]) -> NDArray[np.bool_]:
        out = np.zeros(len(qa), dtype=bool)
        for r in refusals:
            out |= refused(r, qa, qb)
        return out

    return refuse


def chain(layers: list[Layer], end: int, q0: NDArray[np.float64],
           start: StartMotion | None) -> tuple[States, NDArray[np.float64], NDArray[np.float64], int]:
    """The graph's path to ``end`` of the last layer (-1: its cheapest state), the joints it
    leaves from, the start motion to there, and the start state's index."""
    if end < 0:
        end = int(np.argmin(layers[-1].cost))
    chain = []
    for layer in reversed(layers[1:]):
        chain.append(end)
        end = int(layer.back[end])
    motion = q0[None] if start is None else start.motion(end)
    idx = chain[::-1]
    path = States.concat([layers[i + 1].states.take(np.array([j])) for i, j in enumerate(idx)])
    return path, motion[-1], motion, end
