"""Entry point of the ``synergrasp`` command."""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Sequence

from synergrasp import __version__
from synergrasp.cli.arguments import check_arguments, locked_outputs
from synergrasp.errors import InvalidParameterError, SynergraspError

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """argparse with the project's one-line error form (argparse already exits with 2 on usage errors)."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised through the CLI tests
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


# The subcommand modules, in the order of ``synergrasp --help``. Each has ``register(subparsers)``.
COMMAND_MODULES = (
    "robots",
    "objects",
    "render",
    "generate",
    "learn",
    "synthesize",
    "evaluate",
    "validate",
    "dataset",
    "exchange",
    "inspect",
    "demonstrate",
    "track",
    "map",
    "mnn",
    "reach",
    "experiment",
    "demo",
    "ros",
)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="synergrasp",
        description="Synergy-based robotic grasping: grasp datasets, synergies, graspable spaces, fast synthesis, physics.",
    )
    parser.add_argument("--version", action="version", version=f"synergrasp {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"synergrasp.cli.{name}").register(subparsers)
    return parser


def _fold_sidecar(args: argparse.Namespace) -> None:
    """``--hand H --sidecar S`` -> ``args.hand = "H?sidecar=S"`` (the spec every reader of the hand loads)."""
    if getattr(args, "sidecar", None) is None:
        return
    if args.hand is None:
        raise InvalidParameterError("--sidecar needs --hand: the hand the sidecar describes")
    from synergrasp.robots.model import with_sidecar

    args.hand = with_sidecar(args.hand, args.sidecar)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    try:  # building the parser imports the library: Ctrl-C this early is one line too
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("synergrasp: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not getattr(args, "handler", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    previous = _interrupt_on_terminate()
    try:
        _fold_sidecar(args)
        check_arguments(args)
        with locked_outputs(args):
            return int(args.handler(args) or EXIT_OK)
    except SynergraspError as error:
        print(f"synergrasp {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:  # e.g. an output folder that does not exist or is not writable
        where = f" {error.filename}" if error.filename else ""
        print(f"synergrasp {args.command}: error:{where}: {error.strerror or error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"synergrasp {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _interrupt_on_terminate() -> object:
    """Make SIGTERM (``kill``, ``timeout``, a batch scheduler's time limit) end a command as Ctrl-C does, keeping what
    it finished; returns the previous handler (None off the main thread, where handlers cannot be set)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_interrupt)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
