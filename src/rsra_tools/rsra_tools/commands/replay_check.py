"""``rsra replay-check BAG``: the control law offline over a recorded run vs the recorded commands.

    rsra replay-check RUN_DIR_OR_BAG [--tol 1e-12] [--model F] [--controller-config F]
                      [--gains F] [--rate HZ] [--json]

Feeds :class:`vibration_controller.controller.VibrationController` exactly what
the controller node fed it (``controller_node.ControllerNode``), from the
recorded sensor stream:

* one control step per RotorState (in step order; a step not newer than the
  last is skipped, as the node does), at ``t = rotor stamp_ns * 1e-9``;
* the accelerations and fuselage state of the latest recorded message whose
  step is <= that step (in lockstep: exactly step k, which the node waits for);
* the arrays built by the same ``rsra_common.interfaces`` conversions
  (``accel_array``, ``rotor_mbc_array``, ``fuselage_array``, ``stamp_ns_of``)
  applied to the recorded messages (rosbags-deserialized from the recorded
  CDR bytes), stamps as ``stamp_ns * 1e-9``.

It compares the output ``u`` with the recorded ``/rsra/swashplate/vibration``
command of the same step and prints the largest absolute difference per
channel. Exit 0 if every difference is <= ``--tol`` and every recorded command
has a computed step, 1 otherwise, 2 on bad input. For a lockstep run the
result is identical (0.0); for a real-time run the node's input pairing
depends on arrival order, which the bag does not keep, so differences are
expected there.

Controller settings come from the run record ``run.json`` written by
``rsra run`` next to the bag (``RUN_DIR/run.json`` for ``RUN_DIR/bag``):
model file, step rate, controller settings and gains file. Without a run
record: ``--model``, ``--controller-config`` and ``--gains`` (defaults: the
config/ files, gains designed from the model) and the step rate from the
recorded SimulatorStatus (or ``--rate``). Options override the run record.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from rsra_common import interfaces

EXIT_OK, EXIT_DIFF, EXIT_BAD_INPUT = 0, 1, 2


class CheckError(Exception):
    """A replay check that cannot run (bad input); the message says why."""

    pass


def add_arguments(parser) -> None:
    """Add the ``rsra replay-check`` arguments to ``parser``.

    Arguments: ``bag`` (run directory with ``bag/`` and ``run.json``, or a rosbag2 bag),
    ``--tol`` (largest allowed absolute difference [rad]; default 1e-12), ``--model FILE``,
    ``--controller-config FILE``, ``--gains FILE``, ``--rate HZ`` (each default: the run record,
    else ``config/rsra_hover_model.yaml``, ``config/controller.yaml``, gains designed from the
    model, the recorded SimulatorStatus), ``--json`` (one JSON object).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument('bag', help='run directory (with bag/ and run.json) or rosbag2 bag')
    parser.add_argument('--tol', type=float, default=1e-12,
                        help='largest allowed absolute difference [rad] (default 1e-12)')
    parser.add_argument('--model', metavar='FILE', help='model file (default: run record, '
                        'else config/rsra_hover_model.yaml)')
    parser.add_argument('--controller-config', metavar='FILE',
                        help='controller settings YAML (default: run record, else '
                             'config/controller.yaml)')
    parser.add_argument('--gains', metavar='FILE', help='gains file (default: run record, '
                        'else designed from the model)')
    parser.add_argument('--rate', type=float, metavar='HZ',
                        help='control step rate (default: run record, else recorded sim status)')
    parser.add_argument('--json', action='store_true', help='print one JSON object')


def locate(path: Path) -> tuple[Path, Path | None]:
    """The bag and run record of a run directory or bag.

    Parameters
    ----------
    path : pathlib.Path
        A run directory holding ``bag/``, or a bag directory or file.

    Returns
    -------
    bag : pathlib.Path
    run_json : pathlib.Path or None
        ``run.json`` beside the bag (or inside it), if any.

    Raises
    ------
    CheckError
        If ``path`` does not exist.
    """
    if not path.exists():
        raise CheckError(f'bag not found: {path}')
    if path.is_dir() and (path / 'bag').is_dir():
        bag = path / 'bag'
    else:
        bag = path
    for cand in (bag.parent / 'run.json', bag / 'run.json'):
        if cand.is_file():
            return bag, cand
    return bag, None


def read_raw(bag: Path, topics) -> tuple[dict, dict, object, bool]:
    """The raw CDR messages per topic of a bag (stream reader for an unfinalized bag).

    Parameters
    ----------
    bag : pathlib.Path
    topics : iterable of str
        Topics that must be present and non-empty.

    Returns
    -------
    tuple
        ``(raws {topic: [bytes]}, types {topic: type name}, rosbags typestore, truncated)``.

    Raises
    ------
    CheckError
        If the bag cannot be read, or a needed topic is missing or empty.
    """
    from rsra_tools.bag import read as bagio
    try:
        raws, types, store, _custom, truncated, _warnings = bagio.read_raw(bag)
    except bagio.BagError as err:
        raise CheckError(str(err)) from None
    missing = [t for t in topics if not raws.get(t)]
    if missing:
        raise CheckError(f'bag {bag} lacks topics needed for a replay check (or they are '
                         'empty): ' + ', '.join(missing))
    return raws, types, store, truncated


def controller_setup(args, record: dict | None, raws, types, store):
    """The control law built exactly as the controller node builds it.

    Options override the run record, which overrides the ``config/`` defaults; the step rate
    falls back to the first recorded SimulatorStatus.

    Parameters
    ----------
    args : argparse.Namespace
        ``model``, ``controller_config``, ``gains``, ``rate`` of :func:`add_arguments`.
    record : dict or None
        The run record (``run.json``): ``model_file``, ``controller``, ``gains_file``,
        ``step_rate_hz``.
    raws, types, store
        :func:`read_raw` output.

    Returns
    -------
    tuple
        ``(VibrationController, control names, source description)``.

    Raises
    ------
    CheckError
        If the step rate is unknown.
    ConfigError, GainsError, OSError, ValueError
        From loading the model, settings or gains, or a rate without a whole-ns period.
    """
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from dataclasses import replace
    from vibration_controller.controller import (build_controller, load_controller_settings,
                                                 parse_controller_settings)
    record = record or {}
    model_file = args.model or record.get('model_file') or str(config_path('rsra_hover_model.yaml'))
    model, _ = load_model(model_file)
    if args.controller_config:
        settings = load_controller_settings(args.controller_config, model.control_names)
    elif 'controller' in record:
        settings = parse_controller_settings(record['controller'], model.control_names,
                                             prefix='run.json controller')
    else:
        settings = load_controller_settings(str(config_path('controller.yaml')),
                                            model.control_names)
    gains_file = args.gains or settings.gains_file or record.get('gains_file') or ''
    rate = args.rate or record.get('step_rate_hz')
    if not rate and raws.get(interfaces.SIM_STATUS):
        rate = store.deserialize_cdr(raws[interfaces.SIM_STATUS][0], types[interfaces.SIM_STATUS]).step_rate_hz
    if not rate:
        raise CheckError('step rate unknown: no run.json, no SimulatorStatus in the bag; '
                         'give --rate')
    # Built exactly as the controller node builds it.
    period_s = interfaces.period_ns(float(rate)) * 1e-9
    ctrl, _ = build_controller(model_file, replace(settings, gains_file=gains_file), period_s)
    src = (f'model {model_file}, gains {gains_file or "(designed)"}, mode {settings.mode}, '
           f'{float(rate):g} Hz')
    return ctrl, list(ctrl.gains.control_names), src


def replay_check(ctrl, raws, types, store):
    """Run the controller over the recorded inputs, as the node fed it.

    One step per RotorState newer than the last, on the latest accelerations and fuselage
    state of step <= k; a RotorState with fewer than 3 MBC coordinates feeds NaN.

    Parameters
    ----------
    ctrl : vibration_controller.controller.VibrationController
    raws, types, store
        :func:`read_raw` output.

    Returns
    -------
    diff : ndarray, shape (4,)
        Largest ``|u_offline - u_recorded|`` per control [rad].
    facts : dict
        ``steps_computed``, ``commands_recorded``, ``compared``, ``max_abs_u_recorded``,
        ``commands_without_step``, ``steps_without_command``.
    """
    deser = store.deserialize_cdr

    def messages(topic):
        out = [deser(r, types[topic]) for r in raws.get(topic, ())]
        out.sort(key=lambda m: (m.step, interfaces.stamp_ns_of(m)))
        return out

    rotors = messages(interfaces.ROTOR_STATE)
    accels = messages(interfaces.ACCEL)
    fuses = messages(interfaces.FUSELAGE_STATE)
    recorded = {}
    for m in messages(interfaces.CMD_VIBRATION):
        recorded.setdefault(m.step, interfaces.command_array(m, np.zeros(4)))
    accel, rotor, fus = np.zeros(6), np.zeros(6), np.zeros(8)
    accel_stamp = fus_stamp = -1
    ia = jf = 0
    last_step = -1
    diff = np.zeros(4)
    peak = np.zeros(4)
    compared = 0
    computed = set()
    for msg in rotors:
        k = msg.step
        if k <= last_step:
            continue
        # Latest accelerations / fuselage state of step <= k (the node's "latest").
        while ia < len(accels) and accels[ia].step <= k:
            interfaces.accel_array(accels[ia], accel)
            accel_stamp = interfaces.stamp_ns_of(accels[ia])
            ia += 1
        while jf < len(fuses) and fuses[jf].step <= k:
            interfaces.fuselage_array(fuses[jf], fus)
            fus_stamp = interfaces.stamp_ns_of(fuses[jf])
            jf += 1
        try:
            interfaces.rotor_mbc_array(msg, rotor)
        except ValueError:
            rotor[:] = math.nan
        stamp = interfaces.stamp_ns_of(msg)
        last_step = k
        # the measured azimuth of this step, as the node passes it (azimuth-domain filters)
        r = ctrl.step(stamp * 1e-9, accel, accel_stamp * 1e-9, rotor, stamp * 1e-9, fus,
                      fus_stamp * 1e-9, float(msg.azimuth))
        computed.add(k)
        ref = recorded.get(k)
        if ref is not None:
            np.maximum(diff, np.abs(r.u - ref), out=diff)
            np.maximum(peak, np.abs(ref), out=peak)
            compared += 1
    facts = {'steps_computed': len(computed), 'commands_recorded': len(recorded),
             'compared': compared, 'max_abs_u_recorded': [float(v) for v in peak],
             'commands_without_step': len(set(recorded) - computed),
             'steps_without_command': len(computed - set(recorded))}
    return diff, facts


def run(args) -> int:
    """``rsra replay-check BAG``: the control law run offline over a recorded run, against
    the recorded commands.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: :data:`EXIT_OK` (0) when the replay matches, :data:`EXIT_DIFF` (1) when
        it does not, :data:`EXIT_BAD_INPUT` (2) for a bag or option refused.
    """
    try:
        bag, run_json = locate(Path(args.bag))
        record = None
        if run_json is not None:
            try:
                record = json.loads(run_json.read_text())
            except ValueError as err:
                raise CheckError(f'{run_json}: not valid JSON ({err})') from None
            if record.get('vibration_controller') is False:
                raise CheckError(f'{run_json}: the run had no vibration controller')
        need = (interfaces.ACCEL, interfaces.ROTOR_STATE, interfaces.CMD_VIBRATION)
        raws, types, store, truncated = read_raw(bag, need)
        from rsra_common.config import ConfigError
        from vibration_controller.gains import GainsError
        try:
            ctrl, names, src = controller_setup(args, record, raws, types, store)
            if ctrl.needs_fuselage and not raws.get(interfaces.FUSELAGE_STATE):
                raise CheckError(f'mode {ctrl.settings.mode} needs {interfaces.FUSELAGE_STATE}, '
                                 'which the bag lacks')
        except (ConfigError, GainsError, OSError, ValueError) as err:
            raise CheckError(f'controller setup: {err}') from None
        diff, facts = replay_check(ctrl, raws, types, store)
    except CheckError as err:
        print(f'rsra replay-check: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT
    ok = bool((diff <= args.tol).all()) and facts['commands_without_step'] == 0 \
        and facts['compared'] > 0
    result = {'bag': str(bag), 'run_record': str(run_json) if run_json else None,
              'controller': src, 'tol': args.tol, 'truncated': truncated,
              'max_abs_diff': {n: float(d) for n, d in zip(names, diff)},
              'max_abs_diff_all': float(diff.max()), **facts, 'ok': ok}
    if args.json:
        print(json.dumps(result))
    else:
        print(f'replay-check {bag} ({src})' + (' [truncated bag]' if truncated else ''))
        print(f'  {facts["compared"]} of {facts["commands_recorded"]} recorded commands '
              f'compared ({facts["steps_computed"]} steps computed)')
        for n, d in zip(names, diff):
            print(f'  {n:<9} max |u_offline - u_recorded| = {d:.3e} rad')
        if facts['commands_without_step']:
            print(f'  {facts["commands_without_step"]} recorded commands have no recorded '
                  'RotorState step')
        print(f'  {"OK" if ok else "MISMATCH"}: largest {diff.max():.3e} rad '
              f'(tol {args.tol:g})')
    return EXIT_OK if ok else EXIT_DIFF
