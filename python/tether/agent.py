"""``python -m tether.agent``: an agent process for ``tether-world run --agent ID=COMMAND``.

    python -m tether.agent --controller MODULE:NAME   # NAME() (a class or factory) decides
    python -m tether.agent --pickle FILE              # a pickled controller (tether.run)
    python -m tether.agent --builtin                  # tether's Rust controller, as tether-agent

The run and the id come from the environment the world sets (TETHER_RUN, TETHER_ID, ...).
"""

import argparse
import importlib
import pickle
import sys

from . import _native
from ._serve import _env, serve


def _load(spec):
    module, _, name = spec.partition(":")
    if not name:
        raise SystemExit(f"--controller {spec!r}: expected MODULE:NAME")
    target = getattr(importlib.import_module(module), name)
    made = isinstance(target, type) or (callable(target) and not hasattr(target, "decide"))
    return target() if made else target


def _unpickle(path):
    with open(path, "rb") as f:
        saved = pickle.load(f)
    sys.path[:0] = [p for p in saved["path"] if p not in sys.path]
    return pickle.loads(saved["controller"])


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m tether.agent", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--controller", metavar="MODULE:NAME")
    g.add_argument("--pickle", metavar="FILE")
    g.add_argument("--builtin", action="store_true")
    p.add_argument("--run")
    p.add_argument("--id", type=int)
    a = p.parse_args(argv)
    try:
        if a.builtin:
            run = _env(a.run, "TETHER_RUN")
            if run is None:
                raise ValueError("no --run and TETHER_RUN is not set")
            _native.serve(None, None, run, _env(a.id, "TETHER_ID", int),
                          connect=_env(None, "TETHER_CONNECT"),
                          zenoh_config=_env(None, "TETHER_ZENOH_CONFIG"),
                          keys=_env(None, "TETHER_KEYS"))
        else:
            controller = _load(a.controller) if a.controller else _unpickle(a.pickle)
            serve(controller, run=a.run, id=a.id)
    except (RuntimeError, ValueError) as e:
        print(f"tether.agent: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
