"""Every function under src/ is short enough to hold in one reading (at most 80 lines of code:
its ``def`` line to its last line, less its docstring, the contract a reader reads apart),
except an explicit allow-list.

The allow-list is the numba kernel whose split would cost speed, and, for now, functions
another piece of work is splitting ("being split": remove the entry when it lands). Each
entry must still be long: a function that got short, or went away, fails the second test,
so the list stays short and true.

Mutations that fail it: a function of 81 lines anywhere under src/ (the first test); a
split function left on the allow-list (the second test).
"""
import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
MAX_LINES = 80

#: "file under src/<package>/<package>/ :: qualified name" -> why it may be longer
ALLOWED = {
    "rsra_sim/blade_element/dynamics.py::derivative":
        "the numba kernel: the measured split cost 10 % per call and changed its last bits "
        "(its physical terms are named in comments; docs/notes/flexible.md section 5)",
}


def _docstring_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of the function's docstring (0 without one)."""
    first = node.body[0] if node.body else None
    if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        return first.end_lineno - first.lineno + 1
    return 0


def _functions(tree: ast.AST, prefix: str = ""):
    """``(qualified name, lines)`` of every function, methods and nested ones included."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = prefix + node.name
            yield name, node.end_lineno - node.lineno + 1 - _docstring_lines(node)
            yield from _functions(node, name + ".")
        elif isinstance(node, ast.ClassDef):
            yield from _functions(node, prefix + node.name + ".")
        else:
            yield from _functions(node, prefix)


def _lengths() -> dict[str, int]:
    out = {}
    for package in sorted(p for p in SRC.iterdir() if (p / p.name).is_dir()):
        root = package / package.name
        for path in sorted(root.rglob("*.py")):
            rel = path.relative_to(package).as_posix()
            for name, lines in _functions(ast.parse(path.read_text(), str(path))):
                out[f"{rel}::{name}"] = lines
    return out


def test_the_lengths_are_measured_on_a_known_function():
    """The measure itself: this module's ``_functions`` is its def line to its last line, less
    its one-line docstring."""
    src = Path(__file__).read_text()
    tree = ast.parse(src)
    got = dict(_functions(tree))
    lines = src.splitlines()
    start = next(i for i, t in enumerate(lines) if t.startswith("def _functions("))
    end = next(i for i, t in enumerate(lines) if t.startswith("def _lengths(")) - 3
    assert got["_functions"] == end - start + 1 - 1


def test_no_function_is_over_80_lines_but_the_allowed():
    long = {k: n for k, n in _lengths().items() if n > MAX_LINES and k not in ALLOWED}
    assert not long, ("functions over 80 lines (split them along their steps): "
                      + ", ".join(f"{k} ({n})" for k, n in sorted(long.items())))


def test_every_allowed_function_is_still_long():
    lengths = _lengths()
    stale = {k: lengths.get(k) for k in ALLOWED if lengths.get(k, 0) <= MAX_LINES}
    assert not stale, ("allow-listed but not over 80 lines (or gone): remove from ALLOWED: "
                       + ", ".join(f"{k} ({n})" for k, n in sorted(stale.items())))
