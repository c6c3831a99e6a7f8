"""Shared pieces of the property-based tests: text mutations, a hang guard, the one outcome rule.

The rule every reader and every option obeys: any input gives a result or one
:class:`~pantomime.errors.PantomimeError` whose message is one line; never another
exception, never a hang. Inputs are valid files mutated as a spreadsheet, a text editor
or a lost track would (cells replaced by odd tokens, lines dropped, duplicated or cut,
delimiters and line endings changed, a byte-order mark, random text), plus arbitrary
text. Hypothesis runs derandomized (the same examples every run: CI is deterministic).
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable, Iterator

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from pantomime.errors import PantomimeError

CASE_LIMIT = 10.0  # [s] one case taking longer is a hang (every reader answers in milliseconds)
#: the fuzz profile: derandomized (deterministic), no example database, the hang guard instead of a deadline
FUZZ = settings(
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
)

#: cells a spreadsheet, a digitiser or a typo puts where a number belongs
ODD_TOKENS = (
    "", " ", "nan", "NaN", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e400", "1e-320", "0", "-0", "-1",
    "1,5", "1.5.2", "0x10", "abc", "None", "true", '"', '""', "'", "\ufeff", "\u00a0", "\u221e", "1e", "--",
    "#", "# frame: camera", "[m]", "(ft)", "\t", ";", "9" * 400,
)  # fmt: skip


class CaseTimeout(BaseException):
    """A case ran past CASE_LIMIT: a hang (a BaseException, so no reader's ``except Exception`` hides it)."""


@contextlib.contextmanager
def time_limit(seconds: float = CASE_LIMIT) -> Iterator[None]:
    """Raise :class:`CaseTimeout` in the block after ``seconds`` (SIGALRM; main thread only)."""

    def expired(signum, frame):
        raise CaseTimeout(f"no result within {seconds} s: a hang")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def outcome(call: Callable[[], object]) -> str:
    """'read' or 'refused' (a one-line PantomimeError); anything else fails the test."""
    try:
        with time_limit():
            call()
    except PantomimeError as e:
        message = str(e)
        assert message.strip(), f"an empty error message from {type(e).__name__}"
        assert len(message.splitlines()) == 1, f"a {type(e).__name__} of several lines: {message!r}"
        return "refused"
    return "read"


def _split_cells(line: str) -> tuple[list[str], str]:
    for delimiter in (",", "\t", ";", " "):
        if delimiter in line:
            return line.split(delimiter), delimiter
    return [line], ","


@st.composite
def mutated(draw, text: str, max_edits: int = 3) -> str:
    """``text`` with 1 to ``max_edits`` edits of the kinds a broken file shows."""
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, max_edits))):
        if not lines:
            lines = [draw(st.text(max_size=40))]
        k = draw(st.integers(0, len(lines) - 1))
        edit = draw(
            st.sampled_from(("cell", "cell", "cell", "drop", "duplicate", "cut", "insert", "swap", "units", "empty"))
        )
        if edit == "cell":
            cells, delimiter = _split_cells(lines[k])
            j = draw(st.integers(0, len(cells) - 1))
            cells[j] = draw(st.one_of(st.sampled_from(ODD_TOKENS), st.text(max_size=12)))
            lines[k] = delimiter.join(cells)
        elif edit == "drop":
            del lines[k]
        elif edit == "duplicate":
            lines.insert(k, lines[k])
        elif edit == "cut":
            lines[k] = lines[k][: draw(st.integers(0, len(lines[k])))]
            del lines[k + 1 :]
        elif edit == "insert":
            where = draw(st.integers(0, len(lines[k])))
            lines[k] = lines[k][:where] + draw(st.text(max_size=8)) + lines[k][where:]
        elif edit == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[k], lines[j] = lines[j], lines[k]
        elif edit == "units":
            lines[k] = lines[k].replace("[", draw(st.sampled_from(("(", "[[", "", "[k"))))
        else:
            lines = [x for x in lines if x.startswith("#") or not x.strip()] if draw(st.booleans()) else lines[:1]
    out = "\n".join(lines) + draw(st.sampled_from(("\n", "", "\n\n")))
    style = draw(st.sampled_from(("as is", "as is", "bom", "crlf", "semicolon", "tab")))
    if style == "bom":
        out = "\ufeff" + out
    elif style == "crlf":
        out = out.replace("\n", "\r\n")
    elif style == "semicolon":
        out = out.replace(",", ";")
    elif style == "tab":
        out = out.replace(",", "\t")
    return out


def file_texts(seed: str) -> st.SearchStrategy[str]:
    """Mostly mutations of ``seed``, some arbitrary text."""
    return st.one_of(mutated(seed), mutated(seed), mutated(seed), st.text(max_size=200))
