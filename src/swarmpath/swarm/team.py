"""Team rules of the sensing swarm: robots that share one map and spread over its frontier.

With sensing, the paper's followers (Eq. 5.4) move in straight lines towards
their personal best and the leader: behind a wall they stay behind it, and in a
corridor they stand in the leader's way. The team rules move every robot along
ways of the shared map (the believed map: sensed walls blocked, every other
cell free) instead, and differ in where each robot goes:

``frontier`` (the default with sensing)
    The leader (the robot of highest power, i.e. least believed goal distance)
    walks down the repaired goal field, as one D* Lite robot would. Every other
    robot is sent to a *frontier cell* (a known free cell beside an unknown one)
    of its own. Half the robots are *seekers*: for them the frontier cells are
    ranked by the believed length of the way to the goal through them (the path
    length from the nearest free seeker plus the believed goal distance from the
    cell). The other half are *scouts*, ranked by the path length alone (the
    nearest frontier cells, Yamauchi's rule), so that some robots always look
    beyond the most promising ways, for the way round a comb's far end. Cells are
    taken best first, no two within :data:`SPACING` cells (path length) of each
    other, each by the free robot nearest it (path length). So the robots look,
    at once, into the ways that a single robot would try one after the other: a
    dead end is seen closed by the robot sent there while the others go on, and
    a robot that finds a better way becomes the leader. A robot keeps its frontier cell while it is still a frontier
    cell and its way there is open; its way is re-planned when a wall is found
    on it. Robots left without a frontier cell walk down the goal field.
``dstar``
    Every robot walks down the goal field: N D* Lite robots sharing one map.
``nearest``
    Every robot walks to its nearest frontier cell until some robot has sensed
    the goal cell, then down the goal field: the nearest-frontier exploration of
    Yamauchi (1998), with N robots sharing one map.

*Moves.* Each robot scores its nine moves (staying and the eight neighbours,
only those :meth:`~swarmpath.sensing.LocalWorld.legal_bits_at` allows now) by
how far they leave it from where it is going, and the moves are resolved in
rounds by the claim rule of the swarm's step (:func:`resolve`:
a cell to the first robot in priority order, no two robots in one cell, no
swaps, no crossing diagonals), the leader first, then the others by their
believed goal distance. A robot standing on the cell the leader wants next is
made to step aside (staying is not among its choices), so followers never hold
the leader up in a corridor. Every robot obeys the motion rules of
:mod:`swarmpath.swarm.motion` at every step and enters only cells sensed at
that step.

Only what the robots sensed is used: the belief's known cells, its believed
walls and the field repaired on it. No random numbers are drawn.
"""

from __future__ import annotations

import math

import numpy as np

from ..cells import MOVE_COST, MOVES, STAY
from ..kernels.team_search import descend, team_search

#: The team rules (see the module docstring).
TEAM_RULES = ("frontier", "dstar", "nearest")
#: ``frontier``: two robots' frontier cells are more than this far apart (path length, cells).
SPACING = 4
#: ``frontier``: steps between two reviews of the frontier cells, and between two when a robot's
#: frontier cell is gone (the robot walks down the goal field until it is dealt a new one).
REVIEW_EVERY = 4
LOST_EVERY = 1
#: ``frontier``: the frontier cells nearest the free robots (path length) that are ranked at a review,
#: per free robot.
CANDIDATES = 4
#: ``frontier``: rounds of dealing frontier cells at a review (a robot whose nearest frontier
#: cells went to others is dealt one in the next round).
PASSES = 3
#: ``frontier``: every second robot is a scout (odd indices): it is dealt the frontier cells nearest it
#: whatever their goal distance, while the others, the seekers, are dealt the most promising ones.
SCOUT_EVERY = 2
#: A way to a frontier cell has at most this many cells (a farther frontier cell is not dealt).
MAX_WAY = 4096

_SQRT2 = math.sqrt(2.0)


def frontier_mask(known: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """bool ``(H, W)``: known, believed free cells with an unknown 4-neighbour (the definition that
    :attr:`Team.frontier`, kept step by step, is held to).

    >>> k = np.array([[1, 1, 0], [1, 1, 0]], bool)
    >>> frontier_mask(k, np.zeros((2, 3), bool)).astype(int).tolist()
    [[0, 1, 0], [0, 1, 0]]
    """
    unknown = ~known
    near = np.zeros_like(known)
    near[1:, :] |= unknown[:-1, :]
    near[:-1, :] |= unknown[1:, :]
    near[:, 1:] |= unknown[:, :-1]
    near[:, :-1] |= unknown[:, 1:]
    return known & ~blocked & near


def _octile(ax, ay, bx, by):
    dx, dy = np.abs(ax - bx), np.abs(ay - by)
    return np.maximum(dx, dy) + (_SQRT2 - 1.0) * np.minimum(dx, dy)


class Team:
    """The state of a team rule between steps: every robot's frontier cell and its way there.

    Parameters
    ----------
    rule : {"frontier", "dstar", "nearest"}
    shape : (H, W)
    n : int
        Robots.
    rounds : int
        Rounds of the move resolution.
    """

    def __init__(self, rule: str, shape: tuple[int, int], n: int, rounds: int):
        self.rule, self.shape, self.n, self.rounds = rule, shape, n, rounds
        h, w = shape
        self._dist = (np.full(h * w, np.inf), np.full(h * w, np.inf))  # two scratch searches
        self._touched = (np.empty(h * w, dtype=np.int64), np.empty(h * w, dtype=np.int64))
        self._count = [0, 0]
        self._no_marks = np.zeros(1, dtype=bool)
        self._way_buf = np.empty(MAX_WAY, dtype=np.int64)
        self.target = np.full(n, -1, dtype=np.int64)  # flat frontier cell, -1: none
        self.ways: list[np.ndarray | None] = [None] * n
        self.covers: list[np.ndarray | None] = [None] * n  # the cells near each robot's frontier cell
        self.at = np.zeros(n, dtype=np.int64)  # index into the robot's way of its cell
        self._reviewed = -REVIEW_EVERY
        self._occ = np.full((h, w), -1, dtype=np.int32)
        #: bool ``(H * W,)``: the frontier cells of the shared map (known, believed free, beside an
        #: unknown 4-neighbour), renewed by :meth:`observe`
        self.frontier = np.zeros(h * w, dtype=bool)

    # --- the frontier, kept up to date --------------------------------------------------------
    def observe(self, known: np.ndarray, blocked: np.ndarray, cells: np.ndarray) -> None:
        """The shared map changed at ``cells`` (flat; the cells sensed this step): renew :attr:`frontier`
        there and at their 4-neighbours, the only cells whose frontier status can have changed."""
        h, w = self.shape
        c = np.asarray(cells, dtype=np.int64)
        if len(c) == 0:
            return
        x = c % w
        c = np.concatenate([c, c[x > 0] - 1, c[x < w - 1] + 1, c[c >= w] - w, c[c < (h - 1) * w] + w])  # repeats: same value
        kn, bl = known.reshape(-1), blocked.reshape(-1)
        x, y = c % w, c // w
        near = np.zeros(len(c), dtype=bool)
        for ok, nb in ((x > 0, c - 1), (x < w - 1, c + 1), (y > 0, c - w), (y < h - 1, c + w)):
            near |= ok & ~kn[np.where(ok, nb, c)]
        self.frontier[c] = kn[c] & ~bl[c] & near

    # --- searches ----------------------------------------------------------------------------
    def _search(self, blocked, sources, offsets, stop=-1, bound=np.inf, aim=False, scratch=0, marks=None,
                need=0) -> np.ndarray:
        """A :func:`team_search` in scratch ``scratch`` (0 or 1); returns its distances, valid until the
        next search in the same scratch."""
        d, t = self._dist[scratch], self._touched[scratch]
        d[t[:self._count[scratch]]] = np.inf
        self._count[scratch] = team_search(blocked, np.asarray(sources, dtype=np.int64),
                                           np.asarray(offsets, dtype=np.float64), int(stop), float(bound),
                                           bool(aim), self._no_marks if marks is None else marks, int(need),
                                           d, t)
        return d

    def _cover(self, blocked, cell: int) -> np.ndarray:
        """The cells (flat) within :data:`SPACING` of ``cell`` by path length."""
        d = self._search(blocked, [cell], [0.0], bound=SPACING, scratch=1)
        t = self._touched[1][:self._count[1]]
        return t[d[t] <= SPACING]

    def _way(self, blocked, target: int, cell: int) -> np.ndarray | None:
        """The cells from ``cell`` to ``target`` (flat), both included, on the believed map; None if cut
        off or longer than :data:`MAX_WAY` cells."""
        d = self._search(blocked, [target], [0.0], stop=cell, aim=True, scratch=1)
        if not math.isfinite(d[cell]):
            return None
        k = descend(blocked, d, cell, MAX_WAY, self._way_buf)
        return self._way_buf[:k].copy() if self._way_buf[k - 1] == target else None

    # --- the frontier rule's deal ------------------------------------------------------------
    def review(self, step: int, pos: np.ndarray, leader: int, blocked: np.ndarray,
               goal_distance: np.ndarray) -> None:
        """``frontier``: keep the frontier cells still frontier, deal the others' (module docstring)."""
        h, w = self.shape
        flat_pos = pos[:, 1] * w + pos[:, 0]
        fr = self.frontier
        lost = np.zeros(self.n, dtype=bool)
        for i in range(self.n):
            t = self.target[i]
            if i == leader or t < 0:
                continue
            way = self.ways[i]
            if not fr[t] or way is None or self._way_blocked(way, blocked) or flat_pos[i] == t:
                lost[i] = True
        if leader >= 0:
            self.target[leader] = -1
            self.ways[leader] = None
        self.target[lost] = -1
        for i in np.flatnonzero(lost):
            self.ways[i] = None
        if step - self._reviewed < (LOST_EVERY if lost.any() else REVIEW_EVERY):
            return
        self._reviewed = step
        taken = np.zeros(h * w, dtype=bool)  # within SPACING (path length) of a robot's frontier cell
        for i in np.flatnonzero(self.target >= 0).tolist():  # each kept cell's neighbourhood, as dealt
            taken[self.covers[i]] = True
        n_frontier = int(np.count_nonzero(fr))
        goal_flat = goal_distance.reshape(-1)
        scout = np.arange(self.n) % SCOUT_EVERY == SCOUT_EVERY - 1
        if n_frontier == 0:
            return
        done = [False, False]  # the seekers, the scouts: no cell to deal them any more
        for p in range(2 * PASSES):  # the seekers' round, then the scouts'
            seekers = p % 2 == 0
            if done[1 - seekers]:
                continue
            group = (self.target < 0) & (scout != seekers)
            if 0 <= leader < self.n:
                group[leader] = False
            free = np.flatnonzero(group)
            if len(free) == 0:
                done[1 - seekers] = True
                continue
            robot_at = dict(zip(flat_pos[free].tolist(), free.tolist()))
            # path length from the nearest free robot, as far as enough frontier cells
            d = self._search(blocked, flat_pos[free], np.zeros(len(free)), marks=fr,
                             need=min(CANDIDATES * len(free), n_frontier))
            t = self._touched[0][:self._count[0]]
            cf = t[fr[t]]
            cost = d[cf] + (goal_flat[cf] if seekers else 0.0)
            ok = np.isfinite(cost) & np.isfinite(goal_flat[cf])
            if not ok.any():
                done[1 - seekers] = True
                continue
            cf, cost = cf[ok], cost[ok]
            dealt = False
            for j in np.lexsort((cf, cost)).tolist():
                if taken[cf[j]]:
                    continue
                k = descend(blocked, d, int(cf[j]), MAX_WAY, self._way_buf)
                i = robot_at.pop(int(self._way_buf[k - 1]), -1)
                if i < 0:  # its nearest robot has a frontier cell already: for the next pass
                    continue
                self.target[i], self.ways[i], self.at[i] = cf[j], self._way_buf[:k][::-1].copy(), 0
                self.covers[i] = self._cover(blocked, int(cf[j]))
                taken[self.covers[i]] = True
                dealt = True
                if not robot_at:
                    break
            done[1 - seekers] = not dealt

    def _way_blocked(self, way: np.ndarray, blocked: np.ndarray) -> bool:
        return bool(blocked.reshape(-1)[way].any())

    # --- scores -------------------------------------------------------------------------------
    def _descent_scores(self, field: np.ndarray, cand: np.ndarray, legal: np.ndarray, here: np.ndarray,
                        rows: np.ndarray) -> np.ndarray:
        """Scores of walking down ``field`` ``(H, W)``: move cost plus the field at the target; staying
        scores the field here plus one step."""
        h, w = self.shape
        cx = np.clip(cand[rows, :, 0], 0, w - 1)
        cy = np.clip(cand[rows, :, 1], 0, h - 1)
        f = field[cy, cx]
        f = np.where(np.isfinite(f), f, 1e12)
        s = MOVE_COST[None, :] + f
        own = field[here[rows, 1], here[rows, 0]]
        s[:, STAY] = np.where(np.isfinite(own), own, 1e12) + 1.0
        return s

    def scores(self, pos: np.ndarray, leader: int, legal_bits: np.ndarray, goal_distance: np.ndarray,
               blocked: np.ndarray, goal_known: bool, step: int) -> np.ndarray:
        """float ``(n, 9)``: every robot's score of every move (lower is better; inf: not allowed)."""
        n = self.n
        h, w = self.shape
        cand = pos[:, None, :] + MOVES[None, :, :]
        legal = ((legal_bits.astype(np.int64)[:, None] >> np.arange(9)) & 1).astype(bool)
        score = np.empty((n, 9))
        everyone = np.arange(n)
        if self.rule == "dstar" or (self.rule == "nearest" and goal_known):
            score[:] = self._descent_scores(goal_distance, cand, legal, pos, everyone)
        elif self.rule == "nearest":
            if self.frontier.any():
                ff = np.flatnonzero(self.frontier)
                d = self._search(blocked, ff, np.zeros(len(ff))).reshape(h, w)
                score[:] = self._descent_scores(d, cand, legal, pos, everyone)
            else:
                score[:] = self._descent_scores(goal_distance, cand, legal, pos, everyone)
        else:
            self.review(step, pos, leader, blocked, goal_distance)
            walkers = np.flatnonzero(self.target < 0)
            score[walkers] = self._descent_scores(goal_distance, cand, legal, pos, walkers)
            flat_pos = pos[:, 1] * w + pos[:, 0]
            for i in np.flatnonzero(self.target >= 0).tolist():
                way = self.ways[i]
                k = self.at[i]
                if k + 1 < len(way) and way[k + 1] == flat_pos[i]:
                    k += 1
                elif way[k] != flat_pos[i]:  # pushed off its way: find the way again
                    hit = np.flatnonzero(way == flat_pos[i])
                    if len(hit):
                        k = int(hit[-1])
                    else:
                        self.ways[i] = way = self._way(blocked, int(self.target[i]), int(flat_pos[i]))
                        k = 0
                        if way is None:
                            self.target[i] = -1
                            score[i] = self._descent_scores(goal_distance, cand, legal, pos, np.array([i]))[0]
                            continue
                self.at[i] = k
                nxt = way[min(k + 1, len(way) - 1)]
                ny, nx = divmod(int(nxt), w)
                d = _octile(cand[i, :, 0], cand[i, :, 1], nx, ny)
                d[STAY] = d[STAY] + 0.5
                score[i] = d
        score[~legal] = np.inf
        # the leader's next cell: whoever stands there steps aside
        if 0 <= leader < n:
            m = int(np.argmin(score[leader]))
            if m != STAY:
                tx, ty = pos[leader] + MOVES[m]
                hit = np.flatnonzero((pos[:, 0] == tx) & (pos[:, 1] == ty))
                for j in hit.tolist():
                    if j != leader and np.isfinite(score[j, 1:]).any():
                        score[j, STAY] = np.inf
        return score

    def step(self, pos: np.ndarray, leader: int, score: np.ndarray, goal_distance: np.ndarray) -> np.ndarray:
        """The robots' new cells ``(n, 2)`` after resolving ``score``'s moves in priority order."""
        n = self.n
        g = goal_distance[pos[:, 1], pos[:, 0]]
        g = np.where(np.isfinite(g), g, np.inf)
        rank = np.lexsort((np.arange(n), g, np.arange(n) != leader))  # the leader, then by distance
        p = pos[rank]
        occ = self._occ
        occ[p[:, 1], p[:, 0]] = np.arange(n, dtype=np.int32)
        new = p.copy()
        moved = np.zeros(n, dtype=bool)
        cand = p[:, None, :] + MOVES[None, :, :]
        resolve(np.arange(n), cand, score[rank], p, new, moved, occ, self.rounds)
        occ[new[:, 1], new[:, 0]] = -1
        out = np.empty_like(pos)
        out[rank] = new
        return out


__all__ = ["MAX_WAY", "REVIEW_EVERY", "SPACING", "TEAM_RULES", "Team", "frontier_mask"]


def resolve(robots, cand, score, prev, new, moved, occupancy, rounds) -> None:
    """Move ``robots`` (sorted indices) to their best free candidates in rounds, in place.

    ``cand`` int ``(k, 9, 2)`` and ``score`` float ``(k, 9)`` (lower is better, inf: not
    allowed) are each robot's nine cells and their scores; ``prev`` ``(n, 2)`` the cells
    before the step, ``new`` ``(n, 2)`` and ``moved`` ``(n,)`` what this step has done so far,
    ``occupancy`` ``(H, W)`` the robot index on every cell now (-1: empty). A cell goes to
    the lowest index among the robots that want it; a robot whose better cell is held may
    wait for the next round; no two robots swap or cross diagonals."""
    h, w = occupancy.shape
    active = np.ones(len(robots), dtype=bool)
    diag = (MOVES[:, 0] != 0) & (MOVES[:, 1] != 0)
    for _ in range(rounds):
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        ids = robots[idx]
        c = cand[idx]  # (a, 9, 2)
        s = score[idx].copy()
        cx = np.clip(c[..., 0], 0, w - 1)
        cy = np.clip(c[..., 1], 0, h - 1)
        holder = occupancy[cy, cx]  # (a, 9)
        held = (holder >= 0) & (holder != ids[:, None])
        # crossing: the other diagonal of the block was travelled this step
        x0 = prev[ids, 0][:, None]
        y0 = prev[ids, 1][:, None]
        ax = np.broadcast_to(x0, cx.shape)
        ay = np.broadcast_to(y0, cy.shape)
        j1 = occupancy[ay, cx]  # robot now at (x+dx, y)
        j2 = occupancy[cy, ax]  # robot now at (x, y+dy)
        cross = np.zeros_like(held)
        for j, (tx, ty), (fx, fy) in ((j1, (cx, ay), (ax, cy)), (j2, (ax, cy), (cx, ay))):
            jj = np.where(j >= 0, j, 0)
            came = (j >= 0) & moved[jj] & (prev[jj, 0] == fx) & (prev[jj, 1] == fy)
            cross |= came
        cross &= diag[None, :]
        blocked_now = held | cross
        s_free = np.where(blocked_now, np.inf, s)
        choice = np.argmin(s_free, axis=1)
        # a robot whose better cell is held may wait for the next round
        stay_score = s[:, STAY]
        waiting = (choice == STAY) & (np.where(blocked_now, s, np.inf).min(axis=1) < stay_score)
        settle = (choice == STAY) & ~waiting
        active[idx[settle]] = False
        movers = np.flatnonzero(choice != STAY)
        if len(movers) == 0:
            if not waiting.any():
                break
            continue
        mc = choice[movers]
        tgt = c[movers, mc]  # (k, 2)
        key = tgt[:, 1] * w + tgt[:, 0]
        # one winner per target cell: the lowest robot index (robots is sorted)
        order = np.lexsort((ids[movers], key))
        first = np.ones(len(order), dtype=bool)
        first[1:] = key[order][1:] != key[order][:-1]
        win = np.zeros(len(movers), dtype=bool)
        win[order[first]] = True
        # two winners crossing each other in this round: the lower index goes
        dmask = win & diag[mc]
        if dmask.sum() > 1:
            src = prev[ids[movers]]
            # a diagonal move is identified by its 2x2 block and its orientation
            bx = np.minimum(src[:, 0], tgt[:, 0])
            by = np.minimum(src[:, 1], tgt[:, 1])
            slope = (tgt[:, 0] - src[:, 0]) * (tgt[:, 1] - src[:, 1])  # +1 or -1
            block = (by * w + bx) * 2
            k1 = np.where(dmask, block + (slope > 0), -1)
            k2 = np.where(dmask, block + (slope < 0), -2)
            # a winner loses when the opposite diagonal of its block is taken by a lower index
            srt = np.argsort(k1, kind="stable")
            pos_in = np.searchsorted(k1[srt], k2)
            pos_in = np.clip(pos_in, 0, len(srt) - 1)
            other = srt[pos_in]
            clash = dmask & (k1[other] == k2) & (ids[movers][other] < ids[movers])
            win &= ~clash
        wm = movers[win]
        wid = ids[wm]
        wt = tgt[win]
        occupancy[prev[wid, 1], prev[wid, 0]] = -1
        occupancy[wt[:, 1], wt[:, 0]] = wid
        new[wid] = wt
        moved[wid] = True
        active[idx[wm]] = False

