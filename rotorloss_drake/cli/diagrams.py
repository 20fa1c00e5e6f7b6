"""``rotorloss diagrams``: regenerate the rendered system diagrams."""

NAME = "diagrams"
HELP = ("Render the block diagram of every builder (Drake's GetGraphvizString) as .dot and "
        ".svg (needs Graphviz's dot for the .svg).")
EXAMPLE = "rotorloss diagrams --out diagrams/"


def add_arguments(p):
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory, created if missing (default: the repository's "
                        "diagrams/)")


def check(args, config, outputs):
    from ..diagrams import DIAGRAMS_DIR
    from .checks import Resolved
    return Resolved(out_target=outputs.directory("--out", args.out or DIAGRAMS_DIR))


def run(args, config, outputs, resolved):
    from ..diagrams import write_diagrams
    t = resolved.out_target
    return {"files": [t.final_of(f) for f in write_diagrams(outputs.stage(t), config)]}


def format_human(r):
    return "\n".join(f"wrote {f}" for f in r["files"])
