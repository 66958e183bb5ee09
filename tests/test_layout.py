"""The package's layers: each imports only the layers below it, and nothing imports in a cycle
(not even inside functions or under TYPE_CHECKING)."""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "ballooncomp"

#: each layer may import only lower ones (and its own package)
LAYERS = {
    "ballooncomp.core": 0,
    "ballooncomp.world": 1,
    "ballooncomp.weather": 1.5,  # file readers of measured and forecast wind
    "ballooncomp.task": 2,
    "ballooncomp.tasks": 3,  # the built-in plug-ins: the contract and the world only
    "ballooncomp.scenario": 4,
    "ballooncomp.envs": 5,
    "ballooncomp.pilots": 6,
    "ballooncomp.testing": 7,
    "ballooncomp.train": 8,
    # SB3's view of the native vector env (envs only; bench imports it lazily): above the
    # layers that may not load torch, which stable-baselines3 loads
    "ballooncomp.sb3": 8.5,
    "ballooncomp.report": 9,
    "ballooncomp.competition": 10,
    "ballooncomp.viewer": 10.5,  # replay pages of runs, competitions and flights
    "ballooncomp.bench": 11,
    "ballooncomp.benchmark": 11.5,  # the benchmark suite: learners and pilots, one table
    "ballooncomp.cli": 12,
    "ballooncomp": 13,  # the public façade, __init__.py
    "ballooncomp.__main__": 14,
}


def module_name(path: Path) -> str:
    if path.is_relative_to(ROOT / "tasks"):
        parts = ("ballooncomp", "tasks", *path.relative_to(ROOT / "tasks").with_suffix("").parts)
    else:
        parts = ("ballooncomp", *path.relative_to(PACKAGE).with_suffix("").parts)
    return ".".join(parts).removesuffix(".__init__")


def modules() -> dict[str, Path]:
    found = {
        module_name(path): path
        for path in PACKAGE.rglob("*.py")
        if not path.is_relative_to(PACKAGE / "tasks")  # a link to tasks/
    }
    found.update({module_name(path): path for path in (ROOT / "tasks").rglob("*.py")})
    return found


def imports(path: Path, known: set[str]) -> set[str]:
    """Every ballooncomp module ``path`` imports, wherever in the file."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # `from a import b` imports a, and a.b if that is a module
            names = [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
        else:
            continue
        found |= {name for name in names if name in known}
    return found


def layer(module: str) -> int:
    best = max(
        (prefix for prefix in LAYERS if module == prefix or module.startswith(prefix + ".")),
        key=len,
    )
    return LAYERS[best]


def package(module: str) -> str:
    return ".".join(module.split(".")[:2])


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(path, set(known)) - {name} for name, path in known.items()}


def test_every_import_goes_down_the_layers():
    wrong = [
        f"{module} imports {target}"
        for module, targets in graph().items()
        for target in targets
        if package(target) != package(module) and layer(target) >= layer(module)
    ]
    assert not wrong, "\n".join(wrong)


def test_there_is_no_import_cycle():
    edges = graph()
    state: dict[str, str] = {}
    stack: list[str] = []

    def visit(module: str) -> None:
        state[module] = "open"
        stack.append(module)
        for target in sorted(edges[module]):
            if state.get(target) == "open":
                cycle = [*stack[stack.index(target) :], target]
                pytest.fail("import cycle: " + " → ".join(cycle))
            if target not in state:
                visit(target)
        stack.pop()
        state[module] = "done"

    for module in sorted(edges):
        if module not in state:
            visit(module)


def test_the_world_imports_numpy_only_and_tasks_only_the_contract():
    for module, path in modules().items():
        tree = ast.parse(path.read_text())
        external = {
            (alias.name if isinstance(node, ast.Import) else node.module).split(".")[0]
            for node in ast.walk(tree)
            if isinstance(node, ast.Import | ast.ImportFrom) and getattr(node, "level", 0) == 0
            for alias in (node.names if isinstance(node, ast.Import) else [node])
        }
        if module.startswith("ballooncomp.world"):
            assert external <= {
                "ballooncomp",
                "numpy",
                "__future__",
                "abc",
                "bisect",
                "math",
                "fractions",
                "typing",
                "collections",
                "dataclasses",
                "functools",
            }, module
        if module.startswith("ballooncomp.tasks."):
            assert not external & {"gymnasium", "pettingzoo", "torch", "typer"}, module


def test_few_top_level_modules():
    top = sorted(path.name for path in PACKAGE.glob("*.py"))
    assert top == ["__init__.py", "__main__.py", "testing.py"]


def test_the_tests_mirror_the_packages():
    """Each package's tests are in tests/<package>/, so that a change's tests are found where
    its code is; the other folders are the cross-cutting suites."""
    packages = {path.parent.name for path in PACKAGE.glob("*/__init__.py")}
    folders = {path.parent.name for path in (ROOT / "tests").glob("*/__init__.py")}
    assert packages <= folders, f"packages without tests/<package>/: {sorted(packages - folders)}"
    assert folders - packages == {"hardening"}  # attacks on every layer at once
    names = [path.name for path in (ROOT / "tests").rglob("test_*.py")]
    assert len(names) == len(set(names)), "two test files share a name: pytest reports them alike"


#: what importing a layer may load beyond the standard library, numpy, pydantic and PyYAML:
#: each layer's own heavy libraries; anything else (xarray, plotly, selenium, Ray, SB3,
#: TensorBoard) only when used
HEAVY = ("gymnasium", "pettingzoo", "torch", "matplotlib", "typer", "xarray", "plotly", "ray")
ALLOWED = {
    "ballooncomp.envs": {"gymnasium", "pettingzoo"},
    "ballooncomp.pilots": {"gymnasium", "pettingzoo"},
    "ballooncomp.testing": {"gymnasium", "pettingzoo"},
    "ballooncomp.train": {"gymnasium", "pettingzoo", "torch"},
    "ballooncomp.sb3": {"gymnasium", "pettingzoo", "torch"},  # stable-baselines3 loads torch
    "ballooncomp.report": {"gymnasium", "pettingzoo", "torch", "matplotlib"},
    "ballooncomp.competition": {"gymnasium", "pettingzoo", "torch", "matplotlib"},
    "ballooncomp.viewer": {"gymnasium", "pettingzoo", "torch", "matplotlib"},
    "ballooncomp.bench": {"gymnasium", "pettingzoo", "torch", "matplotlib"},
    "ballooncomp.benchmark": {"gymnasium", "pettingzoo", "torch", "matplotlib"},
    "ballooncomp.cli": {"gymnasium", "pettingzoo", "torch", "matplotlib", "typer"},
    "ballooncomp": set(HEAVY),  # last of all here; alone, it loads none (the test below)
}


def loaded_by(names: list[str]) -> list[str]:
    """The modules a fresh interpreter has loaded after importing ``names``."""
    return loaded_layer_by_layer([names])[0]


def loaded_layer_by_layer(groups: list[list[str]]) -> list[list[str]]:
    """In one fresh interpreter, each group of modules imported in turn: what is loaded after
    each group (so after a layer, what it and the layers before it load)."""
    code = (
        "import sys, importlib, json\n"
        f"snapshots = []\nfor group in {groups!r}:\n"
        "    for name in group: importlib.import_module(name)\n"
        "    snapshots.append(sorted(sys.modules))\n"
        "print(json.dumps(snapshots))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return json.loads(done.stdout)


def test_importing_a_layer_loads_only_it_and_the_layers_below():
    """What is *loaded*, not only what is written: the façade (ballooncomp/__init__.py) runs
    before any layer, so a heavy import there would undo the layers at run time. The layers
    are imported lowest first in one interpreter: what is loaded after a layer is what it and
    the layers below it load, so a layer that loads a higher one, or a heavy library it should
    not, shows at that layer."""
    order = sorted((prefix for prefix in LAYERS if prefix != "ballooncomp.__main__"), key=layer)
    known = modules()
    groups = [
        sorted(
            name
            for name in known
            if (name == prefix or name.startswith(prefix + ".")) and layer(name) == LAYERS[prefix]
        )
        for prefix in order
    ]
    wrong = []
    for prefix, loaded in zip(order, loaded_layer_by_layer(groups), strict=True):
        higher = sorted(
            name
            for name in loaded
            if name.startswith("ballooncomp.") and name in known and layer(name) > LAYERS[prefix]
        )
        if higher:
            wrong.append(f"importing {prefix} loads {higher}")
        heavy = {name.split(".")[0] for name in loaded} & set(HEAVY)
        allowed = ALLOWED.get(prefix, set())
        if not heavy <= allowed:
            wrong.append(f"importing {prefix} loads {sorted(heavy - allowed)}")
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize(
    ("module", "forbidden"),
    [
        ("ballooncomp.world", {"gymnasium", "torch", "pettingzoo", "pydantic", "yaml"}),
        ("ballooncomp", set(HEAVY)),  # the façade loads its names when they are used
    ],
)
def test_the_world_and_the_facade_alone_load_nothing_heavy(module, forbidden):
    loaded = {name.split(".")[0] for name in loaded_by([module])}
    assert not loaded & forbidden, sorted(loaded & forbidden)


def test_no_module_reads_the_call_stack():
    """Behaviour follows arguments and specs, never who called (docs/architecture.md)."""
    found = [
        name
        for name, path in modules().items()
        if re.search(r"sys\._getframe|inspect\.(currentframe|stack)\b", path.read_text())
    ]
    assert not found, found


def _strings(tree: ast.AST) -> list[ast.Constant]:
    """Every string constant of a module but its docstrings (prose may name a task)."""
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    return [
        node
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
        if id(node) not in docstrings
    ]


def test_no_module_outside_the_tasks_names_a_task_or_its_parameters():
    """Core code knows no particular task (docs/architecture.md): no task's id, Gymnasium id or
    dotted parameter (``task.radius``) is written outside tasks/, but the paper's task, named
    once as the paper's scenario's (scenario/builtin.py, PAPER_TASK)."""
    from ballooncomp.envs.registration import env_id
    from ballooncomp.task import TaskConfig, registry

    ids = set(registry.task_ids())
    parameters = set()
    for task_id in ids:
        parameters |= set(registry.get_task(task_id).Config.model_fields)
    parameters -= set(TaskConfig.model_fields)  # reward, result_scale: every task's
    named = ids | {env_id(task_id) for task_id in ids} | {f"task.{p}" for p in parameters}
    found = [
        f"{name}:{node.lineno} {node.value!r}"
        for name, path in modules().items()
        if not name.startswith("ballooncomp.tasks")
        for node in _strings(ast.parse(path.read_text()))
        if node.value in named
    ]
    assert [where.split(":")[0] for where in found] == ["ballooncomp.scenario.builtin"], found


def package_imports() -> dict[str, set[str]]:
    """Each package's imports of other packages (modules folded into their packages)."""
    found: dict[str, set[str]] = {}
    for module, targets in graph().items():
        own = package(module)
        found.setdefault(own, set()).update(package(t) for t in targets if package(t) != own)
    return found


def floors() -> dict[str, int]:
    """Each package's floor: 0 if it imports no other package, else one above its highest."""
    imports, floor = package_imports(), {}

    def of(name: str) -> int:
        if name not in floor:
            floor[name] = 1 + max((of(t) for t in imports[name]), default=-1)
        return floor[name]

    return {name: of(name) for name in imports}


def documented_layers() -> dict[str, tuple[int, set[str]]]:
    """docs/architecture.md's layer table: package → (floor, the packages it imports)."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    table = text.split("| floor | package |", 1)[1].split("\n\n", 1)[0]
    rows = {}
    for line in table.splitlines()[2:]:
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        name = re.search(r"`(ballooncomp[\w.]*)`", cells[1]).group(1)
        imports = {
            "ballooncomp" if short == "ballooncomp" else f"ballooncomp.{short.strip()}"
            for short in cells[3].split(",")
            if short.strip() not in ("—", "")
        }
        rows[name] = (int(cells[0]), imports)
    return rows


def test_the_documented_layers_are_the_codes():
    """Every package's floor and imports in docs/architecture.md are what the code has."""
    imports, floor = package_imports(), floors()
    documented = documented_layers()
    assert set(documented) == set(imports)
    wrong = [
        f"{name}: documented floor {documented[name][0]} imports {sorted(documented[name][1])}, "
        f"the code's floor {floor[name]} imports {sorted(imports[name])}"
        for name in sorted(imports)
        if documented[name] != (floor[name], imports[name])
    ]
    assert not wrong, "\n".join(wrong)
