"""``--meshcat``, ``--html`` and ``--rate`` for simulate, plan and mission."""

import sys


def add_viz_arguments(p):
    p.add_argument("--meshcat", action="store_true",
                   help="start a Meshcat server, print its URL and play the flight in it")
    p.add_argument("--html", metavar="FILE", default=None,
                   help="write a self-contained HTML replay (opens offline, with a time slider)")
    p.add_argument("--rate", type=float, default=1.0,
                   help="playback rate for --meshcat (1 = real time, 2 = twice as fast)")
    p.add_argument("--wait", type=float, default=10.0, metavar="S",
                   help="with --meshcat, wait up to S s for a browser before playing")


def wanted(args) -> bool:
    return bool(getattr(args, "meshcat", False) or getattr(args, "html", None))


def show(args, t, x, health=None, vehicle=None, world=None, path=None, tree_edges=None,
         delta=None) -> dict:
    """Replay a computed flight in Meshcat (live) and/or write the HTML replay.

    Returns the entries to add to the command's JSON (``meshcat_url``, ``html``).
    """
    if not wanted(args):
        return {}
    if not args.rate > 0:
        raise ValueError(f"--rate {args.rate}: must be > 0")
    from pydrake.geometry import Meshcat

    from ..visualization import draw_tree, replay_flight, wait_for_connection, write_replay
    meshcat = Meshcat()
    out = {}
    if args.meshcat:
        out["meshcat_url"] = meshcat.web_url()
        print(f"Meshcat: {meshcat.web_url()} (open it to watch)", file=sys.stderr)
        wait_for_connection(meshcat, args.wait)
    if tree_edges is not None:
        draw_tree(meshcat, tree_edges, None, altitude=getattr(world, "altitude", None))
    replay_flight(meshcat, t, x, health, vehicle, world=world, path=path, rate=args.rate,
                  realtime=bool(args.meshcat), delta=delta)
    if args.html:
        out["html"] = write_replay(meshcat, args.html)
    if args.meshcat and sys.stdin.isatty():
        input("Press Enter to stop the Meshcat server ")
    return out
