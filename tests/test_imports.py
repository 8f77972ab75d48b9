"""The package's import graph: no circle, nothing below the command line imports it, and each module imports only
the layers below its own (docs/architecture.md, "The map": ``LAYER`` below is that table as data).

Every import statement of every module counts, those inside functions included (only ``if TYPE_CHECKING:``
blocks are left out: they never run), and so do the modules ``cli`` loads through importlib (its ``COMMANDS``).
Importing ``a.b.c`` also runs the packages ``a`` and ``a.b``; those implicit edges are left out, as Python
initialises a parent package before its children without a circle.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import pkgutil
from pathlib import Path

import inchworm_mj
from inchworm_mj.cli import COMMANDS, build_parser


def package_modules() -> dict[str, Path]:
    """Every module of the installed package (wherever it was installed from), by name, with its source (the Python
    modules: not the plugin library, inchworm_mj/plugin/*.so, which pkgutil lists too, as an extension module)."""
    names = ["inchworm_mj"] + [m.name for m in pkgutil.walk_packages(inchworm_mj.__path__, "inchworm_mj.")]
    found = {name: Path(importlib.util.find_spec(name).origin) for name in names}
    return {name: path for name, path in found.items() if path.suffix == ".py"}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imported_names(module: str, path: Path) -> set[str]:
    """Dotted names the module's source imports (``from a import b`` gives ``a.b``: the module ``a.b``, or a name in
    ``a``, which :func:`import_graph` resolves to ``a``; a package that only hands out its submodules is the
    implicit edge left out)."""
    is_package = path.name == "__init__.py"
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = module.split(".")
                keep = len(parts) - node.level + (1 if is_package else 0)
                base = ".".join(parts[:keep] + ([base] if base else []))
            found.update(f"{base}.{a.name}" for a in node.names)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "import_module"):
            arg = node.args[0] if node.args else None
            if isinstance(arg, ast.Constant):
                found.add(arg.value)
            elif module != "inchworm_mj.cli":  # the CLI's own is COMMANDS, counted below
                raise AssertionError(f"{module}: import_module of a computed name the graph cannot follow")
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports."""
    modules = package_modules()
    graph = {}
    for name, path in modules.items():
        targets = set()
        for target in imported_names(name, path):
            while target and target not in modules:  # ``from a.b import function`` names the module a.b
                target = target.rpartition(".")[0]
            if target and target != name:
                targets.add(target)
        graph[name] = targets
    graph["inchworm_mj.cli"] |= set(COMMANDS.values())
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_circle_finder_finds_a_circle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}}
    assert circles(graph) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_imports_inside_functions() -> None:
    graph = import_graph()
    assert "inchworm_mj.core.config" in graph["inchworm_mj.options"]  # only inside params_from_options
    assert len(graph) > 50


def test_the_import_graph_has_no_circle() -> None:
    assert circles(import_graph()) == []


def test_only_the_entry_point_imports_the_cli() -> None:
    assert sorted(name for name, targets in import_graph().items() if "inchworm_mj.cli" in targets) == []


def test_each_command_is_registered_by_the_module_cli_imports_for_it() -> None:
    """The graph's importlib edges (cli -> COMMANDS' modules) are the real ones: the module named for a command
    registers that command, and the modules together register every command there is."""
    for command in COMMANDS:
        sub = next(a for a in build_parser(command)._actions if isinstance(a, argparse._SubParsersAction))
        assert command in sub.choices, command
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == set(COMMANDS)


# docs/architecture.md's layers, lowest first, and each module's; a module imports only modules of lower layers, or of
# its own layer within its own group: the core (the top-level modules and sma/, up to the analyses) or one tool
# package (bridge/, control/, ...), which may also import the core of its layer; above the analyses each top-level
# module is a group of its own (a command does not import another). ALLOWED lists the other edges, with the reasons.
LAYERS = ("data", "physics", "stepping", "services", "analyses", "command line", "API", "front ends", "commands",
          "entry point")
LAYER = {
    "data": """inchworm_mj core.errors core.assets core.inputs core.bounds core.params core.config glbackend control.settings bridge.protocol
               bridge.errors""",
    "physics": """core.sma.thermal core.sma.force core.sma.kinetics core.sma.spring core.sma.model core.sma.limits core.sma.cycle core.sma.bench core.sma.protection
                  core.plugin
                  core.bristle core.friction core.drive core.sensor control.pid core.thermostat control.metrics control.tuning bridge.safety
                  bridge.emulator""",
    "stepping": "core.contact core.actuator core.rest core.recording core.build core.sim",
    "services": "outputs parallel progress bridge.framelog bridge.keepalive bridge.wire bridge.requests bridge.transport",
    "analyses": """tribometer reduced fit.friction fit.sweep control.loop control.procedure control.gait
                   uncertainty.inputs uncertainty.analysis uncertainty.study bridge.mirror tracking.markers
                   tracking.plane tracking.trace tracking.video video tracking.tracked runs""",
    "command line": "options",
    "API": "api",
    "front ends": """env webview.series webview.heater webview.pose webview.events webview.live webview.replay
                     webview.panel webview.stepper webview.server""",
    "commands": """experiments.surfaces experiments.response experiments.gait experiments.bench experiments.assembly
                   experiments.models fit.commands fit.sma uncertainty.commands render export viewer bridge.cli
                   tracking.commands""",
    "entry point": "cli",
}
MODULE_LAYER = {("inchworm_mj." + m if m != "inchworm_mj" else m): layer
                for layer, names in LAYER.items() for m in names.split()}
ALLOWED = {
    ("inchworm_mj.video", "inchworm_mj.tracking.markers"):
        "a video filmed for the tracker draws its ArUco markers, whose layout tracking/markers.py holds for both",
    ("inchworm_mj.core.config", "inchworm_mj.core.friction"):
        "a surface table gives the properties the sole law turns into its coefficients (friction.engaged_coefficients), a law issue 32 replaces",
    ("inchworm_mj", "inchworm_mj.api"):
        "the package's top level hands out the API's names, loading api.py on first use (import inchworm_mj stays light)",
}
CORE = ("inchworm_mj", "inchworm_mj.core", "inchworm_mj.core.sma")


def group(module: str, layer: str) -> str:
    """The core, the tool package a module belongs to, or (a top-level module above the analyses) the module."""
    package = "inchworm_mj" if module in CORE else module.rpartition(".")[0]
    if package not in CORE:
        return package
    return "core" if LAYERS.index(layer) <= LAYERS.index("analyses") else module


def layering_faults(graph: dict[str, set[str]], module_layer: dict[str, str],
                    allowed: dict[tuple[str, str], str]) -> list[str]:
    """Each edge that goes up a layer, or sideways (within one layer, out of the module's group into another tool's),
    and is not allowed; edges into a package's ``__init__`` are left out (Python runs it before any of its modules)."""
    rank = {layer: k for k, layer in enumerate(LAYERS)}
    faults = []
    for source, targets in sorted(graph.items()):
        if source not in module_layer:  # a package's __init__ (test_every_module_has_a_layer: it imports nothing)
            continue
        for target in sorted(t for t in targets if t in module_layer):
            up = rank[module_layer[target]] - rank[module_layer[source]]
            layer = module_layer[target]
            sideways = up == 0 and group(target, layer) not in ("core", group(source, layer))
            if (up > 0 or sideways) and (source, target) not in allowed:
                faults.append(f"{source} -> {target} ({'up' if up > 0 else 'sideways'}: "
                              f"{module_layer[source]} -> {module_layer[target]})")
    return faults


def test_every_module_has_a_layer() -> None:
    modules = package_modules()
    packages = {name for name, path in modules.items() if path.name == "__init__.py" and name != "inchworm_mj"}
    assert set(MODULE_LAYER) == set(modules) - packages
    for name in packages:  # left out of the layers: each runs nothing of the package
        assert not {t for t in imported_names(name, modules[name]) if t.startswith("inchworm_mj")}, name


def test_each_module_imports_only_the_layers_below() -> None:
    faults = layering_faults(import_graph(), MODULE_LAYER, ALLOWED)
    assert faults == [], "\n".join(faults)
    graph = import_graph()
    assert all(target in graph[source] for source, target in ALLOWED), "an allowed edge that is gone: remove it"


def test_the_layer_check_finds_upward_and_sideways_edges() -> None:
    layer = {"inchworm_mj.core.params": "data", "inchworm_mj.core.sim": "stepping", "inchworm_mj.core.sma.model": "physics",
             "inchworm_mj.render": "commands", "inchworm_mj.experiments.surfaces": "commands",
             "inchworm_mj.experiments.gait": "commands"}
    graph = {"inchworm_mj.core.params": {"inchworm_mj.core.sim"}, "inchworm_mj.core.sim": {"inchworm_mj.core.sma.model", "inchworm_mj"},
             "inchworm_mj.core.sma.model": {"inchworm_mj.core.params"},
             "inchworm_mj.render": {"inchworm_mj.experiments.surfaces"},
             "inchworm_mj.experiments.gait": {"inchworm_mj.experiments.surfaces", "inchworm_mj.core.sim"},
             "inchworm_mj.experiments.surfaces": {"inchworm_mj.render"}}
    assert layering_faults(graph, layer, {}) == [
        "inchworm_mj.core.params -> inchworm_mj.core.sim (up: data -> stepping)",
        "inchworm_mj.experiments.surfaces -> inchworm_mj.render (sideways: commands -> commands)",
        "inchworm_mj.render -> inchworm_mj.experiments.surfaces (sideways: commands -> commands)"]
    assert layering_faults(graph, layer, {("inchworm_mj.core.params", "inchworm_mj.core.sim"): "why"}) == [
        "inchworm_mj.experiments.surfaces -> inchworm_mj.render (sideways: commands -> commands)",
        "inchworm_mj.render -> inchworm_mj.experiments.surfaces (sideways: commands -> commands)"]


FOREIGN = ("argparse", "dask", "distributed", "cv2", "serial", "inchworm_mj.webview", "inchworm_mj.experiments",
           "inchworm_mj.options", "inchworm_mj.cli")  # what the core must not import (a tool, a command, a CLI)


def test_the_core_imports_only_itself() -> None:
    """inchworm_mj.core (the physics and the model) imports nothing of the package outside itself, and no argparse,
    Dask, OpenCV, serial, webview or command module: the tools stand on it, not it on them."""
    faults = []
    for name, path in package_modules().items():
        if not name.startswith("inchworm_mj.core"):
            continue
        for target in imported_names(name, path):
            outside = target.startswith("inchworm_mj") and not target.startswith("inchworm_mj.core") \
                and target != "inchworm_mj"
            if outside or any(target == f or target.startswith(f + ".") for f in FOREIGN):
                faults.append(f"{name} -> {target}")
    assert faults == []
