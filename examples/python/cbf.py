"""A control-barrier-function (CBF) follower: one quadratic programme per step, solved with
the `clarabel` Python package: the input nearest a nominal one among those whose next
position keeps every barrier listed below. Not the thesis's controller: a
safety filter over the attraction of gradient.py, written from the view alone.

Symbols (thesis 2.1 and 3.3, read from the briefing's ``params``): ``D_c`` the collision
distance between agents, ``D_n`` the neighbour distance (a link of ``G_n``), ``D_s`` the
sensing range (what the view holds), ``D_o`` the least clearance to an obstacle's surface,
``D_l`` the least clearance of a line of sight, ``u_N`` the leader's speed. Every barrier
is of something the view holds (agents and circles within ``D_s``). Positions are
the agent's own frame: the agent at 0, ``d_j`` the offset of sensed agent ``j``, a sensed
circle at centre ``c`` with radius ``r``. The input ``u`` moves the agent to ``u``.

Barriers (``h >= 0`` is safe), each kept in discrete time, ``h(k+1) >= (1 - gamma) h(k)``:

- collision with each sensed agent ``j``: ``h_c = |d_j| - D_c``. The distance is convex, so
  its linearisation at the current view is a lower bound of it and the constraint
  ``n_j . u >= -gamma h_c / 2``, with ``n_j = -d_j / |d_j|``, takes half the
  responsibility: if ``j`` takes the other half, the new distance is at least
  ``|d_j| - gamma h_c`` whatever the step lengths (the buffered-Voronoi half-plane of
  tether's MPC, with a decay). The leader, which does not avoid anyone, is given the whole
  of it and its worst step: ``n_j . u >= -gamma h_c + u_N``.
- obstacle clearance to each sensed circle: ``h_o = |c| - r - D_o`` (linearised, a lower
  bound again): ``-c / |c| . u >= -gamma h_o``.
- connectivity, keeping the links needed to stay connected within ``D_n`` with a margin:
  the links are the sensed agents within ``R = D_n - margin`` whose link the triplet rules
  (2.8)-(2.15) keep active (gradient.py's classification). Each follower keeps its links
  to higher ids, towards the leader ``N`` (or all its links if it has none such): then
  every follower's chain of kept links climbs to the leader and ``G_n`` stays connected.
  For a kept link, ``h_n = R - |d_j|``, kept exactly as the second-order cone
  ``|d_j - u| <= |d_j| + gamma h_n - v_j``, where ``v_j`` is the farthest ``j`` may move
  in the step (``u_N`` for the leader, ``u_bar`` for a follower): the agent keeps the link
  alone, whatever ``j`` does. A link first seen beyond ``R`` is not constrained: the graph
  was connected without it.
- line of sight of each link within ``R`` (kept by this end or by the other) past each
  sensed circle near it: with ``p`` the point of the segment ``[0, d_j]`` closest to ``c``
  and ``a = (p - c) / |p - c|``, the half-plane barrier ``h_l = a . (0 - c) - r - D_l``,
  so ``a . u >= -gamma h_l``. Both ends of the segment see the same ``p`` and ``a``; when
  both keep their half-plane, the whole new segment clears the circle by ``D_l``.
- the input bound ``|u| <= u_bar`` as a second-order cone, ``u_bar = 1.5 u_N``: the
  thesis's MPC followers have no explicit bound, and a follower must outpace the leader to
  close up (at ``2 u_N`` the worst case ``v_j`` of a follower ahead leaves too little room
  on fig3-12).

The nominal input ``u_nom`` is the negative gradient of the thesis's potential (3.11), as
gradient.py computes it (link weights (2.18)-(2.20) favour the neighbours that move away,
f2 and f3 keep off the walls, f4 draws the flock together), cut to ``u_bar``. The QP in
``u`` (Clarabel's form: ``min 1/2 u'Pu + q'u`` s.t. ``b - Au`` in the cones):

    minimise |u - u_nom|^2  subject to  the half-planes above (nonnegative cone),
                                        the link cones and |u| <= u_bar (second-order cones)

Fallback: if Clarabel does not answer ``Solved`` (the barriers cannot all be kept, or the
solver stopped early), the agent stays put, ``u = 0``, with status ``"fallback"``: while
every ``h >= 0``, that meets each obstacle and line-of-sight constraint and its half of each
follower's collision constraint; only a link may stretch (or the leader come closer).
``self.statuses`` counts the answers and ``self.solve_s`` keeps each solve's time (s).

    tether-world run fig3-13 \\
        --agent 1='python3 -m tether.agent --controller cbf:Cbf' (likewise 2, 3, 4)
"""

import math

import clarabel
import numpy as np
from scipy import sparse

import tether
from gradient import Gradient, add, grad_f1, grad_f2, grad_f3, grad_f4, scale

GAMMA = 0.5  # the barriers' decay rate per step, 0 < gamma <= 1
U_BAR = 1.5  # the input bound, in leader steps: |u| <= U_BAR u_N
MARGIN = 0.05  # m: a kept link stays within R = D_n - MARGIN
LOS_REACH = 0.3  # m: a circle whose clearance to a link is above D_l + this is ignored
EPS = 1e-6  # m: every barrier's distance is kept this much above its limit


class Cbf(Gradient):
    """A follower that filters gradient.py's attraction through one QP of barriers per step."""

    def setup(self, briefing):
        super().setup(briefing)
        p = self.p
        self.leader = int(briefing["agents"])
        self.u_n = p["leader_speed"]
        self.u_bar = U_BAR * p["leader_speed"]
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.statuses = {}
        self.solve_s = []

    def decide(self, view):
        p = self.p
        odo = tuple(view.odometry.tolist())
        if all(math.isfinite(c) for c in odo):
            self.position = add(self.position, odo)
        sensed, active, others = self._classify(view)
        self._update_weights([j for j, _ in active],
                             [j for j, o in active if self._moved_away(j, o)])
        circles = [tuple(c) for c in view.circles.tolist()
                   if all(math.isfinite(v) for v in c) and c[2] >= 0.0]
        links = [(o, self.weights.get(j, 0.0)) for j, o in active]
        cohesion = 1.0 if p["cohesion_scale"] == "thesis" and not circles else 0.1
        g = add(add(add(scale(p["c1"], grad_f1(links, p)), scale(p["c2"], grad_f2(circles, p))),
                    scale(p["c3"], grad_f3(links, circles, p))),
                scale(p["c4"], grad_f4(others, cohesion, p)))
        self.previous = (self.position, {j: add(self.position, o) for j, o in sensed})
        nominal = -np.array(g)
        if not np.all(np.isfinite(nominal)):
            return self._answer(np.zeros(2), "fallback")
        n = np.linalg.norm(nominal)
        if n > self.u_bar:
            nominal *= self.u_bar / n
        self.id = view.id
        u, status = self.filter(nominal, sensed, active, circles)
        return self._answer(u, status)

    def _answer(self, u, status):
        self.statuses[status] = self.statuses.get(status, 0) + 1
        return tether.Decision(u, status=status)

    def filter(self, nominal, sensed, active, circles):
        """The input nearest ``nominal`` that keeps every barrier, and its status."""
        p, g = self.p, GAMMA
        rows, rhs = [], []  # half-planes a . u >= beta, as -a . u + s = -beta, s >= 0
        for j, d in sensed:
            d = np.array(d)
            dist = np.linalg.norm(d)
            if dist == 0.0:
                continue
            h = dist - p["d_c"] - EPS
            beta = -g * h + self.u_n if j == self.leader else -g * h / 2.0
            rows.append(-d / dist)
            rhs.append(beta)
        for cx, cy, r in circles:
            c = np.array([cx, cy])
            dist = np.linalg.norm(c)
            if dist == 0.0:
                continue
            rows.append(-c / dist)
            rhs.append(-g * (dist - r - p["d_o"] - EPS))
        cones = []  # (rho, centre): |centre - u| <= rho
        r_keep = p["d_n"] - MARGIN
        links = [(j, np.array(d)) for j, d in active if np.linalg.norm(d) <= r_keep]
        ahead = [(j, d) for j, d in links if j > self.id]
        for j, d in ahead or links:
            dist = np.linalg.norm(d)
            v = self.u_n if j == self.leader else self.u_bar
            cones.append((dist + g * (r_keep - dist) - v, d))
        for j, d in links:
            for cx, cy, r in circles:
                c = np.array([cx, cy])
                t = min(max(np.dot(c, d) / np.dot(d, d), 0.0), 1.0)
                gap = c - t * d
                clearance = np.linalg.norm(gap)
                if clearance == 0.0 or clearance - r > p["d_l"] + LOS_REACH:
                    continue
                a = -gap / clearance
                rows.append(a)
                rhs.append(-g * (np.dot(a, -c) - r - p["d_l"] - EPS))
        if any(rho < 0.0 for rho, _ in cones):
            return np.zeros(2), "fallback"
        return self._solve(nominal, rows, rhs, cones)

    def _solve(self, nominal, rows, rhs, cones):
        a = [-np.asarray(row) for row in rows]
        b = [-beta for beta in rhs]
        kinds = [clarabel.NonnegativeConeT(len(rows))] if rows else []
        for rho, centre in [(self.u_bar, np.zeros(2))] + cones:
            a += [np.zeros(2), np.eye(2)[0], np.eye(2)[1]]  # s = (rho, centre - u)
            b += [rho, centre[0], centre[1]]
            kinds.append(clarabel.SecondOrderConeT(3))
        P = sparse.csc_matrix(2.0 * np.eye(2))
        A = sparse.csc_matrix(np.array(a))
        solver = clarabel.DefaultSolver(P, -2.0 * nominal, A, np.array(b, dtype=float), kinds,
                                        self.settings)
        s = solver.solve()
        self.solve_s.append(s.solve_time)
        if s.status != clarabel.SolverStatus.Solved:
            return np.zeros(2), "fallback"
        return np.array(s.x), "solved"


if __name__ == "__main__":
    tether.serve(Cbf())
