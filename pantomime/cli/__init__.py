"""The ``pantomime`` command line: one subcommand per job.

Each subcommand lives in the module that does the job, which declares ``COMMANDS``
(name -> one-line help) and ``add_parser(subparsers)``, registering the full parsers and
setting ``func(args) -> int``. Only the module of the command being run builds its
parsers (they may import what they need); the others contribute their one-line help, so
``pantomime --help`` and ``--version`` import nothing heavy. Shared options and the
checks of numbers on the command line live in :mod:`.options`.

What a user sees: results on stdout, the library's log messages (``logging``, logger
``pantomime``) on stderr as ``pantomime COMMAND: message`` at level INFO (``-q``:
warnings only, ``-v``: debugging detail), and any bad input (an option out of range, an
unwritable output path, a malformed file) as one line ``pantomime COMMAND: error: ...``
with exit code 1, before any work starts. Exit codes: 0 done, 1 bad input or a refused
run, 2 no command given, 130 Ctrl-C, :data:`EXIT_BUG` an internal error: its traceback
is shown, flagged as a bug to report. ``pantomime drive`` adds its own (``docs/driver.md``).
"""

from __future__ import annotations

import argparse
import atexit
import importlib
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from ..errors import LINE_BREAKS, PantomimeError, one_line
from ..warmup import NO_COLOURS
from .options import prepare_outputs, remove_if_empty
from .outputs import check_outputs, note_links
from .progress import CompileCounter

#: exit code of an internal error (sysexits' EX_SOFTWARE): a bug, reported with its traceback
EXIT_BUG = 70

#: Modules that contribute subcommands, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "pantomime.cli.predict",
    "pantomime.cli.design",
    "pantomime.cli.rig_design",
    "pantomime.cli.sensitivity",
    "pantomime.cli.correct",
    "pantomime.cli.export",
    "pantomime.calibrate.cli",
    "pantomime.driver.cli",
    "pantomime.observe.cli",
    "pantomime.identify.cli",
    "pantomime.video.cli",
    "pantomime.viewer.cli",
)


def _shown(message: str, newlines: bool = True, argv: Sequence[str] = ()) -> str:
    """``message`` with the line-breaking characters a user's text may carry escaped.

    Line feeds are kept with ``newlines`` (a refusal that lists several problems keeps
    its lines), except inside the words of ``argv`` (a file name given on the command
    line, and each of its path's parts), which are escaped wherever the message quotes them.
    """
    if not newlines:
        return one_line(message)
    words = {w for word in argv for w in (word, *Path(word).parts) if one_line(w) != w}
    for word in sorted(words, key=len, reverse=True):
        message = message.replace(word, one_line(word))
    return "".join(LINE_BREAKS.get(c, c) if c != "\n" else c for c in message)


class UsageError(PantomimeError):
    """A bad command line: argparse's message, shown as one line (exit 1).

    Attributes:
        prog: the command as argparse names it (``pantomime calibrate hooke``).
    """

    def __init__(self, message: str, prog: str = "pantomime"):
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line ``pantomime COMMAND: error: ...`` (exit 1), not usage + exit 2."""

    def error(self, message: str):
        """Raise :class:`UsageError` (``main`` prints it) instead of printing the usage and exiting 2."""
        raise UsageError(f"{message} (see {self.prog} --help)", self.prog)


def build_parser(command: str | None = None, full: bool = False) -> argparse.ArgumentParser:
    """The argument parser (SI units throughout).

    Args:
        command: the subcommand about to run: only its module builds its full parsers.
        full: build every subcommand's full parser (for documentation and tests).
    """
    from .. import __version__

    parser = _Parser(
        prog="pantomime",
        description="Predict, drive and check the motion of the PANTOMIME muscle-driven arm. "
        "SI units: seconds, metres, radians, newtons (degrees only where an option says so).",
    )
    parser.add_argument("--version", action="version", version=f"pantomime {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="also show debugging detail on stderr")
    parser.add_argument("-q", "--quiet", action="store_true", help="show only warnings and errors on stderr")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        module = importlib.import_module(name)
        if full or command in module.COMMANDS:
            module.add_parser(subparsers)
        else:
            for sub, help_text in module.COMMANDS.items():
                subparsers.add_parser(sub, help=help_text, add_help=False)
    return parser


def _command_in(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (its first word that is not an option), or None."""
    return next((word for word in argv if not word.startswith("-")), None)


class _Messages(logging.Formatter):
    """``pantomime COMMAND: message``, the form of every line the command line writes to stderr."""

    def __init__(self, command: str):
        super().__init__(f"pantomime {command}: %(message)s")


def _show_log(args: argparse.Namespace) -> logging.Handler:
    """Send the package's log records to stderr at the level the options ask for."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_Messages(args.command))
    logger = logging.getLogger("pantomime")
    logger.setLevel(logging.DEBUG if args.verbose else logging.WARNING if args.quiet else logging.INFO)
    logger.addHandler(handler)
    return handler


def parse(argv: Sequence[str]) -> argparse.Namespace:
    """Parse ``argv`` into the command's arguments, every number checked; raises :class:`UsageError`."""
    return build_parser(_command_in(argv)).parse_args(list(argv))


def run() -> None:
    """The ``pantomime`` program: :func:`main`, then an exit that skips only the interpreter's teardown.

    Why: tearing down numba's and LLVM's objects after the exit handlers costs ~0.2 s after
    every command that predicted (docs/performance.md, "The command line"). The exit goes
    as a normal one (non-daemon threads joined, every exit handler run: multiprocessing's
    children, logging's flush), except that the handler registered first, which runs
    last, flushes the output and leaves with :func:`os._exit`. Every file was already
    written and closed by the command.
    """
    code: list[int | None] = [None]
    atexit.register(_leave, code)  # registered first, so it runs after every other exit handler
    code[0] = main()
    sys.exit(code[0])


def _leave(code: list[int | None]) -> None:
    """The last exit handler: flush what is left to say, then leave without the interpreter's teardown."""
    if code[0] is None:
        return  # main did not return (argparse's --help and --version exit on their own): a normal exit
    logging.shutdown()  # registered before run() started: it would run after this handler
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:  # the reader went away (``pantomime ... | head``): nothing more to say
        code[0] = code[0] or 1
    os._exit(code[0])


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else argv
    command = _command_in(argv) or "pantomime"
    handler, created = None, []
    code = EXIT_BUG
    # numba's colouring of its (many, internal) typing errors costs 3-4 % of a first compile where colorama
    # is installed; its switch is read at numba's first import, which a command's parser may make (a user's
    # value is kept; the command's child processes inherit it)
    os.environ.setdefault(NO_COLOURS, "1")
    try:
        parser = build_parser(_command_in(argv))
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        handler = _show_log(args)
        created = prepare_outputs(args)
        note_links(args)
        check_outputs(args)  # before any work: an existing output is refused without --overwrite
        with CompileCounter(f"pantomime {args.command}"):
            code = int(args.func(args) or 0)
        return code
    except UsageError as e:
        print(f"{e.prog}: error: {_shown(str(e), newlines=False)}", file=sys.stderr)
        return 1
    except PantomimeError as e:
        print(f"pantomime {command}: error: {_shown(str(e), argv=argv)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"pantomime {command}: interrupted", file=sys.stderr)
        return 130
    except OSError as e:  # the environment (a full disk, a vanished directory), not the input or a bug
        where = f" ({e.filename})" if e.filename else ""
        print(f"pantomime {command}: error: {_shown(f'{e.strerror or e}{where}', newlines=False)}", file=sys.stderr)
        return 1
    except Exception:  # anything else is a bug: show where, and ask for a report
        import traceback

        traceback.print_exc()
        print(
            f"pantomime {command}: internal error: this is a bug in pantomime, not in your input; please report "
            "it to the PANTOMIME maintainers with the command line and the traceback above",
            file=sys.stderr,
        )
        return EXIT_BUG
    finally:
        if code != 0:
            remove_if_empty(created)  # the output directories this run made, if it wrote nothing there
        if handler is not None:
            logging.getLogger("pantomime").removeHandler(handler)


if __name__ == "__main__":
    sys.exit(main())
