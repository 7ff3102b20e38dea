"""The ``rsra`` command-line tool.

Subcommand registry
-------------------
Each subcommand ``<name>`` lives in its own module ``rsra_tools.commands.<name>``
(dashes become underscores: ``replay-check`` -> ``rsra_tools/commands/replay_check.py``)
exposing two functions::

    def add_arguments(parser: argparse.ArgumentParser) -> None: ...
    def run(args: argparse.Namespace) -> int: ...          # process exit code

To add a subcommand, add its name and one-line help to ``COMMANDS`` below and
create the module. Modules are imported lazily: ``rsra --help`` imports none,
``rsra <name> ...`` imports only ``commands.<name>``. A listed subcommand whose
module does not exist yet prints ``rsra <name>: not implemented yet`` to
stderr and exits 2.
"""
import argparse
import importlib
import os
import sys

# name -> one-line help. Order is the order shown by ``rsra --help``.
COMMANDS = {
    'design': 'design the vibration controller (filters, gains) from the model config',
    'run': 'run the node graph (simulator, SAS, controller, recorder) and record MCAP',
    'analyze': 'analyze a recorded run (vibration levels, spectra, plots)',
    'replay-check': 'replay a recording through the controller and compare outputs',
    'bench': 'benchmark the control-law step and the node graph timing',
    'identify': 'least-squares fit of the 14-state model F, G from an excited recorded run',
    'compare-models': 'compare model files entry by entry (dominant F, G terms) and by eigenvalues',
    'trim': 'print the blade-element plant trim at an airspeed',
    'linearise': 'linearise the blade-element plant at trim into a model file (MBC, azimuth-averaged)',
    'identify-t': 'identify the HHC T matrix (N/rev cos/sin steps per control, in process)',
    'compare': 'compare runs or sweep results side by side (attenuation, speed, control)',
    'sweep': 'Monte Carlo / grid sweep of scenarios (local process pool or a Dask cluster)',
    'airspeed-sweep': 'trim the blade-element plant at each airspeed, run, plot truth N/rev against speed',
    'modes': 'rotating blade modes (FE, checked by Rayleigh-Ritz) and the fan plot, 0-110 % rotor speed',
    'fit-plant': 'calibrate the blade-element plant\'s physical parameters to a target linear model (N/rev paths)',
    'margins': 'damping, disk margins and the smallest destabilising plant change of a scenario\'s loop',
}

NOT_IMPLEMENTED = 2
#: An exception no command handled: one line naming it (the traceback with --debug or
#: RSRA_DEBUG=1).
EXIT_INTERNAL = 1


def module_name(command):
    """The module path of a subcommand.

    Parameters
    ----------
    command : str
        Subcommand name, e.g. ``'replay-check'``.

    Returns
    -------
    str
        ``'rsra_tools.commands.<command with dashes as underscores>'``.
    """
    return 'rsra_tools.commands.' + command.replace('-', '_')


def load_command(command):
    """Import the module of a subcommand.

    Parameters
    ----------
    command : str
        Subcommand name.

    Returns
    -------
    module or None
        ``rsra_tools.commands.<name>``, or None if that module does not exist (yet).

    Raises
    ------
    ModuleNotFoundError
        If the module exists but one it imports does not (other import errors propagate too).
    """
    name = module_name(command)
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:  # the module itself is missing, not one it imports
            return None
        raise


def build_parser(argv):
    """The ``rsra`` argument parser, with only the selected subcommand's options.

    Parameters
    ----------
    argv : list of str
        The command line (no program name); its first word not starting with ``-`` selects
        the subcommand whose module is imported (:func:`load_command`) to add its options and
        ``EPILOG``. The others get a bare parser, so ``rsra --help`` imports nothing.

    Returns
    -------
    argparse.ArgumentParser
        Every subcommand sets ``_command`` and ``_module`` (None when not loaded).
    """
    parser = argparse.ArgumentParser(
        prog='rsra',
        description='rsra-hil: Gupta & Du Val (1981) RSRA active vibration control '
                    'reproduced as a ROS 2 node graph.')
    parser.add_argument('--debug', action='store_true',
                        help='show the traceback of an unexpected error (also RSRA_DEBUG=1)')
    sub = parser.add_subparsers(dest='command', metavar='<command>')
    sub.required = True
    # Only the selected subcommand's module is imported (lazy); the others get a
    # bare parser so that `rsra --help` lists them without importing anything.
    selected = next((a for a in argv if not a.startswith('-')), None)
    for command, help_text in COMMANDS.items():
        p = sub.add_parser(command, help=help_text, description=help_text)
        p.set_defaults(_command=command, _module=None)
        if command == selected:
            module = load_command(command)
            if module is not None:
                module.add_arguments(p)
                if getattr(module, 'EPILOG', None):      # e.g. the exit codes
                    p.epilog = module.EPILOG
                    p.formatter_class = argparse.RawDescriptionHelpFormatter
                p.set_defaults(_module=module)
    return parser


def main(argv=None):
    """Run ``rsra`` on a command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The subcommand's exit code (None counts as 0); :data:`NOT_IMPLEMENTED` (2) for a listed
        subcommand without a module; :data:`EXIT_INTERNAL` (1) for an exception the subcommand
        did not handle (one line on stderr).

    Raises
    ------
    SystemExit
        From argparse: 2 for a usage error or unrecognised arguments, 0 for ``--help``.
    Exception
        The unhandled exception itself with ``--debug`` or ``RSRA_DEBUG`` set (not ``0``).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args, extra = parser.parse_known_args(argv)
    if args._module is None:
        print(f'rsra {args._command}: not implemented yet', file=sys.stderr)
        return NOT_IMPLEMENTED
    if extra:
        parser.error('unrecognized arguments: ' + ' '.join(extra))
    try:
        return int(args._module.run(args) or 0)
    except Exception as exc:  # noqa: BLE001 - the catch-all: one line, not a traceback
        if args.debug or os.environ.get('RSRA_DEBUG', '') not in ('', '0'):
            raise
        print(f'rsra {args._command}: unexpected error: {type(exc).__name__}: {exc} '
              '(rsra --debug or RSRA_DEBUG=1 shows the traceback)', file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == '__main__':
    sys.exit(main())
