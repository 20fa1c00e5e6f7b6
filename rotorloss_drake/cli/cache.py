"""``rotorloss cache``: show or empty the persistent cache (rotorloss_drake.cache)."""

NAME = "cache"
HELP = ("Show (info) or empty (clear) the persistent cache of LQR designs, FLY calibrations "
        "and library flights, swing libraries and prepared mission routes, kept between runs "
        "in the user cache "
        "directory ($ROTORLOSS_CACHE_DIR overrides it).  Entries are keyed on the "
        "configuration and the code's version; a stale or corrupt one is recomputed.")
EXAMPLE = "rotorloss cache clear"


def add_arguments(p):
    p.add_argument("action", choices=("info", "clear"),
                   help="info: where the cache is and what it holds; clear: remove every entry")


def check(args, config, outputs):
    from .checks import Resolved
    return Resolved()  # nothing to resolve


def run(args, config, outputs, resolved):
    from .. import cache
    if args.action == "clear":
        before = cache.clear()
        return {"action": "clear", "directory": before["directory"],
                "removed_entries": before["entries"], "removed_bytes": before["bytes"]}
    return {"action": "info", **cache.info()}


def format_human(r):
    if r["action"] == "clear":
        return (f"removed {r['removed_entries']} cache entries ({r['removed_bytes'] / 1e6:.1f} "
                f"MB) from {r['directory']}")
    lines = [f"cache directory {r['directory']} (format v{r['format']}; "
             f"{'on' if r['enabled'] else 'off: ROTORLOSS_NO_CACHE is set'})",
             f"{r['entries']} entries, {r['bytes'] / 1e6:.1f} MB"]
    for kind, k in r["kinds"].items():
        lines.append(f"  {kind}: {k['entries']} entries, {k['bytes'] / 1e6:.2f} MB")
    if r["compiled_plant_modules"]:
        lines.append(f"compiled plant (codegen/): {', '.join(r['compiled_plant_modules'])}")
    if r["other_formats"]:
        lines.append(f"also in the folder (not read): {', '.join(r['other_formats'])}")
    return "\n".join(lines)
