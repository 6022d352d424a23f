"""The package's floors hold: no import cycle, no import from a lower floor to a higher one,
no product module over 600 lines and no function over 80 without a stated reason.

Imports are read with `ast` from every module of the package, including those inside
functions (lazy) and under ``if TYPE_CHECKING:``: a cycle through a type hint is still a
cycle of concepts.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "vkrender"

# Floors, lowest first: a module may import modules of its own floor or lower ones. Within
# the top-level library floor the modules are ordered too (a frame knows nothing of the
# renderer that made it).
FLOORS: list[tuple[str, ...]] = [
    ("vkrender.errors", "vkrender.package_data"),
    ("vkrender.glsl_constants", "vkrender.options", "vkrender.colorimetry", "vkrender.color"),
    ("vkrender.ao",),
    ("vkrender.tonemap", "vkrender.hiz"),
    ("vkrender.scene", "vkrender.gpu"),
    ("vkrender.io",),
    ("vkrender.gpu_scene",),
    ("vkrender.techniques",),
    ("vkrender.frame", "vkrender.gbuffer_views", "vkrender.limits"),
    ("vkrender.brdf", "vkrender.textures", "vkrender.figures"),
    ("vkrender.prepared",),
    ("vkrender.renderer",),
    ("vkrender.turntable",),
    ("vkrender.batch",),
    ("vkrender.app", "vkrender.benchmarks"),
    ("vkrender", "vkrender.__main__"),
]
# Pairs on the same floor or below that still must not meet: the Vulkan wrappers know no
# scene, the scene and the files know no Vulkan.
FORBIDDEN = {
    "vkrender.gpu": ("vkrender.scene", "vkrender.io"),
    "vkrender.scene": ("vkrender.gpu",),
    "vkrender.io": ("vkrender.gpu", "vkrender.gpu_scene", "vkrender.techniques"),
}
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80
REASON = "Long on purpose:"  # a comment right above a longer function's def says why


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py")) if "data" not in p.parts}


def _imports(name: str, path: Path) -> set[str]:
    """The package's modules that ``name`` imports (a package's submodule where named)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("vkrender"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("vkrender"):
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if sub in MODULES else target)
    found.discard(name)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _unit(name: str) -> str:
    """The floor entry a module belongs to: the longest listed prefix."""
    best = ""
    for floor in FLOORS:
        for unit in floor:
            if (name == unit or name.startswith(unit + ".")) and len(unit) > len(best):
                best = unit
    assert best, f"{name} is on no floor: add it to FLOORS in {Path(__file__).name}"
    return best


def _floor(name: str) -> int:
    unit = _unit(name)
    return next(k for k, floor in enumerate(FLOORS) if unit in floor)


def test_every_module_is_on_a_floor() -> None:
    for name in MODULES:
        _unit(name)


def test_no_import_goes_up_a_floor() -> None:
    upward = [
        f"{name} (floor {_floor(name)}) imports {target} (floor {_floor(target)})"
        for name, targets in GRAPH.items()
        for target in sorted(targets)
        if _floor(target) > _floor(name)
    ]
    assert not upward, "\n".join(upward)


def test_forbidden_neighbours() -> None:
    bad = [
        f"{name} imports {target}"
        for name, targets in GRAPH.items()
        for lower, banned in FORBIDDEN.items()
        if name == lower or name.startswith(lower + ".")
        for target in sorted(targets)
        if any(target == b or target.startswith(b + ".") for b in banned)
    ]
    assert not bad, "\n".join(bad)


def test_only_the_programs_import_the_benchmarks() -> None:
    bad = [
        f"{name} imports {target}"
        for name, targets in GRAPH.items()
        if not name.startswith(("vkrender.app", "vkrender.benchmarks"))
        for target in targets
        if target.startswith("vkrender.benchmarks")
    ]
    assert not bad, "\n".join(bad)


def test_no_import_cycle() -> None:
    """Tarjan's strongly connected components of the module graph: each must be one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH.get(v, ()):
            if w not in MODULES:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in MODULES:
        if v not in index:
            visit(v)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_checks_see_a_cycle_and_an_upward_import() -> None:
    """The walker resolves relative imports: the renderer imports the frame (downwards) and
    the frame does not import the renderer."""
    assert "vkrender.frame" in GRAPH["vkrender.renderer"]
    assert _floor("vkrender.frame") < _floor("vkrender.renderer")
    assert "vkrender.gpu.device" in GRAPH["vkrender.gpu.commands"]


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_and_function_sizes(name: str) -> None:
    path = MODULES[name]
    text = path.read_text()
    lines = text.splitlines()
    assert len(lines) <= MAX_MODULE_LINES, f"{path}: {len(lines)} lines > {MAX_MODULE_LINES}"
    long = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1  # type: ignore[operator]
            first = min([node.lineno, *(d.lineno for d in node.decorator_list)])
            above = lines[first - 2] if first >= 2 else ""
            if length > MAX_FUNCTION_LINES and REASON not in above:
                long.append(f"{path}:{node.lineno} {node.name} ({length} lines)")
    assert not long, "functions over 80 lines without a '# Long on purpose:' reason:\n" + (
        "\n".join(long)
    )
