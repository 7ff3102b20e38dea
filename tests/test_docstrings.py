"""Docstrings as contracts (issue 31): numpydoc Parameters that match the signature.

Two checks over the public functions and methods (named in ``__all__``, or, without one, not
starting with ``_``) of the packages under ``src/``:

* every documented parameter exists in the signature and every argument of a documented
  function is documented (a contract that names a parameter the function does not take, or
  leaves one out, is wrong: mutation, delete one documented parameter, e.g. ``psi1`` from
  ``rsra_common.mbc.blade_azimuths``, and this fails naming it);
* every public function with arguments has a ``Parameters`` section, but in the files of
  ``NOT_YET`` (mutation: remove the section of ``mbc.mbc_names`` and this fails).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Module trees whose public functions all carry numpydoc Parameters (relative to src/).
CONTRACT_PACKAGES = (
    "rsra_common/rsra_common",
    "rsra_sim/rsra_sim",
    "vibration_controller/vibration_controller",
    "rsra_tools/rsra_tools",
    "rsra_tool_nodes/rsra_tool_nodes",
    "rsra_live/rsra_live",
)
#: Files not yet given full contracts: the numba kernels (their arguments are packed arrays,
#: documented in packing.py and the module docstrings), and modules at the 500-line cap
#: whose contracts need the module split first. Keep it short; the test below fails when a
#: listed file no longer needs to be here.
NOT_YET = {
    "rsra_sim/rsra_sim/blade_element/airfoil.py",
    "rsra_sim/rsra_sim/blade_element/dynamics.py",
    "rsra_sim/rsra_sim/blade_element/elastic.py",
    "rsra_sim/rsra_sim/blade_element/elastic_aero.py",
    "rsra_sim/rsra_sim/blade_element/kernel.py",
    "rsra_sim/rsra_sim/blade_element/kernel_elastic.py",
    "rsra_sim/rsra_sim/blade_element/terms.py",
    "rsra_sim/rsra_sim/linearise.py",
    "rsra_sim/rsra_sim/link.py",
    "rsra_sim/rsra_sim/plant.py",
    "rsra_sim/rsra_sim/sim_loops.py",
    "rsra_tools/rsra_tools/live/server.py",
    "rsra_tools/rsra_tools/stability/closed_loop.py",
    "rsra_tools/rsra_tools/studies/fit_plant.py",
}
_SECTION = re.compile(r"^\s*Parameters\s*\n\s*-{10}\s*\n(.*?)(?:\n\s*\n\s*[A-Z][a-z]+\s*\n\s*-{3,}|\Z)",
                      re.S | re.M)
_NAME = re.compile(r"^\s{0,8}(\*{0,2}[A-Za-z_][A-Za-z0-9_]*(?:\s*,\s*\*{0,2}[A-Za-z_][A-Za-z0-9_]*)*)"
                   r"\s*(?::|$)", re.M)


def _public(tree: ast.Module) -> list[ast.FunctionDef]:
    exported = None
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__"
                                                for t in node.targets):
            try:
                exported = set(ast.literal_eval(node.value))
            except ValueError:
                exported = None
    out: list[ast.FunctionDef] = []
    for node in tree.body:
        public = (node.name in exported) if exported is not None and hasattr(node, "name") \
            else not getattr(node, "name", "_").startswith("_")
        if isinstance(node, ast.FunctionDef) and public:
            out.append(node)
        elif isinstance(node, ast.ClassDef) and public:
            out += [m for m in node.body if isinstance(m, ast.FunctionDef)
                    and not m.name.startswith("_")]
    return out


def _arguments(fn: ast.FunctionDef) -> list[str]:
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in ("self", "cls")]
    if a.vararg:
        names.append("*" + a.vararg.arg)
    if a.kwarg:
        names.append("**" + a.kwarg.arg)
    return names


def _documented(doc: str) -> list[str] | None:
    m = _SECTION.search(doc)
    if m is None:
        return None
    body = m.group(1)
    indent = min((len(ln) - len(ln.lstrip()) for ln in body.splitlines() if ln.strip()), default=0)
    names: list[str] = []
    for ln in body.splitlines():
        if ln.strip() and len(ln) - len(ln.lstrip()) == indent:
            head = ln.strip().split(":")[0]
            names += [n.strip() for n in head.split(",") if n.strip()]
    return names


def _files() -> list[Path]:
    return sorted(p for p in (ROOT / "src").glob("*/*/**/*.py")
                  if "launch" not in p.parts and p.parts[-2] != "resource")


def test_documented_parameters_match_the_signature() -> None:
    wrong = []
    for path in _files():
        for fn in _public(ast.parse(path.read_text())):
            doc = ast.get_docstring(fn) or ""
            documented = _documented(doc)
            if documented is None:
                continue
            args = _arguments(fn)
            bare = {n.lstrip("*") for n in args}
            extra = [n for n in documented if n.lstrip("*") not in bare]
            missing = [n for n in args if n.lstrip("*") not in {d.lstrip("*") for d in documented}]
            if extra or missing:
                wrong.append(f"{path.relative_to(ROOT)}:{fn.lineno} {fn.name}: "
                             f"documented but not taken {extra}, taken but not documented {missing}")
    assert not wrong, "\n".join(wrong)


def _undocumented() -> dict[str, list[str]]:
    """``{file under src/: [public functions with arguments and no Parameters section]}``."""
    out: dict[str, list[str]] = {}
    for tree_dir in CONTRACT_PACKAGES:
        for path in sorted((ROOT / "src" / tree_dir).rglob("*.py")):
            rel = str(path.relative_to(ROOT / "src"))
            for fn in _public(ast.parse(path.read_text())):
                if _arguments(fn) and _documented(ast.get_docstring(fn) or "") is None:
                    out.setdefault(rel, []).append(f"{fn.lineno} {fn.name}")
    return out


def test_contract_packages_document_every_parameter() -> None:
    missing = {f: fns for f, fns in _undocumented().items() if f not in NOT_YET}
    assert not missing, "no Parameters section: " + repr(missing)


def test_every_not_yet_file_still_lacks_a_contract() -> None:
    """The NOT_YET list stays short and true (mutation: list a finished file: fails)."""
    done = sorted(NOT_YET - set(_undocumented()))
    assert not done, f"remove from NOT_YET (now documented): {done}"
