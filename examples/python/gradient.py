"""The gradient controller of the thesis's reference [2] (thesis 3.2.2), in plain Python and
numpy: the same follower as tether's Rust `--controller gradient` (agent/src/gradient/),
step for step, with the same floating-point operations in the same order, so its
trajectory is the Rust one byte for byte (python/tests/test_gradient.py).

A follower keeps its neighbours' previous positions in a frame of its own (from its
odometry), classifies what it senses (neighbours within D_n, the triplet rules (2.8)-(2.15)
dropping links), updates its link weights (2.18)-(2.20), descends the potential (3.11)
(f1..f4), and cuts the step's length by the bounds of (3.34): u_max, connectivity,
collision, obstacle and line of sight.

    tether-world run fig3-12 --controller gradient \\
        --agent 2='python3 -m tether.agent --controller gradient:Gradient'
"""

import math

import numpy as np

import tether

BACKOFF = 1e-9
ROUNDING = 1e-12


# --- 2-vectors as float pairs: every operation as the Rust code does it -------------------

def add(a, b):
    return (a[0] + b[0], a[1] + b[1])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def scale(k, a):
    return (k * a[0], k * a[1])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


def norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1])


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def unit_or_x(frm, to):
    d = sub(to, frm)
    n = norm(d)
    return (d[0] / n, d[1] / n) if n > 0.0 else (1.0, 0.0)


def powi(x, n):
    """x**n for an integer n, by squaring as LLVM's powi does."""
    r, b, neg = 1.0, abs(n), n < 0
    while True:
        if b & 1:
            r *= x
        b //= 2
        if b == 0:
            break
        x *= x
    return 1.0 / r if neg else r


def closest_point_on_segment(p, a, b):
    ab = sub(b, a)
    len2 = ab[0] * ab[0] + ab[1] * ab[1]
    t = min(max(dot(sub(p, a), ab) / len2, 0.0), 1.0) if len2 > 0.0 else 0.0
    point = add(a, (ab[0] * t, ab[1] * t))
    return point, t, norm(sub(p, point))


def hinge(x):
    return x if x > 0.0 else 0.0


def first_min(values):
    """The first of the smallest (Rust's min_by), or None."""
    best = None
    for v in values:
        if best is None or v[0] < best[0]:
            best = v
    return best


# --- the neighbourhood: triplet rules (2.8)-(2.15) -----------------------------------------

def rule1(j, m, d_c):
    length = norm(j)
    if length == 0.0:
        return False
    phi = abs(cross(j, m)) / length
    neg = (-j[0], -j[1])
    return phi < d_c * math.sin(math.pi / 3.0) and dot(m, j) > 0.0 and dot(sub(m, j), neg) > 0.0


def rule2(i, j, m, p):
    def near_edge(d):
        return p["d_n"] - p["eps_n"] <= d <= p["d_n"]

    d_mi = norm(sub(i, m))
    return (near_edge(norm(sub(j, i))) and near_edge(norm(sub(m, j)))
            and p["d_c"] <= d_mi <= p["d_c"] + p["eps_c"] and cross(sub(i, m), sub(j, m)) > 0.0)


def deactivates(j, m, p):
    i = (0.0, 0.0)
    mutual = all(norm(sub(a, b)) <= p["d_n"] for a, b in ((i, j), (j, m), (m, i)))
    return mutual and (rule1(j, m, p["d_c"]) or rule2(i, j, m, p) or rule2(j, i, m, p))


# --- the potential (3.11): the gradients of f1..f4 at the agent ----------------------------

def grad_f1(links, p):
    n = p["f1_power"]
    g = (0.0, 0.0)
    for pos, w in links:
        u = unit_or_x(pos, (0.0, 0.0))
        e = norm(sub((0.0, 0.0), pos)) - p["d_r"]
        g = add(g, scale(n * w * powi(e, n - 1), u))
    return g


def surface(circle):
    c = circle[:2]
    return norm(sub((0.0, 0.0), c)) - circle[2], unit_or_x(c, (0.0, 0.0))


def grad_f2(circles, p):
    nearest = first_min(surface(c) for c in circles)
    if nearest is None or not nearest[0] < p["d_or"]:
        return (0.0, 0.0)
    h = p["d_or"] - nearest[0]
    return scale(-2.0 * h, nearest[1])


def clearance(x_j, circle):
    c = circle[:2]
    point, t, distance = closest_point_on_segment(c, (0.0, 0.0), x_j)
    return distance - circle[2], scale(1.0 - t, unit_or_x(c, point))


def grad_f3(links, circles, p):
    def hinge_sq(c, w):
        return scale(-2.0 * w * hinge(p["d_lr"] - c[0]), c[1])

    per_link = [(w, first_min(clearance(pos, c) for c in circles)) for pos, w in links]
    per_link = [(w, c) for w, c in per_link if c is not None]
    if p["los_margin"] == "min":
        c = first_min(c for _, c in per_link)
        return (0.0, 0.0) if c is None else hinge_sq(c, 1.0)
    g = (0.0, 0.0)
    for w, c in per_link:
        g = add(g, hinge_sq(c, w))
    return g


def grad_f4(others, cohesion, p):
    g = (0.0, 0.0)
    for x in others:
        h = hinge(norm(sub((0.0, 0.0), x)) - p["d_n"])
        g = add(g, scale(2.0 * cohesion * h, unit_or_x(x, (0.0, 0.0))))
    return g


# --- the bounds of (3.34) -------------------------------------------------------------------

def stay_inside(d, centre, radius):
    b = dot(d, centre)
    c0 = (centre[0] * centre[0] + centre[1] * centre[1]) - radius * radius
    if c0 > 0.0 or radius < 0.0:
        return max(2.0 * b, 0.0)
    root = math.sqrt(b * b - c0)
    return b + root if b >= 0.0 else -c0 / (root - b)


def stay_outside(d, centre, radius):
    b = dot(d, centre)
    c0 = (centre[0] * centre[0] + centre[1] * centre[1]) - radius * radius
    if c0 < 0.0:
        return math.inf if b <= 0.0 else 0.0
    disc = b * b - c0
    if b <= 0.0 or disc < 0.0:
        return math.inf
    return c0 / (b + math.sqrt(disc))


def stay_in_half_plane(d, n, beta):
    nd = dot(n, d)
    return math.inf if nd >= 0.0 else max(-beta, 0.0) / -nd


def swept_line_of_sight(d, q, c, radius):
    if closest_point_on_segment(c, (0.0, 0.0), q)[2] < radius:
        return 0.0
    best = stay_outside(d, c, radius)
    w = sub(c, q)
    length = norm(w)
    if length <= radius:
        return 0.0
    tangent = math.sqrt(length * length - radius * radius)
    sin_b, cos_b = radius / length, tangent / length
    u = (w[0] / length, w[1] / length)
    perp = (-u[1], u[0])
    for sign in (1.0, -1.0):
        e = add(scale(cos_b, u), scale(sign * sin_b, perp))
        den = cross(d, e)
        if abs(den) < 1e-15:
            continue
        s, mu = cross(q, e) / den, cross(q, d) / den
        if s > -ROUNDING and mu >= tangent - ROUNDING:
            best = min(best, max(s, 0.0))
    return best


def step_limit(d, links, agents, circles, p, sequential, u_max):
    con = col = obs = los = math.inf
    for x in links:
        b = (stay_inside(d, x, p["d_n"] - BACKOFF) if sequential
             else stay_inside(d, scale(0.5, x), 0.5 * p["d_n"] - BACKOFF))
        con = min(con, b)
    for x in agents:
        if sequential:
            b = stay_outside(d, x, p["d_c"] + BACKOFF)
        else:
            n = unit_or_x(x, (0.0, 0.0))
            b = stay_in_half_plane(d, n, dot(n, scale(0.5, x)) + 0.5 * p["d_c"] + BACKOFF)
        col = min(col, b)
    for c in circles:
        obs = min(obs, stay_outside(d, c[:2], c[2] + p["d_o"] + BACKOFF))
    for x in links:
        for c in circles:
            radius = c[2] + p["d_l"] + BACKOFF
            centre = c[:2]
            a = unit_or_x(centre, closest_point_on_segment(centre, (0.0, 0.0), x)[0])
            b = stay_in_half_plane(d, a, dot(a, centre) + radius)
            if sequential:
                b = max(b, swept_line_of_sight(d, x, centre, radius))
            los = min(los, b)
    return min(u_max, con, col, obs, los)


# --- the follower ---------------------------------------------------------------------------

class Gradient:
    """A follower of [2]: bounded negative-gradient steps, fresh state at each setup."""

    def setup(self, briefing):
        p = dict(briefing["params"])
        p["c1"] = p["c1_in_force"]
        self.p = p
        self.sequential = briefing["plan"]["update"] == "sequential"
        self.u_max = max(min(p["d_o"] - p["d_l"], p["d_s"] - p["d_o"],
                             0.5 * (p["d_s"] - p["d_c"])), 0.0)
        self.position = (0.0, 0.0)
        self.previous = None  # (own position, {id: position}) at the last step
        self.weights = {}

    def _classify(self, view):
        sensed = {}
        for j, off in zip(view.agents.tolist(), view.offsets.tolist()):
            if all(math.isfinite(c) for c in off) and j not in sensed:
                sensed[j] = tuple(off)
        sensed = sorted(sensed.items())
        d_n = self.p["d_n"]
        neighbours = [(j, o) for j, o in sensed if norm(o) <= d_n]
        others = [o for j, o in sensed if not norm(o) <= d_n]
        active = [(j, o) for j, o in neighbours
                  if not any(deactivates(o, m, self.p) for k, m in neighbours if k != j)]
        return sensed, active, others

    def _moved_away(self, j, offset):
        if self.previous is None or j not in self.previous[1]:
            return False
        own, before = self.previous[0], self.previous[1][j]
        moved = sub(add(self.position, offset), before)
        return dot(moved, sub(before, own)) > 0.0

    def _renormalise(self, n):
        total = sum(self.weights.values())
        if total > 0.0 and math.isfinite(total):
            self.weights = {j: w * (n / total) for j, w in self.weights.items()}
        else:
            self.weights = {j: 1.0 for j in self.weights}

    def _update_weights(self, active, movers):
        n = float(len(active))
        self.weights = {j: self.weights.get(j, 1.0) for j in sorted(active)}
        self._renormalise(n)
        if len(active) < 2 or not movers:
            return
        moving = float(sum(1 for j in movers if j in self.weights))
        for j, w in self.weights.items():
            own = (n - 1.0) / n + 1.0 / n if j in movers else 0.0
            self.weights[j] = min(max(w + own - moving / n, 0.0), n)
        self._renormalise(n)

    def decide(self, view):
        p = self.p
        odo = tuple(view.odometry.tolist())
        if all(math.isfinite(c) for c in odo):
            self.position = add(self.position, odo)
        sensed, active, others = self._classify(view)
        self._update_weights([j for j, _ in active],
                             [j for j, o in active if self._moved_away(j, o)])
        circles = [tuple(c) for c in view.circles.tolist()
                   if all(math.isfinite(v) for v in c[:2]) and math.isfinite(c[2]) and c[2] >= 0.0]
        links = [(o, self.weights.get(j, 0.0)) for j, o in active]
        cohesion = 1.0 if p["cohesion_scale"] == "thesis" and not circles else 0.1
        g = add(add(add(scale(p["c1"], grad_f1(links, p)), scale(p["c2"], grad_f2(circles, p))),
                    scale(p["c3"], grad_f3(links, circles, p))),
                scale(p["c4"], grad_f4(others, cohesion, p)))
        v = (-g[0], -g[1])
        self.previous = (self.position, {j: add(self.position, o) for j, o in sensed})
        u, status = self._bounded(v, [o for _, o in active], [o for _, o in sensed], circles)
        return tether.Decision(np.array(u), status=status)

    def _bounded(self, v, links, agents, circles):
        length = 1.0 * norm(v)
        if not math.isfinite(length):
            return (0.0, 0.0), "fallback"
        if length == 0.0:
            return (0.0, 0.0), "solved"
        d = (v[0] / length, v[1] / length)
        limit = step_limit(d, links, agents, circles, self.p, self.sequential, self.u_max)
        if math.isnan(limit) or limit <= 0.0:
            return (0.0, 0.0), "fallback"
        if limit < length:
            return scale(limit, d), "solved"
        return scale(length / length, v), "solved"


if __name__ == "__main__":
    tether.serve(Gradient())
