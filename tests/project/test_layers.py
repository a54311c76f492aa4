"""The package's layers (the README's "Layout"): a module imports only from its own layer or
lower ones — errors, units, budget, version, interrupt, host_fft → capture → io → volume →
physics → backends → pipeline → synth, analysis → apps — imports inside functions included;
and no module of the package or of bench/ is in an import circle."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYERS = (("errors", "units", "budget", "version", "interrupt", "host_fft"), ("capture",),
          ("io",), ("volume",), ("physics",), ("backends",), ("pipeline",), ("synth", "analysis"),
          ("apps",))
RANK = {part: rank for rank, parts in enumerate(LAYERS) for part in parts}


def modules(package: str) -> dict[str, Path]:
    """Every module of a package folder of the checkout: {dotted name: path}."""
    found = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def imported(name: str, path: Path, known: dict) -> set[str]:
    """The modules of ``known`` that the module ``name`` imports, anywhere in its text."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            subs = {f"{base}.{alias.name}" for alias in node.names}
            targets |= (subs & known.keys()) or {base}  # a submodule, else the module
    return {t for t in targets if t in known and t != name}


def layer(name: str) -> int | None:
    parts = name.split(".")
    return RANK.get(parts[1]) if len(parts) > 1 else None


def test_the_layers_cover_every_subpackage():
    tops = {n.split(".")[1] for n in modules("zpnlos_cl") if n.count(".") >= 1}
    assert tops - {"__main__"} == set(RANK)


def test_no_module_imports_from_a_higher_layer():
    known = modules("zpnlos_cl")
    upward = []
    for name, path in known.items():
        if layer(name) is None:
            continue  # the package's face (zpnlos_cl, __main__) sits above every layer
        for target in imported(name, path, known):
            if layer(target) is None or layer(target) > layer(name):
                upward.append(f"{name} -> {target}")
    assert upward == []


def cycles(package: str) -> list[list[str]]:
    """The import circles among a package's modules (each as the path that closes it)."""
    known = modules(package)
    graph = {name: imported(name, path, known) for name, path in known.items()}
    graph = {name: {t for t in targets if not name.startswith(t + ".")}
             for name, targets in graph.items()}  # a module reaches its parents first
    found, state = [], {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                found.append(trail[trail.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    return found


def test_no_import_circle_in_the_package_nor_in_bench():
    assert cycles("zpnlos_cl") == []
    assert cycles("bench") == []


def test_the_layers_above_reach_a_backend_through_its_registry_only():
    """The pipeline and the renderer ask every backend through the protocol of
    ``zpnlos_cl.backends`` (its FFT, plan, errors, renderer), never a backend's own modules."""
    known = modules("zpnlos_cl")
    inside = [f"{name} -> {target}" for name, path in known.items()
              if name.split(".")[1:2] in (["pipeline"], ["synth"])
              for target in imported(name, path, known)
              if target.startswith("zpnlos_cl.backends.")]
    assert inside == []
