"""A follower in a few lines of numpy: step towards the centroid of the agents it senses,
at most ``step`` metres, and away from any closer than ``d_c`` (the collision distance)
or from an obstacle's edge. Not the thesis's controller: a first controller of one's own,
which keeps no link on purpose (on fig3-12 the flock disconnects at the corridor's mouth,
step 26: `summary.json` says which link and where).

    tether-world run fig3-12 --agent 2='python3 examples/python/centroid.py'
"""

import numpy as np

import tether


class Centroid:
    def setup(self, briefing):
        p = briefing["params"]
        self.d_c = p["d_c"]
        self.step = 2 * p["leader_speed"]

    def decide(self, view):
        u = np.zeros(2)
        if len(view.offsets):
            u += view.offsets.mean(axis=0)
            d = np.linalg.norm(view.offsets, axis=1)
            close = d < 2 * self.d_c
            if close.any():
                u -= (view.offsets[close] / d[close, None] ** 2).sum(axis=0) * self.d_c
        for cx, cy, r in view.circles:
            c = np.array([cx, cy])
            gap = np.linalg.norm(c) - r
            if gap < 2 * self.d_c:
                u -= c / np.linalg.norm(c) * (2 * self.d_c - gap)
        n = np.linalg.norm(u)
        if n > self.step:
            u *= self.step / n
        return tether.Decision(u)


if __name__ == "__main__":
    tether.serve(Centroid())
