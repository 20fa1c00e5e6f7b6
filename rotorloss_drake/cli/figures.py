"""``rotorloss figures``: regenerate every paper figure our code produces."""

from ..figures import generate_all

NAME = "figures"
HELP = ("Regenerate the paper's Figs. 2-21 (open loop, equilibria, LQR convergence, position "
        "convergence, RRT trees) as PNG, named after the paper's figure numbers.")
EXAMPLE = "rotorloss figures --out docs/figures"


def add_arguments(p):
    p.add_argument("--out", metavar="DIR", default="figures", help="output directory")
    p.add_argument("--seed", type=int, default=0, help="seed of the RRT figures")


def run(args, config):
    from .progress import progress_bar
    with progress_bar("figures", 14, args.quiet) as bar:
        return {"files": generate_all(args.out, config, args.seed, progress=bar)}


def format_human(r):
    return "\n".join(f"wrote {f}" for f in r["files"])
