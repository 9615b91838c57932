"""The package's layers import only downward, and no two modules import each other (README, ARCHITECTURE).

    kernels < core < parts < run < scenarios < studies < top (cli, __main__, the package facade)

render reads run directories: it imports nothing of gpdwarp outside itself, and only studies
(plots of ensembles) and the top may import it. Every import counts, those inside functions
too (the ast of each file, not what happens to be imported at run time).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# installed package -> source folder (pyproject.toml [tool.setuptools.package-dir])
FOLDERS = {"gpdwarp": "gpdwarp", "gpdwarp.kernels": "kernels", "gpdwarp.render": "render",
           "gpdwarp.scenarios": "scenarios"}
RANKS = {"kernels": 0, "core": 1, "parts": 2, "run": 3, "scenarios": 4, "studies": 5, "top": 6}
RENDER = "render"


def modules() -> dict[str, Path]:
    """Every module of the package by its installed dotted name."""
    found = {}
    for package, folder in FOLDERS.items():
        base = ROOT / folder
        for path in sorted(base.rglob("*.py")):
            rel = path.relative_to(base).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([package, *parts])
            if package == "gpdwarp" and parts and parts[0] in ("kernels", "render", "scenarios"):
                continue  # not a source folder of gpdwarp (there is none; guard against strays)
            found[name] = path
    return found


def layer(name: str) -> str:
    parts = name.split(".")
    if len(parts) == 1 or parts[1] in ("cli", "__main__"):
        return "top"
    return parts[1]


def imports(path: Path, name: str, known: set[str]) -> set[str]:
    """The package modules that the file imports (resolved to the longest known module name)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base if is_package else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [module] + [f"{module}.{a.name}" for a in node.names]
        for t in targets:
            if not t.startswith("gpdwarp"):
                continue
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def graph() -> tuple[dict[str, Path], dict[str, set[str]]]:
    mods = modules()
    known = set(mods)
    return mods, {name: imports(path, name, known) for name, path in mods.items()}


def test_every_layer_is_known_and_populated():
    mods, _ = graph()
    layers = {layer(n) for n in mods}
    assert layers <= set(RANKS) | {RENDER}, layers - set(RANKS) - {RENDER}
    assert set(RANKS) <= layers  # each layer holds modules (the test reads the real tree)
    assert len(mods) > 40


def test_imports_only_go_downward():
    mods, edges = graph()
    wrong = []
    for a, targets in edges.items():
        la = layer(a)
        for b in sorted(targets):
            lb = layer(b)
            if b == "gpdwarp" and a != "gpdwarp":
                ok = False  # the facade is the top: nothing below imports it
            elif la == RENDER:
                ok = lb == RENDER
            elif lb == RENDER:
                ok = la in ("studies", "top")
            else:
                ok = RANKS[lb] <= RANKS[la]
            if not ok:
                wrong.append(f"{mods[a].relative_to(ROOT)} ({la}) imports {mods[b].relative_to(ROOT)} ({lb})")
    assert not wrong, "upward imports:\n" + "\n".join(wrong)


def test_no_import_cycles():
    mods, edges = graph()
    # a package imports its own submodules (registration, facades): that edge is not a cycle
    # with a submodule importing a sibling through the package path
    edges = {a: {b for b in t if not b.startswith(a + ".")} for a, t in edges.items()}
    state, stack, cycles = {}, [], []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(edges[n]):
            if state.get(m) == 1:
                cycle = stack[stack.index(m):] + [m]
                cycles.append(" -> ".join(str(mods[c].relative_to(ROOT)) for c in cycle))
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(edges):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_checker_sees_an_upward_import_and_a_cycle(tmp_path):
    """The two rules above can fail: a core module importing run, and two modules importing each other."""
    known = {"gpdwarp.core.model", "gpdwarp.run.runner", "gpdwarp.core.state"}
    up = tmp_path / "model.py"
    up.write_text("def f():\n    from gpdwarp.run.runner import Run\n")
    assert imports(up, "gpdwarp.core.model", known) == {"gpdwarp.run.runner"}
    assert RANKS[layer("gpdwarp.run.runner")] > RANKS[layer("gpdwarp.core.model")]
    a = tmp_path / "state.py"
    a.write_text("from gpdwarp.core import model\n")
    b = tmp_path / "model2.py"
    b.write_text("import gpdwarp.core.state as s\n")
    assert imports(a, "gpdwarp.core.state", known) == {"gpdwarp.core.model"}
    assert imports(b, "gpdwarp.core.model", known) == {"gpdwarp.core.state"}


# Damage laws (README, ARCHITECTURE: "Where a law lives"). A law is named only in its own module under
# gpdwarp/core/laws/ (and the registry there); scenes and studies may name laws as parameter values
# (which law a case runs), everything else asks the law: no comparison with a law's name anywhere, no
# law name at all in the kernels, core, parts, run and render, and no integer law codes.
LAW_HOME = "gpdwarp/core/laws/"
DECLARING_LAYERS = ("scenarios", "studies")
# kernels/stress.py holds what all laws share: it may import only these kernel modules
SHARED_KERNELS = {"gpdwarp.kernels.launch", "gpdwarp.kernels.material", "gpdwarp.kernels.sph"}


def law_names() -> set[str]:
    from gpdwarp.core.laws import DAMAGE_LAWS

    # "none" (elastic rock) is also the parameters' word for a default: not checked
    return set(DAMAGE_LAWS) - {"none"}


def law_name_uses(path: Path, layer_name: str, names: set[str]) -> list[str]:
    """Where the file names a damage law: comparisons with a law's name, law names outside dict keys
    (outside scenes and studies), and the integer code `damage_law_code`."""
    tree = ast.parse(path.read_text(), filename=str(path))
    keys = {id(k) for node in ast.walk(tree) if isinstance(node, ast.Dict) for k in node.keys if k is not None}
    label = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path.name
    found = []

    def is_name(node) -> bool:
        if isinstance(node, ast.Constant):
            return node.value in names
        return isinstance(node, (ast.Tuple, ast.List, ast.Set)) and any(is_name(e) for e in node.elts)

    compared = {id(o) for node in ast.walk(tree) if isinstance(node, ast.Compare)
                for o in (node.left, *node.comparators)}
    for node in ast.walk(tree):
        where = f"{label}:{getattr(node, 'lineno', '?')}"
        if "damage_law_code" in (getattr(node, "id", None), getattr(node, "attr", None)):
            found.append(f"{where}: damage_law_code")
        elif isinstance(node, ast.Compare) and any(is_name(o) for o in (node.left, *node.comparators)):
            found.append(f"{where}: compares with a law's name")
        elif (isinstance(node, ast.Constant) and node.value in names and id(node) not in keys | compared
              and layer_name not in DECLARING_LAYERS):
            found.append(f"{where}: names the law {node.value!r}")
    return found


def test_only_a_laws_own_module_names_it():
    mods, _ = graph()
    names = law_names()
    assert {"particle", "phasefield", "fault"} <= names
    found = []
    for name, path in mods.items():
        # the laws' own modules, and the kernel package's list of its files (named after the laws they hold)
        if str(path.relative_to(ROOT)).startswith(LAW_HOME) or name == "gpdwarp.kernels":
            continue
        found += law_name_uses(path, layer(name), names)
    for path in sorted((ROOT / "tests").glob("*.py")):
        found += [f for f in law_name_uses(path, "tests", names) if f.endswith("damage_law_code")]
    assert not found, "damage laws named outside their modules:\n" + "\n".join(found)


def test_the_law_check_sees_a_chain_and_a_code(tmp_path):
    """The rule above can fail: a comparison with a law's name and an integer code, not a dict key."""
    bad = tmp_path / "probe.py"
    bad.write_text('def f(law, solver):\n    if law == "pair":\n        return solver.damage_law_code\n'
                   '    return {"particle": 1}\n')
    found = law_name_uses(bad, "parts", {"pair", "particle"})
    assert len(found) == 2 and "compares" in found[0] and "damage_law_code" in found[1], found


def test_shared_stress_kernels_import_no_law():
    """kernels/stress.py keeps what all laws share (about 450 lines at most) and imports no law's kernels."""
    mods, edges = graph()
    stress = "gpdwarp.kernels.stress"
    assert edges[stress] <= SHARED_KERNELS, edges[stress] - SHARED_KERNELS
    assert len(mods[stress].read_text().splitlines()) <= 450
