"""Hover on four rotors, lose a rotor at t = 2 s, and watch the switch recover.

    python examples/fail_rotor_midflight.py --rotors 4 --plot out/midflight
"""

import argparse

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotors", type=int, nargs="+", default=[4])
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--plot", default=None, help="directory for the flight's figures")
    args = ap.parse_args()
    result = simulate_flight(Config(), goal=(0.0, 0.0, 3.0),
                             failures=[RotorFailure(args.rotors, args.time)], duration=12.0)
    m = result.metrics
    print(f"rotors {args.rotors} lost at {args.time} s: altitude lost "
          f"{m['altitude_lost_m']:.2f} m, horizontal excursion {m['horizontal_excursion_m']:.2f} m,"
          f" settled {m['settling_time_after_failure']:.2f} s after the failure, crashed "
          f"{m['crashed']}")
    if args.plot:
        from rotorloss_drake.plotting.closed_loop_figures import plot_flight
        for f in plot_flight(result, args.plot, prefix=("", "", "")):
            print("wrote", f)


if __name__ == "__main__":
    main()
