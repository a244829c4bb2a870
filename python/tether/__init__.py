"""tether from Python: write a follower (or the leader) in Python and run it in tether's
world, beside the Rust controllers, in one process or as agent processes.

- ``View``: what an agent senses at one step, as numpy arrays;
- ``Decision``: what a controller answers;
- ``serve(controller)``: be one agent of a run the world started (``--agent ID=COMMAND``);
- ``run(scenario, controllers={id: obj}, mode=...)``: run a scenario from Python.

A controller is any object with ``decide(view) -> Decision`` (or a 2-vector), and
optionally ``setup(briefing)``, called once with the run's briefing (a dict: ``agents``,
``params``, ``path``, ``plan``) before the first view. The protocol it speaks is
docs/protocol.md; the code that speaks it is tether's own Rust.
"""

from ._view import View, Decision, STATUS
from ._serve import serve
from ._run import run, Run
from . import _native

ZENOH_PROTOCOL = _native.ZENOH_PROTOCOL
__version__ = _native.VERSION

__all__ = ["View", "Decision", "STATUS", "serve", "run", "Run", "ZENOH_PROTOCOL"]
