"""The ``cr-design`` command line.

Each sub-command lives in its own module under ``cr_design.cli`` with a ``register(subparsers)``
function that adds its parser and sets ``func``. Bad input raises
[`InputError`][cr_design.errors.InputError]; `main` prints it as one line and exits with code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from cr_design import __version__
from cr_design.cli._common import Parser as _Parser
from cr_design.errors import InputError

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = ["targets", "target", "check", "simulate", "verify", "view", "optimize", "exhaustive", "build", "robustness", "hw", "calibrate", "reproduce"]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="cr-design",
        description="Design single-motor tendon-driven continuum robots that bend into a target curve.",
    )
    parser.add_argument("--version", action="version", version=f"cr-design {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"cr_design.cli.{name}").register(sub)
    parser.commands = sub.choices  # each sub-command's parser, by name (its own errors name it)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the subcommand that did not know them
        sub = parser if args.command is None else parser.commands[args.command]
        sub.error(f"unrecognized arguments: {' '.join(extra)}")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code = args.func(args)
    except InputError as exc:  # one line, whatever the user's input echoed in it
        print(f"cr-design: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cr-design: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
