"""The package layout is the architecture: imports only run downward, and importing is side-effect free.

Layers, lowest first (docs/ARCHITECTURE.md):

0. ``msgs_py``: the topic contract and the message mapping; imports nothing of ``nodes``.
1. the core library: ``nodes.errors``, ``config``, ``rng``, ``rosenv``, ``astro``, ``bag``.
2. the role models: ``nodes.roles.<role>.*`` but ``node``, ``__main__`` and ``command``; pure, and a
   role's model never imports another role.
3. ``nodes.scenario`` (composes the role models' parameters) and ``nodes.sim`` (flow control, node base).
4. the ROS adapters: ``nodes.roles.<role>.node`` and ``__main__``.
5. the applications: ``nodes.launch``, ``analysis``, ``ground``, ``doctor``, ``cli`` and every ``command``.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ("nodes.errors", "nodes.config", "nodes.rng", "nodes.rosenv", "nodes.astro", "nodes.bag")
# Imports that still cross between roles, to be removed, not added to.
KNOWN_SIDEWAYS = {("nodes.roles.geons.filter", "nodes.roles.truth_world.uso_clock")}


def _modules() -> dict[str, Path]:
    files = [*ROOT.glob("nodes/**/*.py"), *ROOT.glob("msgs_py/**/*.py")]
    out = {}
    for f in files:
        parts = f.relative_to(ROOT).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def layer(module: str) -> int:
    if _within(module, "msgs_py"):
        return 0
    if module in ("nodes", "nodes.roles") or any(_within(module, p) for p in CORE):
        return 1
    if _within(module, "nodes.scenario") or _within(module, "nodes.sim"):
        return 3
    leaf = module.rsplit(".", 1)[-1]
    if module.startswith("nodes.roles.") and leaf not in ("node", "__main__", "command"):
        return 2
    if module.startswith("nodes.roles.") and leaf != "command":
        return 4
    return 5


def _imports(path: Path) -> set[str]:
    """Every navloop module a file imports, at any depth of the file (lazy imports too)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m.split(".")[0] in ("nodes", "msgs_py")}


def _resolved(name: str, modules: dict[str, Path]) -> str | None:
    """The module an imported name belongs to (``nodes.astro.time.Epoch`` -> ``nodes.astro.time``)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _role(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[:2] == ["nodes", "roles"] else None


def test_layers_are_assigned_to_every_module() -> None:
    modules = _modules()
    assert len(modules) > 100
    assert {layer(m) for m in modules} == {0, 1, 2, 3, 4, 5}
    assert layer("nodes.roles.geons.filter") == 2 and layer("nodes.roles.geons.node") == 4
    assert layer("nodes.roles.replay.command") == 5 and layer("msgs_py.cdr") == 0


def test_no_import_runs_upward_or_across_roles() -> None:
    modules = _modules()
    upward, sideways = [], set()
    for module, path in modules.items():
        for name in _imports(path):
            target = _resolved(name, modules)
            if target is None or target == module:
                continue
            if layer(target) > layer(module):
                upward.append(f"{module} (layer {layer(module)}) imports {target} (layer {layer(target)})")
            mine, theirs = _role(module), _role(target)
            if layer(module) == 2 and theirs and theirs != mine:
                sideways.add((module, target))
    assert not upward, "\n".join(sorted(upward))
    assert sideways <= KNOWN_SIDEWAYS, sorted(sideways - KNOWN_SIDEWAYS)


def test_rclpy_is_started_only_through_rosenv() -> None:
    """Every process that starts rclpy sets the safe discovery defaults first (nodes.rosenv.init_rclpy)."""
    callers = []
    for module, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "init"
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "rclpy"
            ):
                callers.append(module)
    assert callers == ["nodes.rosenv"]


def test_importing_the_library_has_no_side_effects() -> None:
    """Every module imports in a fresh interpreter without touching the environment or starting ROS."""
    names = sorted(m for m in _modules() if not m.endswith("__main__"))
    code = (
        "import os, sys, threading\n"
        "before = dict(os.environ)\n"
        f"for name in {names!r}:\n"
        "    __import__(name)\n"
        "changed = sorted(k for k in set(before) | set(os.environ) if before.get(k) != os.environ.get(k))\n"
        "print(changed, 'rclpy' in sys.modules, threading.active_count())\n"
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTRTPS_"))}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["[]", "False", "1"]
