"""The package's layers (devcomp/__init__.py): no module imports from a layer above its own, and
no modules import each other round in a circle.

Every module of python/devcomp is read with `ast`, its imports anywhere in the file included
(function-local ones too: they run when the function does). An import is resolved to the modules
it runs: `from X import Y` to the module X.Y where that is a module, relative imports against
the importing module's package, and every `devcomp` module must have a layer in LAYERS (so a new
module has to be placed).

Package `__init__` modules are faces, and count like this:
- Importing a submodule runs its packages' `__init__` first, so `devcomp.study.model` imported
  from outside `devcomp.study` also depends on `devcomp.study`: a face must stand at or below the
  layer of everything that imports through it. A module inside a package has already run that
  package's `__init__` (its own parent), so that is no dependency of it.
- A name a face re-exports (`from .run import run_study` in `devcomp/study/__init__.py`) is
  resolved to where it comes from: `from devcomp.study import run_study` depends on
  `devcomp.study` and `devcomp.study.run`; `from . import __version__` in `devcomp.evolution`
  on `devcomp._version`. A name the face defines itself is a dependency on the face.
- A face may load part of its package lazily, in its module-level `__getattr__` (PEP 562): those
  imports run only when a caller asks for one of those names, so they are not the face's
  dependencies, and a caller's `from FACE import NAME` of such a name is resolved to them. Only
  submodules of the face's own package may be loaded so.

A `__main__` module stands at the top layer with the command it runs, whatever layer its package
stands at (`devcomp.study.__main__` runs `devcomp.cli.study`); so does `devcomp.experiment`, which
only runs `devcomp.cli.experiment` as `python -m devcomp.experiment`.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

import devcomp

ROOT = "devcomp"

#: Every module's layer: the list of devcomp/__init__.py. "NAME.*" places a package's submodules
#: (its `__init__` is NAME, listed on its own); an exact name wins over a prefix.
LAYERS = {
    # 0: the simulator and what everything shares
    "devcomp._core": 0,
    "devcomp._version": 0,
    "devcomp.checks": 0,
    "devcomp.sim": 0,
    "devcomp.registry": 0,
    "devcomp.stats": 0,
    "devcomp.interrupt": 0,
    # 1: the plug-ins
    "devcomp.tasks": 1,
    "devcomp.tasks.*": 1,
    "devcomp.selection": 1,
    "devcomp.mutation": 1,
    "devcomp.treatments": 1,
    # 2: the run files
    "devcomp.runio": 2,
    "devcomp.runio.*": 2,
    # 2: the trackers a run is sent to (its files beside the run's)
    "devcomp.loggers": 2,
    "devcomp.loggers.*": 2,
    # 3: the evolution engine; `import devcomp` loads nothing above it
    "devcomp": 3,
    "devcomp.evolution": 3,
    "devcomp.evolution.*": 3,
    # 4: studies and analysis
    "devcomp.study": 4,
    "devcomp.study.model": 4,
    "devcomp.study.presets": 4,
    "devcomp.study.status": 4,
    "devcomp.study.run": 4,
    "devcomp.study.worker": 4,
    "devcomp.study.runners": 4,
    "devcomp.study.lock": 4,
    "devcomp.study.monitor": 4,
    "devcomp.study.plan": 4,
    "devcomp.study.simcache": 4,
    "devcomp.cluster": 4,
    "devcomp.analysis": 4,
    "devcomp.analysis.*": 4,
    "devcomp.drift": 4,
    # 5: figures, the report, the web page and replays
    "devcomp.viz": 5,
    "devcomp.viz.*": 5,
    "devcomp.web": 5,
    "devcomp.report": 5,
    "devcomp.report.*": 5,
    "devcomp.replay": 5,
    "devcomp.replay.champion": 5,
    "devcomp.replay.pictures": 5,
    "devcomp.replay.render": 5,
    # 6: the command lines, and the `python -m` modules that run them
    "devcomp.cli": 6,
    "devcomp.cli.*": 6,
    "devcomp.experiment": 6,
    "devcomp.study.__main__": 6,
    "devcomp.replay.__main__": 6,
}


@dataclass(frozen=True)
class Import:
    module: str  # the importing module
    line: int
    statement: str  # as written, for messages
    targets: frozenset  # the package's modules it runs (see the module's docstring)


def find_modules(directory: Path, package: str) -> dict[str, Path]:
    """Module name -> source file, for every .py file (and .pyi stub of a compiled module) under `directory`."""
    modules: dict[str, Path] = {}
    for path in sorted(directory.rglob("*.py*")):
        if path.suffix not in (".py", ".pyi") or "__pycache__" in path.parts:
            continue
        parts = [package, *path.relative_to(directory).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        name = ".".join(parts)
        if path.suffix == ".py" or name not in modules:
            modules[name] = path
    return modules


def _is_package(modules: dict[str, Path], name: str) -> bool:
    return modules[name].stem == "__init__"


def _lazy_getattr(tree: ast.Module) -> ast.FunctionDef | None:
    return next((n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "__getattr__"), None)


def _defined(tree: ast.Module) -> set[str]:
    """The names a module's own top-level statements define (not its imports)."""
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names |= {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}
    return names


class Checker:
    """The imports of one package's modules, resolved, and what is wrong with them."""

    def __init__(self, directory: Path, package: str, layers: dict[str, int]):
        self.package, self.layers = package, layers
        self.modules = find_modules(directory, package)
        self.trees = {m: ast.parse(p.read_text(), str(p)) for m, p in self.modules.items() if p.suffix == ".py"}
        self.errors: list[str] = []
        # a face's names: eagerly re-exported ones -> where from; lazily loaded ones -> what its __getattr__ imports
        self.exports: dict[str, dict[str, str]] = {}
        self.lazy: dict[str, set[str]] = {}
        for name, tree in self.trees.items():
            if _is_package(self.modules, name):
                getattr_ = _lazy_getattr(tree)
                inside = set(ast.walk(getattr_)) if getattr_ else set()
                exports = {n: name for n in _defined(tree)}
                for node in ast.walk(tree):
                    if isinstance(node, ast.ImportFrom) and node not in inside:
                        source = self._base(name, node)
                        for alias in node.names:
                            sub = f"{source}.{alias.name}"
                            exports[alias.asname or alias.name] = sub if sub in self.modules else source
                self.exports[name] = exports
                lazy = [n for n in inside if isinstance(n, (ast.Import, ast.ImportFrom))]
                self.lazy[name] = {t for node in lazy for t in self._plain(name, node)}
        self.imports = [i for name in self.trees for i in self._imports(name)]

    def layer(self, module: str) -> int | None:
        if module in self.layers:
            return self.layers[module]
        prefixes = [p[:-2] for p in self.layers if p.endswith(".*") and module.startswith(p[:-1])]
        return self.layers[max(prefixes, key=len) + ".*"] if prefixes else None

    def _base(self, module: str, node: ast.ImportFrom) -> str:
        """The module a `from ... import` names, relative imports resolved."""
        if not node.level:
            return node.module or ""
        parts = module.split(".")
        if not _is_package(self.modules, module):
            parts.pop()
        parts = parts[: len(parts) - (node.level - 1)]
        return ".".join(parts + ([node.module] if node.module else []))

    def _ours(self, name: str) -> bool:
        return name == self.package or name.startswith(self.package + ".")

    def _plain(self, module: str, node) -> set[str]:
        """The package's modules an import statement names (not the packages above them)."""
        if isinstance(node, ast.Import):
            return {a.name for a in node.names if self._ours(a.name)}
        base = self._base(module, node)
        if not self._ours(base):
            return set()
        found = set()
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            found.add(sub if sub in self.modules else base)
        return found

    def _targets(self, module: str, node) -> set[str]:
        """What the statement makes run: the modules it names, the packages above them (except
        `module`'s own), and for a face's names the modules those come from."""
        if isinstance(node, ast.Import):
            named, base = self._plain(module, node), None
        else:
            base = self._base(module, node)
            if not self._ours(base):
                return set()
            named = set()
            face = self.exports.get(base)  # None unless `base` is a package's __init__
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in self.modules:
                    named.add(sub)
                elif face is None:
                    named.add(base)  # a name of a plain module
                elif face.get(alias.name, base) != base:
                    named.add(face[alias.name])  # re-exported: where it comes from
                elif alias.name not in face and self.lazy[base]:
                    named |= self.lazy[base]  # loaded when asked for
                else:
                    named.add(base)  # defined by the face itself: a dependency even from inside
        targets = set(named)
        for t in named | ({base} if base else set()):
            parts = t.split(".")
            for k in range(1, len(parts) + 1):
                p = ".".join(parts[:k])
                if not module.startswith(p + "."):  # a package above `module` has run already
                    targets.add(p)
        targets.discard(module)
        return targets

    def _imports(self, module: str) -> list[Import]:
        tree = self.trees[module]
        getattr_ = _lazy_getattr(tree) if _is_package(self.modules, module) else None
        lazy = set(ast.walk(getattr_)) if getattr_ else set()
        found = []
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            targets = self._targets(module, node)
            statement = ast.unparse(node)
            for t in sorted(targets - set(self.modules)):
                self.errors.append(f"{module}, line {node.lineno}: `{statement}` imports {t}, no module")
            targets &= set(self.modules)
            if node in lazy:  # loaded when asked for: its own submodules are not the face's dependency
                targets = {t for t in targets if not t.startswith(module + ".")}
            if targets:
                found.append(Import(module, node.lineno, statement, frozenset(targets)))
        return found

    def unplaced(self) -> list[str]:
        return sorted(m for m in self.modules if self.layer(m) is None)

    def upward(self) -> list[str]:
        """Each import from a lower layer to a higher one, named."""
        found = []
        for i in self.imports:
            here = self.layer(i.module)
            for t in sorted(i.targets):
                there = self.layer(t)
                if here is not None and there is not None and there > here:
                    found.append(
                        f"{i.module} (layer {here}), line {i.line}: `{i.statement}` imports {t} (layer {there})"
                    )
        return found

    def cycles(self) -> list[str]:
        """Each circle of imports (the shortest through each module, every circle once), named."""
        graph: dict[str, dict[str, Import]] = {m: {} for m in self.modules}
        for i in self.imports:
            for t in i.targets:
                graph[i.module].setdefault(t, i)
        found, seen = [], set()
        for start in sorted(graph):
            steps = _circle(graph, start)
            if steps and frozenset(steps) not in seen:
                seen.add(frozenset(steps))
                found.append(
                    " -> ".join(f"{m} (line {graph[m][n].line}: `{graph[m][n].statement}`)" for m, n in steps)
                    + f" -> {start}"
                )
        return found


def _circle(graph: dict[str, dict], start: str) -> list[tuple[str, str]]:
    """A shortest circle of imports from `start` back to it, as (module, module it imports) steps; [] if none."""
    previous: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for m in frontier:
            for n in sorted(graph[m]):
                if n == start:
                    steps = [(m, n)]
                    while m != start:
                        steps.append((previous[m], m))
                        m = previous[m]
                    return steps[::-1]
                if n not in previous:
                    previous[n] = m
                    following.append(n)
        frontier = following
    return []


@pytest.fixture(scope="module")
def checker() -> Checker:
    return Checker(Path(devcomp.__file__).parent, ROOT, LAYERS)


def test_every_module_has_a_layer(checker):
    assert not checker.errors, "\n".join(checker.errors)
    assert not checker.unplaced(), f"place these modules in LAYERS (and devcomp/__init__.py): {checker.unplaced()}"
    stale = [m for m in LAYERS if not m.endswith(".*") and m not in checker.modules]
    assert not stale, f"LAYERS names modules that are gone: {stale}"


def test_no_import_goes_up_a_layer(checker):
    assert not checker.upward(), "\n".join(["imports from a lower layer to a higher one:", *checker.upward()])


def test_no_modules_import_each_other_in_a_circle(checker):
    assert not checker.cycles(), "\n".join(["import cycles:", *checker.cycles()])


def test_the_package_docstring_lists_the_same_layers():
    """devcomp/__init__.py's list names every module of LAYERS under its layer (faces and
    packages' submodules by prefix aside)."""
    items = dict(re.findall(r"^(\d)\. (.*?)(?=^\d\. |^\S|\Z)", devcomp.__doc__, re.M | re.S))
    assert sorted(map(int, items)) == sorted(set(LAYERS.values()))
    faces = {m for m in LAYERS if m == ROOT or Path(devcomp.__file__).parent.joinpath(*m.split(".")[1:]).is_dir()}
    for module, layer in LAYERS.items():
        if module.endswith(".*") or module in faces:
            continue
        short = module.removeprefix(ROOT + ".")
        assert f"`{short}`" in items[str(layer)], f"devcomp/__init__.py: layer {layer} does not list `{short}`"


# ---------------------------------------------------------------- the checker itself


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "pkg"
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_the_checker_finds_a_planted_upward_import_and_a_planted_cycle(tmp_path):
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "low.py": "def f():\n    from . import high  # function-local: counted\n",
            "high.py": "",
            "a.py": "from .b import x\n",
            "b.py": "x = 1\n\ndef g():\n    import pkg.a\n",
            "sub/__init__.py": "from .cli import main\n",  # a face importing its command line eagerly
            "sub/model.py": "",
            "sub/cli.py": "main = None\n",
            "user.py": "from .sub import model\n",
        },
    )
    layers = {"pkg": 9, "pkg.low": 0, "pkg.high": 1, "pkg.a": 0, "pkg.b": 0, "pkg.sub": 0, "pkg.sub.*": 0}
    layers |= {"pkg.sub.cli": 2, "pkg.user": 0}
    c = Checker(root, "pkg", layers)
    assert not c.errors and not c.unplaced()
    assert c.upward() == [
        "pkg.low (layer 0), line 2: `from . import high` imports pkg.high (layer 1)",
        "pkg.sub (layer 0), line 1: `from .cli import main` imports pkg.sub.cli (layer 2)",
    ]
    assert c.cycles() == ["pkg.a (line 1: `from .b import x`) -> pkg.b (line 4: `import pkg.a`) -> pkg.a"]


def test_the_checker_resolves_faces_and_lets_them_load_their_command_line_lazily(tmp_path):
    lazy_face = (
        "from .model import Thing\n"
        "_LAZY = ('main',)\n"
        "def __getattr__(name):\n"
        "    if name == 'main':\n"
        "        from .cli import main\n"
        "        return main\n"
        "    raise AttributeError(name)\n"
    )
    root = _package(
        tmp_path,
        {
            "__init__.py": "from ._version import version\n",
            "_version.py": "version = '1'\n",
            "engine.py": "def f():\n    from . import version  # through the face, to _version\n",
            "sub/__init__.py": lazy_face,
            "sub/model.py": "from .. import engine\nThing = 1\n",
            "sub/cli.py": "from . import model\nfrom . import _LAZY\nmain = None\n",
            "analysis.py": "from .sub import Thing\nfrom .sub.model import Thing as T\n",
            "command.py": "from .sub import main\n",
            "unknown.py": "",
            "nope.py": "from .missing import x\n",
        },
    )
    layers = {"pkg": 1, "pkg._version": 0, "pkg.engine": 1, "pkg.sub": 2, "pkg.sub.model": 2, "pkg.sub.cli": 3}
    layers |= {"pkg.analysis": 2, "pkg.command": 3, "pkg.nope": 0}
    c = Checker(root, "pkg", layers)
    assert c.unplaced() == ["pkg.unknown"]
    assert c.errors == ["pkg.nope, line 1: `from .missing import x` imports pkg.missing, no module"]
    assert not c.upward() and not c.cycles()
    targets = {(i.module, i.line): set(i.targets) for i in c.imports}
    assert targets[("pkg.engine", 2)] == {"pkg._version"}
    assert targets[("pkg.analysis", 1)] == {"pkg.sub", "pkg.sub.model"}
    assert targets[("pkg.analysis", 2)] == {"pkg.sub", "pkg.sub.model"}
    assert targets[("pkg.command", 1)] == {"pkg.sub", "pkg.sub.cli"}
    assert targets[("pkg.sub.cli", 1)] == {"pkg.sub.model"}  # its own package's face is no dependency
    assert targets[("pkg.sub.cli", 2)] == {"pkg.sub"}  # a name the face defines itself
    assert ("pkg.sub", 4) not in targets  # the lazy import
