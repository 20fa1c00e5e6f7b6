"""``rotorloss figures``: regenerate every paper figure our code produces."""

from .checks import seed_type

NAME = "figures"
HELP = ("Regenerate the paper's Figs. 2-21 (open loop, equilibria, LQR convergence, position "
        "convergence, RRT trees) as PNG, named after the paper's figure numbers.")
EXAMPLE = "rotorloss figures --out docs/figures"


def add_arguments(p):
    p.add_argument("--out", metavar="DIR", default="figures",
                   help="output directory (created if missing)")
    p.add_argument("--seed", type=seed_type(), default=None,
                   help="seed of the RRT figures (>= 0; default: planner.rrt.seed of --config, 0)")


def check(args, config, outputs):
    from .checks import Resolved
    return Resolved(seed=config.planner.rrt.seed if args.seed is None else args.seed,
                    out_target=outputs.directory("--out", args.out))


def run(args, config, outputs, resolved):
    from ..studies.paper_figures import generate_all
    from .progress import progress_bar
    t = resolved.out_target
    with progress_bar("figures", 14, args.quiet) as bar:
        files = generate_all(outputs.stage(t), config, resolved.seed, progress=bar)
    return {"files": [t.final_of(f) for f in files]}


def format_human(r):
    return "\n".join(f"wrote {f}" for f in r["files"])
