"""The package's import graph (issue 24, docs/architecture.md): no cycles
between modules, and no module imports from a layer above its own.  Every
import counts, at module level or inside a function, read from the source
with ``ast`` (nothing is imported)."""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2] / "rotorloss_drake"

# The layers, lowest first (docs/architecture.md): a module may import from
# its own layer and the ones below.  A module is placed by the longest
# prefix of its dotted name (below rotorloss_drake) listed here.
LAYERS = (
    ("base", ("yamlio", "params", "control.params", "planning.params", "sensors.params",
              "config", "cache", "failure", "failure_cases", "geometry", "drake_compat")),
    ("physics", ("dynamics", "codegen", "plant", "equilibrium", "reduced_attitude",
                 "controllability", "openloop")),
    # The vehicle's Meshcat visualiser is a LeafSystem that builders may add.
    ("systems", ("control", "sensors", "batch", "visualization.style",
                 "visualization.vehicle")),
    ("diagrams", ("builders", "run", "simulate", "diagrams")),
    ("planning", ("planning", "envelope", "roa")),
    ("mission", ("mission",)),
    ("studies and views", ("campaign", "studies", "plotting", "visualization")),
    ("command line", ("cli", "__main__")),
)


def _modules():
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = p.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = p
    return out


MODULES = _modules()


def layer_of(name: str):
    best, level = -1, None
    for i, (_, prefixes) in enumerate(LAYERS):
        for pre in prefixes:
            if (name == pre or name.startswith(pre + ".")) and len(pre) > best:
                best, level = len(pre), i
    return level


def _imports(name: str):
    """The package modules ``name`` imports (package __init__ files left out:
    a name imported from a package resolves to its submodule when one exists)."""
    path = MODULES[name]
    is_pkg = path.name == "__init__.py"
    here = name.split(".") if name else []
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        targets = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here if is_pkg else here[:-1]
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + (node.module.split(".") if node.module else []))
            elif (node.module or "").startswith("rotorloss_drake"):
                mod = node.module[len("rotorloss_drake"):].lstrip(".")
            else:
                continue
            targets = [mod] + [f"{mod}.{a.name}" if mod else a.name for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name[len("rotorloss_drake"):].lstrip(".") for a in node.names
                       if a.name.startswith("rotorloss_drake")]
        for t in targets:
            if t in MODULES and t != name and MODULES[t].name != "__init__.py":
                found.add(t)
    return found


GRAPH = {m: _imports(m) for m in MODULES}


def test_every_module_has_a_layer():
    missing = sorted(m for m in MODULES if m and layer_of(m) is None)
    assert not missing, f"place these modules in LAYERS: {missing}"


def test_no_module_imports_from_a_layer_above_its_own():
    up = [f"{m} ({LAYERS[layer_of(m)][0]}) -> {t} ({LAYERS[layer_of(t)][0]})"
          for m, ts in sorted(GRAPH.items()) if m for t in sorted(ts)
          if layer_of(t) > layer_of(m)]
    assert not up, "imports up the layers:\n" + "\n".join(up)


def test_no_import_cycles():
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in GRAPH.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))
    for m in sorted(GRAPH):
        if m not in index:
            visit(m)
    assert not cycles, f"import cycles: {cycles}"


@pytest.mark.parametrize("text, expected", [("geometry", 0), ("control.params", 0),
                                            ("control.design", 2), ("mission.guard", 5),
                                            ("visualization.vehicle", 2),
                                            ("visualization.live", 6)])
def test_layers_are_placed_by_the_longest_prefix(text, expected):
    assert layer_of(text) == expected


# The modules that import package modules inside functions, and why: each
# buys start-up time for a path a user waits on.  Everywhere else the
# imports sit at the top of the module.
LAZY = {
    "builders": "the visualisation layer (Meshcat, the vehicle's drawing) only when a flight "
                "is drawn: building, simulating and planning never import it "
                "(test_visualization.test_meshcat_is_opt_in)",
    "cli": "the command line: --help and argument errors answer before pydrake, scipy and "
           "matplotlib are imported, and each command imports only what it runs",
    "openloop": "equilibrium (scipy's solvers) only for the equilibrium start of a study; "
                "the CLI's argument checks read the open-loop cases",
    "visualization.replay": "failure (pydrake's systems) only when a replay shows the "
                            "rotors' health; writing the HTML needs neither",
    "roa.flights": "builders (LQR designs, the Drake systems) only when a state is flown; "
                   "`rotorloss roa` checks its arguments with the roa package",
}


def _lazy_imports(name: str):
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    out = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and (
                        node.level or (node.module or "").startswith("rotorloss_drake")):
                    out.add(node.lineno)
    return out


def test_imports_inside_functions_only_where_they_buy_start_up_time():
    def listed(m):
        return any(m == k or m.startswith(k + ".") for k in LAZY)
    found = {m: sorted(_lazy_imports(m)) for m in MODULES if not listed(m)}
    found = {m: lines for m, lines in found.items() if lines}
    assert not found, ("package imports inside functions (move them to the top, or list "
                       f"the module in LAZY with the reason): {found}")
    assert all(any(m == k or m.startswith(k + ".") for m in MODULES) for k in LAZY)
