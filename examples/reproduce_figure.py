"""Reproduce the paper's Figs. 9-11: the relaxed-hover family over lambda.

    python examples/reproduce_figure.py --out out/
"""

import argparse

from rotorloss_drake.equilibrium import minimum_rate_equilibrium, sweep_lambda
from rotorloss_drake.plotting.equilibrium_figures import plot_lambda_sweep


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out")
    args = ap.parse_args()
    eq = minimum_rate_equilibrium([4])
    print(f"lambda of minimum |w|: {eq.lam:.3f} (paper 0.82), |w| = {eq.omega_norm:.2f} rad/s "
          f"(paper 18.60), n = {eq.n.round(3)}, w = {eq.omega_body.round(2)}")
    for f in plot_lambda_sweep(sweep_lambda([4]), eq.lam, args.out):
        print("wrote", f)


if __name__ == "__main__":
    main()
