"""The package layering holds in the sources: rsra_common is the leaf, rsra_sim and
vibration_controller are independent of each other and of the tools, and every module takes the
shared name tables from rsra_common.interfaces instead of spelling them again."""
import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGES = ("rsra_common", "rsra_sim", "vibration_controller", "rsra_tools")
#: package -> the rsra packages it must not import (at any level, lazily or not)
FORBIDDEN = {
    "rsra_common": {"rsra_sim", "vibration_controller", "rsra_tools"},
    "rsra_sim": {"vibration_controller", "rsra_tools"},
    "vibration_controller": {"rsra_sim", "rsra_tools"},
}


def _imported_packages(path: Path) -> set:
    tree = ast.parse(path.read_text(), str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_only_what_it_may(package):
    bad = []
    for path in sorted((SRC / package / package).rglob("*.py")):
        hit = _imported_packages(path) & FORBIDDEN[package]
        if hit:
            bad.append(f"{path.relative_to(SRC)} imports {', '.join(sorted(hit))}")
    assert not bad, "\n".join(bad)


def test_the_six_acceleration_names_are_spelled_once():
    # A tuple or list literal of the six names in ACCEL_FIELDS order is a copy of the table
    # (a display order, e.g. the PSD figure's panels, is another matter).
    from rsra_common.interfaces import ACCEL_FIELDS
    copies = []
    for package in PACKAGES:
        for path in sorted((SRC / package / package).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, (ast.Tuple, ast.List)):
                    vals = tuple(e.value for e in node.elts if isinstance(e, ast.Constant))
                    if vals == ACCEL_FIELDS:
                        copies.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert copies == ["rsra_common/rsra_common/interfaces.py:" + _line_of_accel_fields()], copies


def _line_of_accel_fields() -> str:
    text = (SRC / "rsra_common/rsra_common/interfaces.py").read_text()
    m = re.search(r"^ACCEL_FIELDS = ", text, re.M)
    return str(text[:m.start()].count("\n") + 1)
