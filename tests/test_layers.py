"""The code is in layers: no module imports, directly or through others, a module that
imports it back.

A cycle of imports makes the modules on it one unit (none can be read, tested or moved
without the others), so every import must point down a layering. This file finds the
import graph of each package from its source, without building or importing anything,
and fails on any cycle, naming it as a chain ``a -> b -> a`` with the line of each arrow.

Rust (``crates/pipe-core/src``, ``crates/pipe-py/src``)
    The modules are the files that rustc compiles: ``lib.rs`` is the crate root, and each
    ``mod foo;`` declared in module ``m`` (outside test code) is the file ``foo.rs`` or
    ``foo/mod.rs`` beside ``lib.rs``/``mod.rs``, or inside ``m/`` for a file ``m.rs``:
    module ``m::foo``, to any depth. An arrow A -> B is every path ``crate::b…`` written
    in the code of file A: ``use crate::b::…;``, grouped ``use crate::{a, b::{c, d}};``
    and inline paths such as ``crate::closed_loop::discrete_plant(…)``, and every
    ``super::…`` path, resolved from the module it is written in (an inline ``mod x { }``
    counts: ``super`` there is the file's module). A path names the deepest module file
    it passes through (``crate::a::b::Item`` is ``a::b`` when ``a/b.rs`` exists, else
    ``a``; ``crate::Item`` is the crate root). Comments (``//``, ``///``, ``//!``,
    ``/* */``, nested), string and character literals, and every item under
    ``#[cfg(test)]`` (from the attribute to the end of the item, by matching braces: the
    ``mod tests { … }`` blocks) are not code here; ``self::`` paths and bare relative
    paths reach only the module itself and its children. A module's arrows to itself
    and to its own children (``crate::a::b`` from ``a``) are not cycles: a module owns
    its children. The check runs twice, at full granularity (``a::b``) and with every
    module collapsed to its top-level module under the crate root (``a``).

Python (``python/pipeflow``, subpackages such as ``paper/`` included)
    Read with :mod:`ast`. An arrow A -> B is every import in A that runs: at module level
    or inside a function (a lazy import still ties the two modules together), of the
    forms ``import pipeflow.x``, ``from pipeflow.x import y`` (to ``pipeflow.x.y`` when
    that is a module, else to ``pipeflow.x``), ``from pipeflow import x`` and the
    relative ``from . import x``, ``from .x import y``. Imports under
    ``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``) never run and do not count.
    A package is its ``__init__.py``: ``import pipeflow.paper`` is an arrow to
    ``pipeflow.paper``, and ``from pipeflow import __version__`` one to ``pipeflow``.
    The compiled extension (``pipeflow._core``, a ``.pyi`` stub here) is a leaf: no arrow.
    ``pipeflow/__init__.py`` imports the public API, so a submodule that imports
    ``pipeflow`` (even to read ``pipeflow.__version__``) is on a cycle through it: take
    such a value from the small module that defines it instead.

The cycles are the strongly connected components of the graph (Tarjan); each is
reported by the shortest cycle through each of its modules.
"""

from __future__ import annotations

import ast
import re
from collections import deque
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: module -> {module it imports: where (file:line and the path written)}
Graph = dict[str, dict[str, str]]

# ======================================================================================
# Rust
# ======================================================================================

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_RAW_STRING = re.compile(r'(?:b|c)?r(#*)"')
_NUMBER = re.compile(r"[0-9][A-Za-z0-9_]*")


def rust_tokens(text: str) -> list[tuple[str, int]]:
    """The tokens of Rust source `text` that matter for paths, as (text, line): idents,
    ``::`` and single punctuation; comments dropped, every literal one ``"<lit>"``."""
    out: list[tuple[str, int]] = []
    i, n, line = 0, len(text), 1
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif c.isspace():
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    line += text[i] == "\n"
                    i += 1
        elif (m := _RAW_STRING.match(text, i)) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            end = text.find('"' + m.group(1), m.end())
            end = n if end < 0 else end + 1 + len(m.group(1))
            line += text.count("\n", i, end)
            out.append(("<lit>", line))
            i = end
        elif c == '"' or (c in "bc" and text.startswith('"', i + 1)
                          and not (i and (text[i - 1].isalnum() or text[i - 1] == "_"))):
            j = i + (1 if c == '"' else 2)
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            line += text.count("\n", i, j)
            out.append(("<lit>", line))
            i = j + 1
        elif c == "'" or (c == "b" and text.startswith("'", i + 1)):
            j = i + (1 if c == "'" else 2)
            if j < n and text[j] == "\\":  # an escaped character literal
                k = text.find("'", j + 2)
                out.append(("<lit>", line))
                i = n if k < 0 else k + 1
            elif j + 1 < n and text[j + 1] == "'":  # a character literal
                out.append(("<lit>", line))
                i = j + 2
            else:  # a lifetime or a label
                m = _IDENT.match(text, j)
                out.append(("'" + (m.group() if m else ""), line))
                i = m.end() if m else j
        elif text.startswith("r#", i) and (m := _IDENT.match(text, i + 2)):  # a raw identifier
            out.append((m.group(), line))
            i = m.end()
        elif m := _IDENT.match(text, i):
            out.append((m.group(), line))
            i = m.end()
        elif m := _NUMBER.match(text, i):
            out.append(("<lit>", line))
            i = m.end()
        elif text.startswith("::", i):
            out.append(("::", line))
            i += 2
        else:
            out.append((c, line))
            i += 1
    return out


_OPEN, _CLOSE = "([{", ")]}"


def _attribute_end(toks: list[tuple[str, int]], i: int) -> int:
    """The index after the attribute ``#[…]`` or ``#![…]`` that starts at `i`."""
    j = i + 1 + (toks[i + 1][0] == "!")
    depth = 0
    while j < len(toks):
        t = toks[j][0]
        depth += (t in _OPEN) - (t in _CLOSE)
        j += 1
        if depth == 0:
            return j
    return j


def _is_test_cfg(attr: list[str]) -> bool:
    """Whether attribute tokens ``# [ cfg ( … ) ]`` keep their item to test builds:
    ``cfg(test)`` or ``cfg(all(test, …))``."""
    body = attr[attr.index("[") + 1:-1]
    if body[:2] != ["cfg", "("]:
        return False
    predicate = body[2:-1]
    return predicate == ["test"] or (predicate[:1] == ["all"] and "test" in predicate
                                     and not {"not", "any"} & set(predicate))


def _item_end(toks: list[tuple[str, int]], i: int) -> int:
    """The index after the item (or statement) starting at `i`: its ``;`` outside
    brackets, or the ``}`` that closes its first top-level ``{`` (a field, the last of
    its struct: the struct's ``}``, not consumed)."""
    depth = 0
    while i < len(toks):
        t = toks[i][0]
        if t == ";" and depth == 0:
            return i + 1
        if t in _OPEN:
            depth += 1
        elif t in _CLOSE:
            depth -= 1
            if depth < 0:
                return i
            if depth == 0 and t == "}":
                return i + 1
        i += 1
    return i


def strip_test_code(toks: list[tuple[str, int]]) -> list[tuple[str, int]] | None:
    """`toks` without the items under ``#[cfg(test)]`` (None: the file is ``#![cfg(test)]``)."""
    out: list[tuple[str, int]] = []
    i = 0
    while i < len(toks):
        if toks[i][0] == "#" and i + 1 < len(toks) and toks[i + 1][0] in ("[", "!"):
            end = _attribute_end(toks, i)
            attr = [t for t, _ in toks[i:end]]
            if _is_test_cfg(attr):
                if attr[1] == "!":
                    return None
                while end < len(toks) and toks[end][0] == "#":  # the item's other attributes
                    end = _attribute_end(toks, end)
                i = _item_end(toks, end)
                continue
            out.extend(toks[i:end])
            i = end
            continue
        out.append(toks[i])
        i += 1
    return out


def _use_tree(toks: list[tuple[str, int]], i: int, prefix: tuple[str, ...]) -> tuple[list[tuple[str, ...]], int]:
    """The paths of the path or use tree at `i` under `prefix`: ``a::b``, ``a::{b, c::d}``,
    ``*``, ``self``; returns them and the index after the tree."""
    t = toks[i][0] if i < len(toks) else ""
    if t == "{":
        paths: list[tuple[str, ...]] = []
        i += 1
        while i < len(toks) and toks[i][0] != "}":
            if toks[i][0] == ",":
                i += 1
                continue
            sub, i = _use_tree(toks, i, prefix)
            paths += sub
            while i < len(toks) and toks[i][0] not in (",", "}"):  # `as name`
                i += 1
        return paths, i + 1
    if t == "self":
        return [prefix], i + 1
    if _IDENT.fullmatch(t):
        path = (*prefix, t)
        if i + 2 < len(toks) and toks[i + 1][0] == "::" and (toks[i + 2][0] in ("{", "*")
                                                              or _IDENT.fullmatch(toks[i + 2][0])):
            return _use_tree(toks, i + 2, path)
        return [path], i + 1
    return [prefix], i + (t == "*")  # a glob, or a path that goes on with `::<T>`


def _rust_modules(src: Path) -> dict[tuple[str, ...], tuple[Path, list[tuple[str, int]]]]:
    """Every module of the crate in `src` reached from ``lib.rs`` by ``mod x;``: its path
    (() for the root), file and code tokens (test items stripped)."""
    modules: dict[tuple[str, ...], tuple[Path, list[tuple[str, int]]]] = {}
    pending = [((), src / "lib.rs")]
    while pending:
        path, file = pending.pop()
        toks = strip_test_code(rust_tokens(file.read_text(encoding="utf-8")))
        if toks is None:
            continue
        modules[path] = (file, toks)
        own_dir = file.parent if file.name in ("lib.rs", "main.rs", "mod.rs") else file.parent / file.stem
        inline: list[tuple[str, int]] = []  # (name, brace depth) of the inline modules we are in
        depth = 0
        for k, (t, _) in enumerate(toks):
            if t == "{":
                depth += 1
            elif t == "}":
                depth -= 1
                if inline and inline[-1][1] == depth:
                    inline.pop()
            elif t == "mod" and k + 2 < len(toks) and _IDENT.fullmatch(toks[k + 1][0]):
                name, after = toks[k + 1][0], toks[k + 2][0]
                if after == "{":
                    inline.append((name, depth))
                elif after == ";":
                    base = own_dir.joinpath(*(m for m, _ in inline))
                    for candidate in (base / f"{name}.rs", base / name / "mod.rs"):
                        if candidate.is_file():
                            pending.append(((*path, *(m for m, _ in inline), name), candidate))
                            break
    return modules


def rust_import_graph(src: Path, *, top_level: bool = False) -> Graph:
    """The arrows between the modules of the crate in `src` (see the module docstring);
    with `top_level`, every module collapsed to its top-level module."""
    modules = _rust_modules(src)
    graph: Graph = {}

    def name(path: tuple[str, ...]) -> str:
        path = path[:1] if top_level else path
        return "::".join(path) or "crate"

    for path, (file, toks) in modules.items():
        source = name(path)
        edges = graph.setdefault(source, {})
        inline: list[tuple[str, int]] = []
        depth = 0
        for k, (t, line) in enumerate(toks):
            if t == "{":
                depth += 1
                continue
            if t == "}":
                depth -= 1
                if inline and inline[-1][1] == depth:
                    inline.pop()
                continue
            if t == "mod" and k + 2 < len(toks) and toks[k + 2][0] == "{":
                inline.append((toks[k + 1][0], depth))
                continue
            if t not in ("crate", "super") or k + 1 >= len(toks) or toks[k + 1][0] != "::":
                continue
            if k and toks[k - 1][0] == "::":  # `super::super::x` is read from its first `super`
                continue
            if k >= 2 and toks[k - 1][0] == "in" and toks[k - 2][0] == "(":  # pub(in crate::a): a visibility
                continue
            j = k
            if t == "crate":
                base: tuple[str, ...] = ()
                j += 2
            else:
                base = (*path, *(m for m, _ in inline))
                while j + 1 < len(toks) and toks[j][0] == "super" and toks[j + 1][0] == "::":
                    base = base[:-1]
                    j += 2
            lead = "::".join(tok for tok, _ in toks[k:j] if tok != "::")
            targets, _ = _use_tree(toks, j, base)
            for target in targets:
                deepest = next(target[:d] for d in range(len(target), -1, -1) if target[:d] in modules)
                if deepest[:len(path)] == path:  # the module itself or one of its children
                    continue
                to = name(deepest)
                if to != source and to not in edges:
                    edges[to] = f"{file.relative_to(src.parent)}:{line} {'::'.join((lead, *target[len(base):]))}"
    return graph


# ======================================================================================
# Python
# ======================================================================================


def _python_modules(package: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of the package in `package`."""
    modules = {}
    for file in sorted(package.rglob("*.py")):
        parts = file.relative_to(package.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if all(p.isidentifier() for p in parts):
            modules[".".join(parts)] = file
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _runtime_imports(tree: ast.AST) -> Iterable[ast.Import | ast.ImportFrom]:
    """Every import of `tree` that can run: any depth, except under ``if TYPE_CHECKING:``."""
    todo: list[ast.AST] = [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))


def _imported(node: ast.Import | ast.ImportFrom, module: str, is_package: bool,
              known: set[str]) -> Iterable[tuple[str, str]]:
    """What `node` (in `module`) imports, absolute, as (name, the import as written): for
    ``from a import b``, ``a.b`` when that is in `known` (a module), else ``a``."""
    if isinstance(node, ast.Import):
        for alias in node.names:
            yield alias.name, f"import {alias.name}"
        return
    if node.level:  # relative: from the package of `module`, one level up per extra dot
        parts = module.split(".") if is_package else module.split(".")[:-1]
        parts = parts[:len(parts) - (node.level - 1)]
        base = ".".join([*parts, *([node.module] if node.module else [])])
    else:
        base = node.module or ""
    written = f"from {'.' * node.level}{node.module or ''} import"
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        yield (sub if sub in known else base), f"{written} {alias.name}"


def python_import_graph(package: Path) -> Graph:
    """The arrows between the modules of the Python package in `package` (see the module
    docstring)."""
    modules = _python_modules(package)
    top = package.name
    # compiled modules: a stub `x.pyi` or a library `x.cpython-….so`, `x.abi3.so` without an `x.py`
    extensions = {".".join((top, *f.relative_to(package).parent.parts, f.name.split(".")[0]))
                  for f in (*package.rglob("*.pyi"), *package.rglob("*.so"))} - set(modules)
    graph: Graph = {}
    for module, file in modules.items():
        edges = graph.setdefault(module, {})
        tree = ast.parse(file.read_text(encoding="utf-8"), filename=str(file))
        for node in _runtime_imports(tree):
            for target, written in _imported(node, module, file.name == "__init__.py", set(modules) | extensions):
                if target in extensions or not (target == top or target.startswith(top + ".")):
                    continue
                while target not in modules and "." in target:  # `pipeflow.x.attr` is `pipeflow.x`
                    target = target.rsplit(".", 1)[0]
                if target in modules and target != module and target not in edges:
                    edges[target] = f"{file.relative_to(package.parent)}:{node.lineno} {written}"
    return graph


# ======================================================================================
# Cycles
# ======================================================================================


def strongly_connected(graph: Graph) -> list[list[str]]:
    """The strongly connected components of `graph` (Tarjan, iterative), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []
    nodes = sorted(set(graph) | {t for edges in graph.values() for t in edges})
    for start in nodes:
        if start in index:
            continue
        work = [(start, iter(sorted(graph.get(start, {}))))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, successors = work[-1]
            for nxt in successors:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph.get(nxt, {})))))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        component.append(m)
                        if m == node:
                            break
                    components.append(sorted(component))
    return components


def find_cycles(graph: Graph) -> list[list[str]]:
    """The cycles of `graph`: for every module on one, the shortest cycle through it, as
    the chain of modules (first = last), each cycle once, rotated to start at its
    smallest module."""
    cycles: list[list[str]] = []
    for component in strongly_connected(graph):
        if len(component) < 2:
            continue
        inside = set(component)
        for start in component:
            parent: dict[str, str] = {}
            queue = deque([start])
            while queue:
                node = queue.popleft()
                if start in graph.get(node, {}):
                    chain = [node]
                    while chain[-1] != start:
                        chain.append(parent[chain[-1]])
                    chain.reverse()
                    first = chain.index(min(chain))
                    cycle = chain[first:] + chain[:first]
                    if cycle + [cycle[0]] not in cycles:
                        cycles.append(cycle + [cycle[0]])
                    break
                for nxt in sorted(graph.get(node, {})):
                    if nxt in inside and nxt not in parent and nxt != start:
                        parent[nxt] = node
                        queue.append(nxt)
    return sorted(cycles)


def describe(graph: Graph, cycles: list[list[str]]) -> str:
    """The cycles as chains ``a -> b -> a``, each arrow with where it is written."""
    lines = []
    for cycle in cycles:
        lines.append(" -> ".join(cycle))
        lines += [f"    {a} -> {b}: {graph[a][b]}" for a, b in zip(cycle, cycle[1:])]
    return "\n".join(lines)


# ======================================================================================
# The tests
# ======================================================================================

PACKAGES = {
    "pipe-core": ("rust", ROOT / "crates" / "pipe-core" / "src"),
    "pipe-py": ("rust", ROOT / "crates" / "pipe-py" / "src"),
    "pipeflow": ("python", ROOT / "python" / "pipeflow"),
}


def import_graphs(kind: str, path: Path) -> dict[str, Graph]:
    """The graphs a package is checked on, by name."""
    if kind == "rust":
        return {"modules": rust_import_graph(path), "top-level modules": rust_import_graph(path, top_level=True)}
    return {"modules": python_import_graph(path)}


def cycle_report(kind: str, path: Path) -> str:
    """Every cycle of the package at `path`, readable ("" when there is none)."""
    parts = []
    for granularity, graph in import_graphs(kind, path).items():
        cycles = find_cycles(graph)
        if cycles:
            parts.append(f"{len(cycles)} import cycle(s) among the {granularity} of {path.relative_to(ROOT)}:\n"
                         + describe(graph, cycles))
    return "\n".join(parts)


@pytest.mark.parametrize("package", list(PACKAGES))
def test_modules_import_only_downward(package: str) -> None:
    kind, path = PACKAGES[package]
    if not path.is_dir():
        pytest.skip(f"{path} is not in this checkout")
    report = cycle_report(kind, path)
    assert not report, "imports must point down a layering; break each cycle below:\n" + report


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text, encoding="utf-8")


def test_cycle_checker_finds_the_cycles_of_a_rust_crate(tmp_path: Path) -> None:
    src = tmp_path / "src"
    _write(src, {
        "lib.rs": "//! [`crate::b`] in a doc comment\npub mod a;\npub mod b;\npub mod c;\npub mod d;\n"
                  "pub use a::A;\nmod py { use super::b::B; }\n",
        # a -> b by an inline path, a -> d by a grouped use; its test module (which uses c) is no code
        "a.rs": "use crate::{d::{self, D}, error as _};\npub struct A;\n"
                "pub fn f() -> u8 { let s = \"crate::c::C\"; let ch = '{'; crate::b::g() /* crate::c */ }\n"
                "#[cfg(test)]\n#[allow(unused)]\nmod tests {\n    use crate::c::C;\n    fn t() { let _ = '}'; }\n}\n",
        # b -> a through the crate root's re-export is b -> crate (a module owns its children:
        # the root's arrows to them are no cycle); b -> a by a nested module's `super`
        "b.rs": "pub mod inner;\npub use crate::A as _A;\npub fn g() -> u8 { 0 }\npub struct B;\n",
        "b/inner.rs": "use super::super::a::A;\nuse super::g;\n",
        # c <-> d (after a test-only field that uses a); a raw string in d is no code
        "c.rs": "pub struct C {\n    #[cfg(test)]\n    t: crate::a::A\n}\nuse crate::d::D;\n",
        "d.rs": "pub struct D(pub crate::c::C);\nconst S: &str = r#\"crate::a\"#;\n"
                "#[cfg(test)]\nfn helper() -> [u8; 2] { crate::a::f(); [0; 2] }\n"
                "#[cfg(any(test, feature = \"x\"))]\nuse crate::A;\n",
        # declared nowhere: not a module
        "stray.rs": "use crate::a::A;\n",
    })
    full = rust_import_graph(src)
    assert {m: set(e) for m, e in full.items()} == {
        "crate": set(),
        "a": {"b", "d", "crate"},  # `error` is no module: a name in the crate root
        "b": {"crate"},
        "b::inner": {"a", "b"},
        "c": {"d"},
        "d": {"c", "crate"},  # cfg(any(test, …)) is code
    }
    assert full["a"]["b"] == "src/a.rs:3 crate::b::g"
    assert find_cycles(full) == [["c", "d", "c"]]
    top = rust_import_graph(src, top_level=True)
    assert find_cycles(top) == [["a", "b", "a"], ["c", "d", "c"]]
    report = describe(top, find_cycles(top))
    assert "a -> b -> a\n    a -> b: src/a.rs:3 crate::b::g\n    b -> a: src/b/inner.rs:1 super::super::a::A" in report


def test_cycle_checker_finds_the_cycles_of_a_python_package(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    _write(pkg, {
        "__init__.py": "from pkg._core import __version__\nfrom pkg.spec import Spec\nfrom pkg import results, sub\n",
        "_core.pyi": "__version__: str\n",
        "_version.py": "VERSION = '1'\n",
        # spec -> run lazily; run -> spec at module level: a cycle
        "spec.py": "from __future__ import annotations\nfrom typing import TYPE_CHECKING\n"
                   "from pkg import _core, _version\n"
                   "if TYPE_CHECKING:\n    from pkg.results import Result\n"
                   "class Spec:\n    def run(self):\n        from .run import go\n        return go(self)\n",
        "run.py": "import pkg.spec\n",
        # results -> pkg (the package __init__) for its version: a cycle through __init__
        "results.py": "import typing\nif typing.TYPE_CHECKING:\n    from pkg.spec import Spec\nelse:\n    Spec = None\n"
                      "def version():\n    from pkg import __version__\n    return __version__\n",
        "sub/__init__.py": "from . import leaf\n",
        "sub/leaf.py": "from .. import _version\nfrom ..results import version\n",
    })
    graph = python_import_graph(pkg)
    assert {m: set(e) for m, e in graph.items()} == {
        "pkg": {"pkg.spec", "pkg.results", "pkg.sub"},
        "pkg._version": set(),
        "pkg.spec": {"pkg._version", "pkg.run"},
        "pkg.run": {"pkg.spec"},
        "pkg.results": {"pkg"},
        "pkg.sub": {"pkg.sub.leaf"},
        "pkg.sub.leaf": {"pkg._version", "pkg.results"},
    }
    cycles = find_cycles(graph)
    assert cycles == [["pkg", "pkg.results", "pkg"], ["pkg", "pkg.sub", "pkg.sub.leaf", "pkg.results", "pkg"],
                      ["pkg.run", "pkg.spec", "pkg.run"]]
    assert "pkg.spec -> pkg.run: pkg/spec.py:8 from .run import go" in describe(graph, cycles)
