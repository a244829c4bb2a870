"""``tether.serve``: one agent of a run, its decisions made by a Python controller."""

import os

from . import _native
from ._view import _callables


def _env(value, name, convert=str):
    if value is not None:
        return value
    raw = os.environ.get(name)
    return None if raw in (None, "") else convert(raw)


def serve(controller, run=None, id=None, connect=None, keys=None, zenoh_config=None,
          connect_timeout=10.0):
    """Joins run ``run`` as agent ``id`` and answers every view with
    ``controller.decide(view)`` until the world says stop.

    Each argument not given is read from the environment the world sets when it starts
    the process (``--agent ID=COMMAND``): ``TETHER_RUN``, ``TETHER_ID``, ``TETHER_CONNECT``
    (join over Zenoh at this endpoint, else over iceoryx2 on this host), ``TETHER_KEYS``,
    ``TETHER_ZENOH_CONFIG``. Without an id, the process is the leader. The GIL is released
    while the agent waits. A controller that raises gives no input for that step: the world
    records the fault, naming the exception, and the run goes on.
    """
    run = _env(run, "TETHER_RUN")
    if run is None:
        raise ValueError("tether.serve: no run given and TETHER_RUN is not set")
    id = _env(id, "TETHER_ID", int)
    decide, setup = _callables(controller)
    _native.serve(
        decide,
        setup,
        run,
        id,
        connect=_env(connect, "TETHER_CONNECT"),
        zenoh_config=_env(zenoh_config, "TETHER_ZENOH_CONFIG"),
        keys=_env(keys, "TETHER_KEYS"),
        connect_timeout=float(connect_timeout),
    )
