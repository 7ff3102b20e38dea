"""What every rsra node shell shares (no physics, no rclpy at import).

* :func:`config_path` -- the installed config file (``share/rsra_bringup/config/<name>``),
  falling back to the repository's ``config/`` when no install has it.
* :class:`ParamError` and :func:`declare` -- typed, range-checked ROS 2 parameters; a bad
  value raises ParamError naming the parameter (the nodes log it and exit
  :data:`EXIT_PARAM`).
* :func:`install_stop_handlers` -- SIGINT/SIGTERM/SIGHUP set a flag (no exception
  mid-publish), so the loops finish the step, publish a final status and exit 0; the node
  also stops when its parent process dies (:func:`rsra_common.procwatch.watch_parent`).
* Exit codes shared by the nodes: :data:`EXIT_PARAM`, :data:`EXIT_DIVERGED`,
  :data:`EXIT_STARTUP`.
"""
from __future__ import annotations

import math
import signal

from .paths import config_path as _config_path

__all__ = ["config_path", "ParamError", "declare", "StopFlag", "install_stop_handlers",
           "EXIT_PARAM", "EXIT_STARTUP", "EXIT_DIVERGED"]

EXIT_PARAM = 2       # malformed / out-of-range parameter or config value
EXIT_DIVERGED = 3    # divergence guard fired
EXIT_STARTUP = 4     # peers not discovered within startup_timeout_s


def config_path(name: str) -> str:
    """The installed config file, as a string (see :func:`rsra_common.paths.config_path`).

    Parameters
    ----------
    name : str
        File name under ``config/``, e.g. ``"rsra_hover_model.yaml"``.

    Returns
    -------
    str
        Its path; the file itself is not checked to exist.

    Raises
    ------
    FileNotFoundError
        If no ``config/`` tree is found (:func:`rsra_common.paths.config_dir`).
    """
    return str(_config_path(name))


class ParamError(ValueError):
    """A parameter value the node refuses.

    Attributes
    ----------
    name : str
        The parameter; the message says why it is refused.
    """

    def __init__(self, name: str, reason: str):
        self.name = name
        super().__init__(f"parameter '{name}': {reason}")


def declare(node, name: str, default, *, minimum=None, maximum=None, choices=None,
            exclusive_minimum=False):
    """Declare a ROS 2 parameter with a default and check its type and range.

    Declared with dynamic typing, so that a wrongly typed override reaches this check and
    is reported by name instead of as an rclpy exception. The type is the default's:
    ``bool``, ``float`` (an int override is accepted and converted), ``int``, ``str`` or a
    list of strings (``[]`` when unset).

    Parameters
    ----------
    node : rclpy.node.Node
        The node to declare the parameter on.
    name : str
        Parameter name.
    default : bool, float, int, str or list of str
        Default value; its type is the parameter's type.
    minimum, maximum : float, optional
        Inclusive bounds (``minimum`` exclusive with ``exclusive_minimum``).
    choices : collection, optional
        The values accepted.
    exclusive_minimum : bool
        Refuse a value equal to ``minimum``.

    Returns
    -------
    bool, float, int, str or list of str
        The checked value.

    Raises
    ------
    ParamError
        Naming the parameter, if rclpy cannot declare or read it, its value has the wrong
        type (a bool is not a number; a float is refused for an int), a float is not
        finite, it lies outside ``[minimum, maximum]``, or it is not in ``choices``.
    """
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.parameter import Parameter
    desc = ParameterDescriptor(dynamic_typing=True)
    try:
        if isinstance(default, list):    # string arrays: an empty default has no type
            value = (node.declare_parameter(name, default, desc) if default else
                     node.declare_parameter(name, Parameter.Type.STRING_ARRAY)).value
        else:
            value = node.declare_parameter(name, default, desc).value
    except Exception as exc:
        raise ParamError(name, f"cannot be read: {exc}") from None
    if isinstance(default, list):
        value = [] if value is None else value
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ParamError(name, f"expected a list of strings, got {value!r}")
        value = list(value)
    elif isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParamError(name, f"expected true/false, got {value!r}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(name, f"expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ParamError(name, f"must be finite, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamError(name, f"expected an integer, got {value!r}")
    elif isinstance(default, str):
        if not isinstance(value, str):
            raise ParamError(name, f"expected a string, got {value!r}")
    if minimum is not None and (value < minimum or (exclusive_minimum and value == minimum)):
        raise ParamError(name, f"must be {'>' if exclusive_minimum else '>='} {minimum}, "
                               f"got {value!r}")
    if maximum is not None and value > maximum:
        raise ParamError(name, f"must be <= {maximum}, got {value!r}")
    if choices is not None and value not in choices:
        raise ParamError(name, f"must be one of {', '.join(map(str, choices))}; got {value!r}")
    return value


class StopFlag:
    """A signal handler that only records the signal (no exception mid-publish).

    Calling it sets the flag and then ignores further stop signals
    (:func:`rsra_common.procwatch.ignore_stop_signals`), so the bounded stop cannot be cut
    short by a repeat.

    Attributes
    ----------
    set : bool
        True once a stop signal arrived.
    signum : int or None
        The signal that set it.
    """

    def __init__(self) -> None:
        self.set = False
        self.signum = None

    def __call__(self, signum, frame):
        from rsra_common.procwatch import ignore_stop_signals
        self.set = True
        self.signum = signum
        ignore_stop_signals()   # the stop is bounded; a repeat must not kill the exit


def install_stop_handlers() -> StopFlag:
    """Route SIGINT, SIGTERM and SIGHUP to a :class:`StopFlag` and start the parent watch.

    Returns
    -------
    StopFlag
        Set by the first stop signal, or by the death of the parent process
        (:func:`rsra_common.procwatch.watch_parent` sends SIGTERM).

    Notes
    -----
    Must be called from the main thread (Python's :func:`signal.signal` rule).
    """
    from .procwatch import STOP_SIGNALS, watch_parent
    flag = StopFlag()
    for sig in STOP_SIGNALS:
        signal.signal(sig, flag)
    watch_parent()
    return flag
