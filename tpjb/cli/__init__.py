"""The ``tpjb`` command line.

Every command's module is imported only when that command runs (``tpjb --help`` imports
none), so the CLI costs no more than the layer it uses and no layer imports upward. Each
command module fills its own parser through the function named in ``COMMANDS``.

Exit codes: 0 success, 2 bad input (one line naming the field and its admissible range),
3 numerical failure (no equilibrium or no convergence, with the last residual), 4 an
optimum the full model does not confirm (`network optimise` checks it).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from importlib import import_module

# name: (module, function that fills the command's parser, one-line help)
COMMANDS = {
    "solve": ("tpjb.cli.bearing", "register_solve",
              "static equilibrium, performance and K, C of a bearing case"),
    "transient": ("tpjb.cli.bearing", "register_transient",
                  "time integration of journal, pads and sumps"),
    "validate": ("tpjb.cli.bearing", "register_validate",
                 "validation: the seed's flow rates, or every published comparison (all)"),
    "calibrate": ("tpjb.cli.bearing", "register_calibrate",
                  "fit supply parameters to measured flows, with cross-validation"),
    "rotor": ("tpjb.cli.rotor", "register",
              "rotordynamics of a rotor on its bearings (Campbell, unbalance)"),
    "train": ("tpjb.cli.train", "register",
              "training data: designs of experiments, runs, status"),
    "rom": ("tpjb.cli.rom", "register", "reduced bearing models: fit, validate, predict"),
    "laws": ("tpjb.cli.laws", "register",
             "heuristic flow / stiffness / damping laws: fit, show, validate, export to CasADi"),
    "network": ("tpjb.cli.network", "register",
                "lube-oil supply network: solve, simulate, optimise"),
    "examples": ("tpjb.cli.examples", "register",
                 "list the bundled cases, or copy them into a folder"),
    "demo": ("tpjb.cli.laws", "register_demo",
             "end to end on the bundled Step-1 bearing and test plant: full-model sweep, "
             "POD + laws, CasADi plant solved and optimised"),
}


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose usage errors (an option without its value, a value of the
    wrong type, an unknown option) are one ``tpjb: error:`` line and exit 2, as every other
    bad input, instead of the usage and a message headed by the sub-command."""

    def error(self, message):
        print(f"tpjb: error: {' '.join(message.split())} (see `{self.prog} --help`)",
              file=sys.stderr)
        self.exit(2)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser, with ``command``'s arguments filled in (the others are listed only)."""
    from tpjb import __version__

    parser = _Parser(prog="tpjb", description="Tilting-pad journal bearing "
                                     "toolkit: full TEHD model, reduced models, laws, plants")
    parser.add_argument("--version", action="version", version=f"tpjb {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, register, help_) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == command:
            getattr(import_module(module), register)(p)
    return parser


def synopsis() -> str:
    """One usage line per command and sub-command, as their ``--help`` prints it (``[-h]``
    left out, whitespace joined): the README's CLI overview. Imports every command module."""
    lines = []

    def walk(parser):
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            usage = " ".join(parser.format_usage().split()).removeprefix("usage: ")
            lines.append(usage.replace(" [-h]", ""))
        for action in subs:
            for child in action.choices.values():
                walk(child)

    for name in COMMANDS:
        top = build_parser(name)
        sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
        walk(sub.choices[name])
    return "\n".join(lines)


def _numpy_linalg_error():
    """numpy's LinAlgError, or a class nothing raises where numpy was never loaded."""
    np = sys.modules.get("numpy")
    return np.linalg.LinAlgError if np is not None else ArithmeticError


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """A warning as the user reads it: one ``tpjb: warning:`` line, no source path."""
    print(f"tpjb: warning: {' '.join(str(message).split())}", file=sys.stderr)


class _HeldWarnings:
    """``warnings.showwarning`` of a command: the toolkit's own categories print at once, as
    one line each; numpy's floating-point RuntimeWarnings (overflow, invalid value: a solver
    probing far from its answer) are held, and printed once each only if the command
    succeeds: a failure's exit 2 or 3 prints its one line and nothing else."""

    def __init__(self):
        self.held = {}

    def __call__(self, message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RuntimeWarning):
            self.held.setdefault(" ".join(str(message).split()), None)
        else:
            _one_line_warning(message, category, filename, lineno)

    def release(self):
        for text in self.held:
            print(f"tpjb: warning: {text}", file=sys.stderr)


def main(argv=None) -> int:
    from tpjb.threads import pin_environment

    pin_environment()  # before numpy loads: see tpjb.threads
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    try:
        args = build_parser(command if command in COMMANDS else None).parse_args(argv)
    except SystemExit as e:  # a usage error (one line, exit 2), --help or --version (exit 0)
        return e.code if isinstance(e.code, int) else 2
    from tpjb.errors import ConfigError, ConvergenceError

    held = _HeldWarnings()
    from tpjb.errors import Terminated

    def terminate(signum, frame):
        raise Terminated()

    try:
        old = signal.signal(signal.SIGTERM, terminate)  # as Ctrl-C: runs stop, work is kept
    except ValueError:  # not the main thread: leave the signal alone
        old = None
    try:
        with warnings.catch_warnings():
            if not os.environ.get("TPJB_DEBUG"):  # TPJB_DEBUG=1 keeps Python's format
                warnings.showwarning = held
            code = args.run(args)
        if code == 0:
            held.release()
        return code
    except ConfigError as e:
        print(f"tpjb: error: {e}", file=sys.stderr)
        return 2
    except ConvergenceError as e:
        print(f"tpjb: no solution: {e}", file=sys.stderr)
        return 3
    except (ArithmeticError, _numpy_linalg_error()) as e:  # a solver broke down on its numbers
        if os.environ.get("TPJB_DEBUG"):
            raise
        print(f"tpjb: no solution: numerical breakdown ({type(e).__name__}: {e}); the inputs are "
              "likely far outside a bearing's range (TPJB_DEBUG=1 shows where)", file=sys.stderr)
        return 3
    except BrokenPipeError:  # output piped into head & co. that stopped reading: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Terminated:
        print("tpjb: terminated (SIGTERM)", file=sys.stderr)
        return 143
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


if __name__ == "__main__":
    sys.exit(main())
