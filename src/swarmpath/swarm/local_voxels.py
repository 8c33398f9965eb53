"""The sensing swarm in a voxel world: robots that share one sensed map and walk its ways.

The voxel form of :mod:`swarmpath.swarm.local` with the team rules of
:mod:`swarmpath.swarm.team` (``pso`` with ``--sensing R`` on a ``.3dmap``). Every robot
senses (:func:`swarmpath.sensing.sensors.sense3`: the ball of radius ``R``, ``disc``, or the
voxels of it in line of sight, ``los``), the robots share what any of them sensed
(:class:`~swarmpath.sensing.belief.VoxelBelief`: unknown voxels believed free), and
every robot walks down a field of that shared map. *A step* ``t = 0, 1, ...``::

    new = sense(pos, t)                 # 1. every robot senses; the shared map takes it
    goal = distance(believed, goal)     # 2. the goal field searched again when a voxel was found
    frontier = distance(believed, F)    #    blocked; the frontier field when the known voxels grew
    leader = argmin goal[pos]           # 3. the leader: least believed goal distance (then index)
    bits = belief.legal_bits_at(pos)    # 4. the moves allowed now
    pos = resolve(scores(...))          # 5. the robots move, the leader first

*Fields* (step 2) are 26-neighbour distances on the believed map (moves 1, sqrt 2,
sqrt 3, every voxel of a move's box believed free), searched by the bucket Dijkstra of
:mod:`swarmpath.kernels.bucket_search`: the *goal field* from the nearest voxel of the goal
zone (those within the goal tolerance of the goal voxel), the
*frontier field* from every frontier voxel (known, believed free, beside an unknown face
neighbour: :func:`frontier_voxels`). A robot of ``R < sqrt 2`` senses only its face
neighbours, one of ``R < sqrt 3`` no space diagonal, so the fields then use the moves it
can make only (6 or 18 neighbours).

*The rules* (:data:`~swarmpath.swarm.team.TEAM_RULES`, the ``followers`` option):

``frontier``
    The leader and every even-indexed robot (the seekers) walk down the goal field;
    every odd-indexed robot (a scout) walks down the frontier field to the frontier
    voxel nearest it, and down the goal field once no frontier voxel is in reach.
``dstar``
    Every robot walks down the goal field (N D* Lite robots sharing one map).
``nearest``
    Every robot walks down the frontier field until some robot has sensed the goal
    voxel, then down the goal field (Yamauchi's nearest-frontier exploration).

*Moves* (step 5): a robot scores its 27 moves by ``cost + field`` at the target
(staying: the field here plus 1), only those :meth:`~swarmpath.sensing.belief.VoxelBelief.legal_bits_at`
allows now (every voxel of the move's box sensed at this step by some robot and free). The
robots choose in priority order, the leader first, then by the field they walk (least
first, then index), in up to ``rounds`` rounds: each takes its best move whose target is
empty and whose doubled midpoint ``p + q`` no move of this step has taken (two unit moves
meet, swap or cross, exactly when those coincide); a robot whose better voxel is held by
a robot still to move waits for the next round. So no two robots share a voxel, none swap
or cross, every move spans free voxels only, and no robot enters a voxel not sensed now
(by itself, for a move whose box lies within its range: every voxel of that box in sight
of it unless a blocked voxel of the box hides it; by another robot, for a longer one).

*Why the goal is reached.* The leader has the least goal distance ``g`` of all robots, and
its best move lowers ``g`` by the move's cost: that voxel is nearer the goal than every
robot, so it is empty, and the leader moves first. Its move is allowed: every voxel of its
box is within the sensor's reach, so each is sensed now or hidden behind a voxel of the box
that is sensed blocked, and the field was searched after this step's sensing. So the least
``g`` falls by at least 1 each step but for the steps that find a blocked voxel, of which
there are finitely many; the believed walls are real and unknown voxels optimistic, so
while the goal can be reached, ``g`` is finite. When no robot has a finite ``g``, the known
walls alone cut the goal off: ``unreachable`` is a proof.

*Movers* (``problem.walkers`` random walkers and the ``problem.movers`` on tracks,
:class:`~swarmpath.world.movers.Movers`) move once a step after the robots, around them. A
robot senses a voxel a mover covers as blocked (movers hide what is behind them too) until it
senses it free again, tells it from a wall (:attr:`VoxelTeamRun.mover_seen`), and never enters
a voxel a mover covers. The fields count a mover where it is sensed now only (a voxel a mover
was seen on and not sensed since is free for them, as unknown voxels are), so that a mover seen
once never walls a way off for good. With movers the goal is reached as long as they let the
robots by, which the step limit bounds; ``unreachable`` is then decided on the known walls alone
(a second search when no robot has a finite ``g``).

*Why a module of its own.* The 2D sensing swarm repairs its field in place with a kernel
that counts two kinds of moves (:mod:`swarmpath.kernels.repair`), and its legal bits and
team searches unroll the 8 moves (:mod:`swarmpath.sensing.world`, :mod:`swarmpath.kernels.team_search`);
making those any-dimensional would change kernels whose 2D results and speed are pinned.
This module shares the rest: the sensor tables and the believed map
(:func:`swarmpath.sensing.sensors.sense3`), the move table and the search (:mod:`swarmpath.kernels.bucket_search`),
the rule names, the formation (:func:`~swarmpath.swarm.state.formation3`), the motion-rule
checker (:func:`~swarmpath.swarm.motion.check_transition`) and the loop's records
(:class:`~swarmpath.swarm.simulate.Simulation`, :class:`~swarmpath.swarm.simulate.Recording`).
No random numbers are drawn; the fields are searched whole (no bounded repair).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..cells import MOVES3, move_index
from ..errors import InputError
from ..kernels import bucket_search as kv
from ..sensing.belief import VoxelBelief
from ..stop import NEVER, Stop
from .simulate import Recording, Simulation, Stepwise, run_engine
from .state import SwarmState
from .team import TEAM_RULES
from ..world.movers import run_movers
from .motion import check_transition, check_transition_with_movers

_AXES = (MOVES3 != 0).sum(axis=1)
_ALL = Recording()


def frontier_voxels(known: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """bool ``(Z, Y, X)``: known, believed free voxels with an unknown face neighbour.

    >>> k = np.zeros((1, 1, 3), bool); k[0, 0, :2] = True
    >>> frontier_voxels(k, np.zeros_like(k)).astype(int).tolist()
    [[[0, 1, 0]]]
    """
    unknown = ~known
    near = np.zeros_like(known)
    for a in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a], hi[a] = slice(None, -1), slice(1, None)
        near[tuple(lo)] |= unknown[tuple(hi)]
        near[tuple(hi)] |= unknown[tuple(lo)]
    return known & ~blocked & near


def max_axes(sensor) -> int:
    """The most axes a move changes that a robot of ``sensor`` always sees the box of (``R**2 >= 1, 2, 3``)."""
    r2 = sensor.radius ** 2 + 1e-9
    return 3 if r2 >= 3 else (2 if r2 >= 2 else 1)


class VolumeFields:
    """The distance fields of a believed map (module docstring), flat padded ``(Z + 2, Y + 2, X + 2)``.

    Parameters
    ----------
    shape : (Z, Y, X)
    axes : int
        The most axes a move of the fields changes (1, 2 or 3).
    """

    def __init__(self, shape: tuple[int, int, int], axes: int = 3):
        zs, ys, xs = self.shape = tuple(int(v) for v in shape)
        self.dims = (xs, ys, zs)
        offset, cost, box, box_len = kv.move_offsets(self.dims)
        keep = _AXES <= axes
        self.table = (offset[keep], cost[keep], np.ascontiguousarray(box[keep]), box_len[keep])
        self.offset = offset  # every move of MOVES3, for the robots' scores
        self.cost = cost
        n = (zs + 2) * (ys + 2) * (xs + 2)
        self._dist, self._cor, self._state = np.empty(n), np.empty(n, np.uint8), np.empty(n, np.uint8)
        self._cap = 64 * (xs * ys + ys * zs + xs * zs) + 4096

    def flat(self, cells: np.ndarray) -> np.ndarray:
        """int64 ``(n,)``: the flat padded index of every voxel of ``cells`` ``(n, 3)``."""
        xs, ys, _ = self.dims
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
        return ((c[:, 2] + 1) * (ys + 2) + c[:, 1] + 1) * (xs + 2) + c[:, 0] + 1

    def distance(self, blocked: np.ndarray, sources: np.ndarray) -> np.ndarray:
        """float64 ``(N,)`` flat padded: the path length from the nearest of ``sources`` (flat padded)
        over the voxels not ``blocked`` ``(Z, Y, X)``; ``inf`` on walls, padding and cut-off voxels."""
        free = ~blocked
        kv.init_padded(free, free, self._dist, self._cor, self._state)
        kv.search_from(self._dist, self._cor, self._state, np.asarray(sources, dtype=np.int64), -1,
                             *self.table, self._cap)
        out = self._dist.copy()
        out[(out < 0) | (self._state != kv.SETTLED)] = np.inf
        return out


@dataclass(frozen=True, eq=False)
class VoxelTeamRun:
    """What a run of the sensing swarm in a voxel world produced.

    Attributes
    ----------
    sim : Simulation
        ``reason`` (``goal``, ``step_limit`` or ``unreachable``), ``steps``, the leader's voxel
        at every step ``trail`` ``(steps + 1, 3)``, ``leader``, ``visited`` ``(Z, Y, X)``, the
        recorded ``frames`` ``(F, n, 3)`` and ``final`` positions.
    belief : VoxelBelief
        The shared map after the run (``known_at``, ``believed_blocked``).
    arrival : (step, robot) or None
        The first robot at the goal (``problem.at_goal``) and when.
    travelled : float64 ``(n,)``
        Every robot's walked length, voxels (the arriving robot's: at its arrival).
    goal_distance : float64 ``(Z, Y, X)``
        The believed goal distance after the last step (``inf`` on believed walls and cut-off voxels).
    searches : int
        Field searches made.
    seconds : dict
        Seconds by part of the step: ``sense``, ``fields``, ``step``.
    violations : list of str
        With ``validate``, every motion rule broken (:func:`~swarmpath.swarm.motion.check_transition`, and with walkers
        :func:`~swarmpath.swarm.motion.check_transition_with_movers`) and every move not allowed when it was made.
    movers : int64 ``(steps + 1, K, 3)`` or None
        Every mover's anchor voxel at every step (a random walker's voxel; None without movers).
    mover_seen : bool ``(Z, Y, X)``
        Voxels some robot sensed a walker on.
    """

    sim: Simulation
    belief: VoxelBelief
    arrival: tuple[int, int] | None
    travelled: np.ndarray
    goal_distance: np.ndarray
    searches: int
    seconds: dict
    violations: list
    movers: np.ndarray | None = None
    mover_seen: np.ndarray | None = None


def run_voxel_team(problem, cells: np.ndarray, *, followers: str = TEAM_RULES[0], rounds: int = 3,
                   step_limit: int | None = None, recording: Recording = _ALL, validate: bool = False,
                   on_step: Callable[[int, np.ndarray, int], None] | None = None,
                   stop: Stop = NEVER) -> VoxelTeamRun:
    """Run the sensing swarm (module docstring) on the voxel ``problem`` (its ``sensor``) from ``cells`` ``(n, 3)``.

    ``step_limit`` defaults to ``problem.step_limit``; ``on_step(step, positions, leader)`` is
    called after every step (and at step 0); ``stop`` is checked before every step.
    """
    if followers not in TEAM_RULES:
        raise InputError(f"must be one of {', '.join(TEAM_RULES)} with --sensing in a voxel world, got "
                         f"{followers!r}", field="followers")
    sensor = problem.sensor
    if sensor is None:
        raise InputError("the sensing swarm needs a sensor (--sensing R)", field="sensing")
    grid = problem.grid
    truth = np.ascontiguousarray(grid.blocked, dtype=bool)
    shape = truth.shape
    belief = VoxelBelief(truth, sensor)
    fields = VolumeFields(shape, max_axes(sensor))
    pos = np.asarray(cells, dtype=np.int64).reshape(-1, 3).copy()
    n = len(pos)
    limit = problem.step_limit if step_limit is None else int(step_limit)
    goal_mask = problem.goal_mask()
    gx, gy, gz = grid.goal_cell
    goal_src = fields.flat(np.argwhere(goal_mask)[:, ::-1])  # the goal zone: where problem.at_goal holds
    scout = (np.arange(n) % 2 == 1) if followers == "frontier" else np.zeros(n, dtype=bool)
    explore = followers != "dstar"
    seconds = {"sense": 0.0, "fields": 0.0, "step": 0.0}
    state = {"goal": None, "front": None, "known": -1, "searches": 0, "walls": None}
    walkers = run_movers(problem.movers, problem.walkers, truth, np.vstack([cells, [[gx, gy, gz]]]), problem.mover_seed)
    track = [] if walkers is None else [walkers.cells.copy()]
    mover_seen = np.zeros(shape, dtype=bool)

    def sense(p: np.ndarray, step: int) -> None:
        t0 = time.perf_counter()
        found = False
        mask = None if walkers is None else walkers.mask
        for c in p:
            found |= len(belief.sense(c, step, mask)) > 0
        walls = belief.believed_blocked
        if mask is not None:  # a walker counts where it is seen now; elsewhere its voxels are free
            now = belief.sensed_now
            mover_seen[mask & now] = True
            walls = walls & ~(mover_seen & ~now)
            found = state["walls"] is None or not np.array_equal(walls, state["walls"])
            state["walls"] = walls
        t1 = time.perf_counter()
        if found or state["goal"] is None:
            state["goal"] = fields.distance(walls, goal_src)
            state["searches"] += 1
        if explore:
            known = belief.known
            count = int(known.sum())
            if count != state["known"] or (found and mask is not None):
                state["known"] = count
                fr = np.flatnonzero(frontier_voxels(known, walls))
                if len(fr):
                    z, rest = np.divmod(fr, shape[1] * shape[2])
                    y, x = np.divmod(rest, shape[2])
                    state["front"] = fields.distance(walls, fields.flat(np.stack([x, y, z], 1)))
                    state["searches"] += 1
                else:
                    state["front"] = None
        seconds["sense"] += t1 - t0
        seconds["fields"] += time.perf_counter() - t1

    def leader_of(g_here: np.ndarray) -> int:
        return int(np.argmin(g_here))  # the first of least distance (inf everywhere: robot 0)

    travelled = np.zeros(n)
    violations: list[str] = []
    sense(pos, 0)
    now = {"pos": pos, "k": 0, "g": state["goal"][fields.flat(pos)], "arrival": None}
    now["leader"] = leader_of(now["g"])
    occ = np.full(len(state["goal"]), -1, dtype=np.int64)

    def arrived() -> bool:
        at = np.flatnonzero(goal_mask[now["pos"][:, 2], now["pos"][:, 1], now["pos"][:, 0]])
        if len(at):
            now["arrival"] = (now["k"], int(at[0]))
        return len(at) > 0

    def unreachable() -> bool:
        p = now["pos"]
        return not np.isfinite(now["g"]).any() and (walkers is None or not np.isfinite(
            fields.distance(belief.believed_blocked & ~mover_seen, goal_src)[fields.flat(p)]).any())

    def step_once(_rng):
        nonlocal travelled
        p, k, leader = now["pos"], now["k"], now["leader"]
        t0 = time.perf_counter()
        bits = belief.legal_bits_at(p)
        goal_known = bool(belief.known_at[gz, gy, gx] >= 0)
        walk = _walked_fields(followers, n, leader, scout, goal_known, state, fields.flat(p))
        new = _resolve(p, fields, walk, bits, leader, rounds, occ)
        bad = []
        if validate:
            bad = check_transition(truth, p, new)
            for i, d in enumerate((new - p).tolist()):
                if max(map(abs, d)) <= 1 and not int(bits[i]) >> move_index(d) & 1:
                    bad.append(f"robot {i} took move {tuple(d)} from {tuple(p[i].tolist())}, not allowed now")
        if walkers is not None:
            covered = walkers.footprints() if validate else None
            walkers.step(p, new)
            track.append(walkers.cells.copy())
            if validate:
                bad += check_transition_with_movers(truth, p, new, covered, walkers.footprints())
        if validate:
            violations.extend(f"step {k}: {b}" for b in bad)
        travelled += np.sqrt(((new - p) ** 2).sum(axis=1))
        now["k"] = k = k + 1
        now["pos"] = new
        seconds["step"] += time.perf_counter() - t0
        sense(new, k)
        now["g"] = state["goal"][fields.flat(new)]
        now["leader"] = leader_of(now["g"])
        return new, now["leader"]

    def swarm_state() -> SwarmState:
        p = now["pos"]
        return SwarmState(p.copy(), np.zeros((n, 3)), p.copy(), -now["g"], now["leader"], now["k"])

    if on_step is not None:
        on_step(0, pos, now["leader"])
    engine = Stepwise(step_once, swarm_state, arrived=arrived, unreachable=unreachable)
    report = None if on_step is None else (lambda k: on_step(k, now["pos"], now["leader"]))
    sim = run_engine(engine, swarm_state(), None, shape, step_limit=limit, at_goal=None,
                     goal_at_start=arrived(), recording=recording, on_step=report, stop=stop)
    if sim.reason == "step_limit" and unreachable():  # cut off, found at the step limit
        sim = replace(sim, reason="unreachable")
    arrival = now["arrival"]
    zs, ys, xs = shape
    goal = state["goal"].reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1].copy()
    return VoxelTeamRun(sim, belief, arrival, travelled, goal, state["searches"], seconds, violations,
                        None if walkers is None else np.stack(track).astype(np.int64), mover_seen)


def _walked_fields(followers, n, leader, scout, goal_known, state, here) -> list[np.ndarray]:
    """The field each robot walks down this step (module docstring's rules)."""
    goal, front = state["goal"], state["front"]
    if followers == "nearest":
        use_front = np.full(n, not goal_known and front is not None)
    else:
        use_front = scout.copy()
        use_front[leader] = False
        if front is None:
            use_front[:] = False
    if front is not None:
        use_front &= np.isfinite(front[here])  # no frontier voxel in reach: the goal field
    return [front if f else goal for f in use_front.tolist()]


def _resolve(pos: np.ndarray, fields: VolumeFields, walk: list, bits: np.ndarray, leader: int, rounds: int,
             occ: np.ndarray) -> np.ndarray:
    """The robots' new voxels ``(n, 3)``: every robot's scored moves taken in priority order (module docstring)."""
    n = len(pos)
    here = fields.flat(pos)
    offset, cost = fields.offset, fields.cost
    nm = len(offset)
    score = np.empty((n, nm))
    own = np.empty(n)
    for i in range(n):
        f = walk[i]
        score[i] = cost + f[here[i] + offset]
        own[i] = f[here[i]]
        score[i, 0] = own[i] + 1.0
    legal = ((bits.astype(np.int64)[:, None] >> np.arange(nm)) & 1).astype(bool)
    score[~legal] = np.inf
    key = np.where(np.isfinite(own), own, np.inf)
    order = np.lexsort((np.arange(n), key, np.arange(n) != leader)).tolist()
    ranked = [np.argsort(score[i], kind="stable").tolist() for i in range(n)]
    occ[here] = np.arange(n)
    new = here.copy()
    moved = np.zeros(n, dtype=bool)
    settled = np.zeros(n, dtype=bool)
    meets: set = set()
    doubled = 2 * pos
    for r in range(rounds):
        last = r == rounds - 1
        for i in order:
            if settled[i]:
                continue
            held = False
            for m in ranked[i]:
                if m == 0 or not np.isfinite(score[i, m]):
                    settled[i] = not held or last
                    break  # staying is its best move left
                t = here[i] + offset[m]
                if occ[t] >= 0:
                    held |= not settled[occ[t]]
                    continue
                mid = tuple((doubled[i] + MOVES3[m]).tolist())
                if mid in meets:
                    continue
                meets.add(mid)
                occ[here[i]], occ[t] = -1, i
                new[i] = t
                moved[i] = settled[i] = True
                break
        if settled.all():
            break
    occ[new] = -1
    out = pos.copy()
    d = np.flatnonzero(moved)
    out[d] = _cells(new[d], fields.dims)
    return out


def _cells(flat: np.ndarray, dims) -> np.ndarray:
    xs, ys, _ = dims
    z, rest = np.divmod(flat, (xs + 2) * (ys + 2))
    y, x = np.divmod(rest, xs + 2)
    return np.stack([x - 1, y - 1, z - 1], axis=1)


__all__ = ["VolumeFields", "VoxelTeamRun", "frontier_voxels", "max_axes", "run_voxel_team"]
