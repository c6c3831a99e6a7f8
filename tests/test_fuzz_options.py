"""Issue 13: every command-line option, fuzzed: any value gives a run or one line and exit 1, never a traceback.

The options come from the parsers themselves (every option of every subcommand with a
checking ``type=``, and every output path), so a new option is fuzzed without being
listed here. Two levels: the parser alone (``pantomime.cli.parse``, thousands of values:
a value is accepted or refused in one line naming the option), and the whole command
line (``pantomime.cli.main``) with missing inputs, so that an accepted value runs until
the first input is read and refused: exit 1 and one line on stderr, whatever the value.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pantomime.cli import UsageError, build_parser, main, parse
from tests.fuzz_helpers import FUZZ, ODD_TOKENS, time_limit

MISSING = "no-such-input.csv"
#: arguments that make each command line complete, its inputs missing (so a run stops at the first read)
REQUIRED = {
    "compare": ["--set", MISSING, "--out", "out-compare"],
    "export-mjcf": ["--out", "out.xml"],
    "accelerometer-gravity": ["--out", "gravity.csv"],
    "drive": ["--rig", "default_maestro", "--dry-run"],
}
NO_RUN = {"view"}  # an accepted command line opens a viewer and waits: parsed only


def _subcommands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()):
    """(command words, parser) of every leaf subcommand."""
    found = False
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found = True
                yield from _subcommands(sub, (*prefix, name))
    if not found and prefix:
        yield prefix, parser


def _base(words: tuple[str, ...], sub: argparse.ArgumentParser) -> list[str]:
    """The command words, its positionals (missing inputs) and required options; --urdf missing too."""
    argv = list(words)
    for action in sub._actions:
        if not action.option_strings and action.dest != "help" and action.required and action.nargs != 0:
            argv.append("reach" if action.dest == "target" else MISSING)
    argv += REQUIRED.get(words[0], [])
    if any("--urdf" in a.option_strings for a in sub._actions):
        argv += ["--urdf", "no-such-arm.urdf"]
    return argv


def _options():
    """(base argv, option, is an output path) of every checked option of every subcommand."""
    out = []
    for words, sub in _subcommands(build_parser(full=True)):
        base = _base(words, sub)
        for action in sub._actions:
            if not action.option_strings or action.dest in ("help", "urdf", "muscles"):
                continue
            output = type(action).__name__ in ("_OutputPath", "_OutputDir")
            checked = action.type is not None and action.type is not Path and not action.choices
            if output or checked:
                out.append((base, action.option_strings[-1], output))
    return out


OPTIONS = _options()
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from((*ODD_TOKENS, "0", "1", "2", "-5", "1e-12", "1e9", "0.001", "parabola", "limited", "servo")),
    st.text(max_size=12),
)
RELATIVE = st.text(st.characters(blacklist_characters="/\x00"), min_size=1, max_size=12).filter(
    lambda x: x not in (".", "..")
)


def test_every_checked_option_is_found():
    names = {option for _, option, _ in OPTIONS}
    assert {"--rate", "--tol", "--gravity", "--timestep", "--fps", "--noise", "--max-lag", "--seed"} <= names
    assert {"--out", "--log", "--html", "--records"} & names == {"--out", "--html", "--records"}
    assert len(OPTIONS) >= 50


@settings(FUZZ, max_examples=2000)
@given(choice=st.integers(0, len(OPTIONS) - 1), value=VALUES)
def test_any_value_is_parsed_or_refused_in_one_line_naming_the_option(choice, value):
    base, option, _ = OPTIONS[choice]
    try:
        with time_limit():
            parse([*base, option, value])
    except UsageError as e:
        message = str(e)
        assert "\n" not in message and message.strip(), repr(message)
        assert option in message or "argument" in message, message


@pytest.fixture(scope="module")
def scratch():
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="pantomime-options-") as tmp:
        os.chdir(tmp)  # output paths are made here
        try:
            yield Path(tmp)
        finally:
            os.chdir(here)


RUNNABLE = [k for k, (base, _, _) in enumerate(OPTIONS) if base[0] not in NO_RUN]


@settings(FUZZ, max_examples=600)
@given(choice=st.sampled_from(RUNNABLE), value=VALUES, name=RELATIVE)
def test_any_value_on_the_command_line_is_one_line_and_exit_1(scratch, choice, value, name):
    base, option, output = OPTIONS[choice]
    argv = [*base, option, name if output else value]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), time_limit():
        code = main(argv)
    lines = [x for x in err.getvalue().splitlines() if x.strip()]
    assert "Traceback" not in err.getvalue(), err.getvalue()
    assert code == 1, (argv, err.getvalue())  # every input is missing: refused, whatever the option's value
    if lines and lines[0].startswith("pantomime drive: refused, nothing was sent"):
        assert all(x.startswith("  ") for x in lines[1:]), err.getvalue()  # the pre-flight list (docs/driver.md)
    else:
        assert len(lines) == 1 and lines[0].startswith("pantomime") and "error" in lines[0], err.getvalue()
