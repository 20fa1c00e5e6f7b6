"""Fly through the loss of rotor 4 and replay the flight in Meshcat.

The closed loop flies from hover at (0, 0, 3) m to (1.5, -1, 3) m; rotor 4 is
lost at 1 s.  The logged flight is replayed into a Meshcat (its URL is
printed: open it to watch) and saved as a self-contained HTML replay with a
time slider, which opens offline in a browser::

    python examples/replay_in_meshcat.py --html out/replay.html
    python examples/replay_in_meshcat.py --realtime --rate 0.5 --block
"""

import argparse
import sys

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import ERROR_BAND_M, simulate_flight
from rotorloss_drake.visualization import (
    PREFIX,
    create_meshcat,
    draw_delta_ball,
    replay_flight,
    write_replay,
)

START = (0.0, 0.0, 3.0)  # [m]
GOAL = (1.5, -1.0, 3.0)  # [m]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--html", default="out/replay.html", metavar="FILE",
                   help="where to write the HTML replay (default out/replay.html)")
    p.add_argument("--duration", type=float, default=8.0, metavar="S",
                   help="simulated time [s] (default 8)")
    p.add_argument("--failure-time", type=float, default=1.0, metavar="T",
                   help="when rotor 4 is lost [s] (default 1)")
    p.add_argument("--realtime", action="store_true",
                   help="also play the replay live in Meshcat at --rate times real time")
    p.add_argument("--rate", type=float, default=1.0, help="live playback rate (default 1)")
    p.add_argument("--block", dest="block", action="store_true",
                   help="wait for Enter before exiting (keeps the Meshcat server up)")
    p.add_argument("--no-block", dest="block", action="store_false",
                   help="exit when the replay is written (default)")
    p.set_defaults(block=False)
    args = p.parse_args(argv)

    config = Config()
    res = simulate_flight(config, goal=GOAL, start=START,
                          failures=[RotorFailure([4], args.failure_time)], duration=args.duration)
    meshcat = create_meshcat()  # loopback only
    print(f"Meshcat: {meshcat.web_url()}")
    # The goal and the paper's 0.3 m error band around it.
    draw_delta_ball(meshcat, GOAL, ERROR_BAND_M, path=PREFIX + "/goal_band")
    replay_flight(meshcat, res.t, res.x, res.failures, config.vehicle, rate=args.rate,
                  realtime=args.realtime)
    print(f"wrote {write_replay(meshcat, args.html)}: {res.t[-1]:.1f} s of flight, final "
          f"position error {res.metrics['position_error']:.3f} m")
    if args.block:
        input("Press Enter to exit (the Meshcat server stops) ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
