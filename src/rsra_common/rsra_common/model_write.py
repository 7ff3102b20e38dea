"""Write a :class:`~rsra_common.model.RotorcraftModel` in the schema of ``config/rsra_hover_model.yaml``.

Identified and linearised models are written with this, so ``rsra design`` (and the simulator)
read them exactly like the paper's model. Numbers are written with 6 significant digits
(``%.6e``): far below the identification's own standard errors.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import yaml

from .model import RotorcraftModel, model_from_dict

__all__ = ["model_yaml_text", "write_model", "template_design"]


def template_design(path: str | Path) -> dict:
    """The raw ``design`` section of a model file, to be copied into a new model.

    Parameters
    ----------
    path : str or Path
        A model YAML file.

    Returns
    -------
    dict
        The unvalidated ``design`` mapping (``{}`` if the file has none).

    Raises
    ------
    ConfigError
        If the file cannot be read, is not YAML or is not a mapping.
    """
    from .config import load_yaml
    return dict(load_yaml(path).get("design") or {})


def _row(values) -> str:
    return "[" + ", ".join(f"{float(v): .6e}" for v in values) + "]"


def model_yaml_text(model: RotorcraftModel, design: Mapping, header: str = "") -> str:
    """YAML text of ``model`` with the design section ``design``, validated by re-parsing.

    Parameters
    ----------
    model : RotorcraftModel
        The model; matrices are written with 6 significant digits.
    design : Mapping
        The raw ``design`` section to write.
    header : str
        Comment lines put at the top of the file (each prefixed ``# ``).

    Returns
    -------
    str
        The file text.

    Raises
    ------
    ConfigError
        If the text does not parse back into a valid model and design
        (:func:`~rsra_common.model.model_from_dict`): a bad file is never returned.
    """
    out = []
    for line in header.strip("\n").splitlines():
        out.append(f"# {line}".rstrip())
    if header:
        out.append("")
    out.append(f"name: {yaml.safe_dump(model.name).strip().removesuffix('...').strip()}")
    out.append(f"description: {yaml.safe_dump(model.description, width=10**6).strip().removesuffix('...').strip()}")
    out.append(f"n_blades: {model.n_blades}")
    out.append(f"omega_rad_s: {model.omega:.6g}   # rotor speed Omega [rad/s]")
    out.append("")
    for key in ("state_names", "state_units", "control_names", "control_units"):
        out.append(f"{key}: [{', '.join(getattr(model, key))}]")
    out.append("")
    out.append(f"# F ({model.n_states} x {model.n_states}), columns in state order")
    out.append("F:")
    for name, row in zip(model.state_names, model.F):
        out.append(f"  - {_row(row)}  # {name}_dot")
    out.append("")
    out.append(f"# G ({model.n_states} x {model.n_controls}), columns: {', '.join(model.control_names)}")
    out.append("G:")
    for name, row in zip(model.state_names, model.G):
        out.append(f"  - {_row(row)}  # {name}_dot")
    out.append("")
    out.append(yaml.safe_dump({"design": dict(design)}, sort_keys=False, default_flow_style=None).rstrip())
    text = "\n".join(out) + "\n"
    model_from_dict(yaml.safe_load(text), source="<written model>")   # never write a bad file
    return text


def write_model(path: str | Path, model: RotorcraftModel, design: Mapping, header: str = "") -> Path:
    """Write ``model`` to ``path`` (see :func:`model_yaml_text`), creating parent directories.

    Parameters
    ----------
    path : str or Path
        The file to write (overwritten).
    model : RotorcraftModel
    design : Mapping
        The raw ``design`` section.
    header : str
        Comment lines for the top of the file.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ConfigError
        If the text does not validate (the file is not written; its parent directory
        is created first).
    OSError
        If the directory or file cannot be written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)   # `--out runs/new/x.yaml` just works
    path.write_text(model_yaml_text(model, design, header))
    return path
