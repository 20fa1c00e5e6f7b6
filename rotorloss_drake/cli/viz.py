"""``--meshcat``, ``--host``, ``--html``, ``--rate`` and ``--wait`` for simulate, plan
and mission.

Meshcat is a web server with no authentication: anyone who can reach its
port can watch and change the scene.  It therefore listens on the loopback
interface only (``localhost``) unless ``--host`` asks otherwise, which prints
a warning.  ``--html`` needs a Meshcat instance too - pydrake produces the
static replay with ``Meshcat.StaticHtml()`` from a live recording; there is no
server-less exporter - so it gets a quiet one on localhost, on an ephemeral
port, for the few seconds the replay takes to record.
"""

import re
import sys

from ..visualization.server import create_meshcat
from .checks import MAX_RATE, MAX_WAIT, number

LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "::1")


def add_viz_arguments(p):
    p.add_argument("--meshcat", action="store_true",
                   help="start a Meshcat server (on localhost; see --host), print its URL and "
                        "play the flight in it")
    p.add_argument("--host", metavar="HOST", default=None,
                   help="with --meshcat, the interface Meshcat listens on (default localhost). "
                        "Meshcat has no authentication: '*' or an external address lets "
                        "anyone on that network watch and control it (a warning is printed)")
    p.add_argument("--html", metavar="FILE", default=None,
                   help="write a self-contained HTML replay (opens offline, with a time slider)")
    p.add_argument("--rate", type=number(0.0, MAX_RATE, lo_open=True), default=1.0,
                   help="playback rate for --meshcat (1 = real time, 2 = twice as fast; "
                        f"> 0 and <= {MAX_RATE:g})")
    p.add_argument("--wait", type=number(0.0, MAX_WAIT, unit="s"), default=10.0, metavar="S",
                   help="with --meshcat, wait up to S s for a browser before playing "
                        f"(0-{MAX_WAIT:g})")


def wanted(args) -> bool:
    return bool(getattr(args, "meshcat", False) or getattr(args, "html", None))


def check_host(host) -> None:
    """A --host value: a host name or address, or '*' (all interfaces)."""
    if host is not None and not re.fullmatch(r"\*|[A-Za-z0-9_.:%-]{1,253}", host):
        raise ValueError(f"--host {host[:80]!r}: give a host name or address "
                         "(e.g. localhost, 0.0.0.0, 192.168.1.5) or '*' for all interfaces")


def start_meshcat(host=None, port=None, purpose: str = "watch"):
    """The one Meshcat start of every command (simulate, plan, mission --meshcat
    and live): a server on ``host`` (None: localhost) and ``port`` (None: the
    first free from 7000; 0: any), a warning on stderr for a non-loopback
    host (no authentication), and its URL on stderr, "(open it to PURPOSE)".
    A host or port it cannot listen on is a ValueError naming the option."""
    check_host(host)
    host = host or "localhost"
    try:
        meshcat = create_meshcat(host, port)
    except ValueError as e:
        option = f"--port {port}" if port is not None else f"--host {host}"
        raise ValueError(f"{option}: Meshcat could not listen there "
                         f"({str(e).split('(', 1)[-1]}")
    if host not in LOOPBACK_HOSTS:
        print(f"rotorloss: warning: Meshcat listens on {host} port {meshcat.port()} with "
              "no authentication: anyone who can reach it can watch and control the "
              "flight", file=sys.stderr)
    print(f"Meshcat: {meshcat.web_url()} (open it to {purpose})", file=sys.stderr, flush=True)
    return meshcat


def check_viz_arguments(args, outputs, resolved) -> None:
    """Check --host and --html before any work; with --meshcat, start the
    server now (a bad --host is then an error before any work) and print its
    URL (and the warning for a non-loopback --host) on stderr.  Sets
    ``resolved.html_target`` and ``resolved.meshcat_server``."""
    host = getattr(args, "host", None)
    if host is not None and not args.meshcat:
        raise ValueError(f"--host {host[:80]}: only used with --meshcat")
    check_host(host)
    resolved.html_target = outputs.file("--html", args.html) if args.html is not None else None
    resolved.meshcat_server = start_meshcat(host) if args.meshcat else None


def show(args, resolved, outputs, t, x, health=None, vehicle=None, world=None, path=None,
         tree_edges=None, delta=None, flown_live: bool = False) -> dict:
    """Replay a computed flight in Meshcat (live) and/or write the HTML replay
    (staged; committed with the command's other outputs).  ``flown_live``:
    the browser already watched the simulation itself (``simulate``), so no
    live replay; the HTML is recorded on a quiet local Meshcat.

    Returns the entries to add to the command's JSON (``meshcat_url``, ``html``).
    """
    if not wanted(args):
        return {}
    from ..visualization import draw_tree, replay_flight, wait_for_connection, write_replay
    out = {}
    if args.meshcat:
        out["meshcat_url"] = resolved.meshcat_server.web_url()
    if flown_live:
        if not args.html:
            return out
        meshcat = create_meshcat("localhost", 0)
    else:
        meshcat = resolved.meshcat_server if args.meshcat else create_meshcat("localhost", 0)
        if args.meshcat:
            # plan and mission fly many trial flights before the one they
            # report; simulate falls back here when it could not keep pace.
            print("rotorloss: Meshcat: replaying the computed flight", file=sys.stderr)
            wait_for_connection(meshcat, args.wait)
    if tree_edges is not None:
        draw_tree(meshcat, tree_edges, None, altitude=getattr(world, "altitude", None))
    replay_flight(meshcat, t, x, health, vehicle, world=world, path=path, rate=args.rate,
                  realtime=bool(args.meshcat) and not flown_live, delta=delta)
    if args.html:
        write_replay(meshcat, outputs.stage(resolved.html_target))
        out["html"] = resolved.html_target.final
    return out


def hold_server(resolved) -> None:
    """After the outputs are written: with a live Meshcat (``resolved``, the
    command's check result) and a terminal, keep the server up until Enter
    (or Ctrl-C).  The prompt goes to stderr, so that --json output on stdout
    stays one JSON object."""
    if getattr(resolved, "meshcat_server", None) is None or not sys.stdin.isatty():
        return
    print("Press Enter to stop the Meshcat server ", end="", file=sys.stderr, flush=True)
    try:
        sys.stdin.readline()
    except KeyboardInterrupt:
        print(file=sys.stderr)
