"""Docstrings as contracts (issue 31): numpydoc Parameters that match the signature.

Two checks over the public functions and methods (named in ``__all__``, or, without one, not
starting with ``_``) of the packages under ``src/``:

* every documented parameter exists in the signature and every argument of a documented
  function is documented (a contract that names a parameter the function does not take, or
  leaves one out, is wrong: mutation, delete one documented parameter, e.g. ``psi1`` from
  ``rsra_common.mbc.blade_azimuths``, and this fails naming it);
* in the packages whose contracts are complete (``CONTRACT_PACKAGES``), every public function
  with arguments has a ``Parameters`` section (mutation: remove the section of
  ``mbc.mbc_names`` and this fails).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Module trees whose public functions all carry numpydoc Parameters (relative to src/).
CONTRACT_PACKAGES = (
    "rsra_common/rsra_common",
    "vibration_controller/vibration_controller",
    "rsra_tools/rsra_tools/analysis",
)
#: Files of those trees not yet given contracts (another change owns them): keep it short.
NOT_YET = {
    "rsra_common/rsra_common/interfaces.py",
    "rsra_tools/rsra_tools/analysis/core.py",
    "rsra_tools/rsra_tools/analysis/stations.py",
    "rsra_tools/rsra_tools/analysis/report.py",
    "vibration_controller/vibration_controller/design.py",
    "vibration_controller/vibration_controller/node_shell.py",
    "vibration_controller/vibration_controller/controller_node.py",
    "vibration_controller/vibration_controller/hhc_node.py",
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


def test_contract_packages_document_every_parameter() -> None:
    undocumented = []
    for tree_dir in CONTRACT_PACKAGES:
        for path in sorted((ROOT / "src" / tree_dir).rglob("*.py")):
            rel = str(path.relative_to(ROOT / "src"))
            if rel in NOT_YET:
                continue
            for fn in _public(ast.parse(path.read_text())):
                if _arguments(fn) and _documented(ast.get_docstring(fn) or "") is None:
                    undocumented.append(f"{rel}:{fn.lineno} {fn.name}")
    assert not undocumented, "no Parameters section:\n" + "\n".join(undocumented)
