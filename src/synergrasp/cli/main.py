"""Entry point of the ``synergrasp`` command."""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Callable, Sequence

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
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code.

    Ctrl-C (SIGINT) and SIGTERM (``kill``, ``timeout``, a batch scheduler's time limit) end a command alike, with
    one line and exit 130, keeping what it finished. While the parser is built (the library is imported) they are
    only noted, and the command ends once the imports are done: a KeyboardInterrupt inside an extension module's
    import would come out as an ImportError and its traceback.
    """
    previous = _set_handlers(_note_stop)
    try:
        try:
            parser = build_parser()
            args = parser.parse_args(argv)
        finally:
            if previous is not None:
                _set_handlers(_raise_interrupt, interrupt=previous[signal.SIGINT])
        if _STOPPED:
            print("synergrasp: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        return _run(parser, args)
    finally:
        _STOPPED.clear()
        if previous is not None:
            for signum, handler in previous.items():
                signal.signal(signum, handler)


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    if not getattr(args, "handler", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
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


_STOPPED: list[int] = []  # the signals noted while the parser was built


def _note_stop(signum: int, frame: object) -> None:
    _STOPPED.append(signum)


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _set_handlers(terminate: Callable, interrupt: object | None = None) -> dict[int, object] | None:
    """Handle SIGTERM with ``terminate`` and SIGINT with ``interrupt`` (default: ``terminate`` too), but leave an
    ignored SIGINT ignored (a command a shell started in the background: Ctrl-C is not its to take); return the
    previous handlers, or None off the main thread (where handlers cannot be set)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    previous = {signal.SIGINT: signal.getsignal(signal.SIGINT), signal.SIGTERM: signal.getsignal(signal.SIGTERM)}
    if previous[signal.SIGINT] is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, interrupt if interrupt is not None else terminate)
    signal.signal(signal.SIGTERM, terminate)
    return previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
