"""``rotorloss diagrams``: regenerate the rendered system diagrams."""

from ..diagrams import DIAGRAMS_DIR, write_diagrams

NAME = "diagrams"
HELP = ("Render the block diagram of every builder (Drake's GetGraphvizString) as .dot and "
        ".svg (needs Graphviz's dot for the .svg).")
EXAMPLE = "rotorloss diagrams --out diagrams/"


def add_arguments(p):
    p.add_argument("--out", metavar="DIR", default=DIAGRAMS_DIR,
                   help="output directory (default: the repository's diagrams/)")


def run(args, config):
    return {"files": write_diagrams(args.out, config)}


def format_human(r):
    return "\n".join(f"wrote {f}" for f in r["files"])
