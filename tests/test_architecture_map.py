"""ARCHITECTURE.md names every module of the project (issue 31: it must list every subpackage).

Mutation: delete a module's name (e.g. ``warm.py``) from ARCHITECTURE.md and this fails naming
``src/rsra_tools/rsra_tools/runs/warm.py``.
"""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _modules() -> list[Path]:
    """Every Python module of the packages under src/ (package code, not setup or launch)."""
    return sorted(p for p in ROOT.glob("src/*/*/**/*.py")
                  if p.name != "__init__.py" and "launch" not in p.parts
                  and p.parts[-2] != "resource")


def test_architecture_names_every_module() -> None:
    text = (ROOT / "ARCHITECTURE.md").read_text()
    missing = [str(p.relative_to(ROOT)) for p in _modules()
               if not re.search(r"\b" + re.escape(p.stem) + r"(\.py)?\b", text)]
    assert not missing, f"ARCHITECTURE.md does not name: {missing}"


def test_architecture_names_every_package() -> None:
    text = (ROOT / "ARCHITECTURE.md").read_text()
    packages = sorted(p.name for p in (ROOT / "src").iterdir() if (p / "package.xml").exists())
    assert packages, "no packages found under src/"
    missing = [name for name in packages if name not in text]
    assert not missing, f"ARCHITECTURE.md does not name the packages {missing}"
