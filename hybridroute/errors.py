"""One exception tree for the whole library, and the exit codes the CLI maps it to.

Outcomes of a computation (a check that fails, a guard never reached) are *data*, not
exceptions; exceptions are reserved for input that cannot be used at all.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Exit codes of the ``hybridroute`` command (documented in README.md, "Exit codes").
EXIT_OK = 0  #: every spec read, certified, and met its expectations
EXIT_FAILED = 1  #: a check failed, a simulation failed, or an expectation was missed
EXIT_INPUT = 2  #: a spec (or the command line) could not be used
EXIT_INTERNAL = 3  #: a bug in hybridroute: please report it


class HybridRouteError(Exception):
    """Base of every error hybridroute raises on purpose."""

    exit_code = EXIT_INTERNAL


@dataclass(frozen=True)
class SpecProblem:
    """One thing wrong with a spec, located as precisely as the input allows.

    ``line`` and ``col`` are 1-based; 0 means "unknown" (for instance a field that is missing
    altogether is reported at the mapping that should hold it).
    """

    file: str
    line: int
    col: int
    field: str
    message: str
    expected: str = ""

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}:{self.col}"
        tail = f" ({_short(self.expected)})" if self.expected else ""
        field = _short(self.field or "<document>", 200)
        return f"{where}: {field}: {_short(self.message)}{tail}"


#: characters of a message (or of what was expected) shown in one problem line: a message may quote
#: the user's own value, which can be thousands of characters long
MAX_MESSAGE = 400


def _short(text: str, limit: int = MAX_MESSAGE) -> str:
    """``text``, its middle elided when longer than ``limit`` (the end says what is wrong)."""
    return text if len(text) <= limit else text[:limit // 2] + "..." + text[-(limit // 2 - 3):]


#: problems listed per spec by the command line and in reports; the rest are counted
MAX_SHOWN_PROBLEMS = 50


class UsageError(HybridRouteError):
    """Arguments of a library call (or command line) that cannot be used: an unknown parameter, a
    γ* outside Fix(Φ), a value that is not a finite number."""

    exit_code = EXIT_INPUT


class SpecError(HybridRouteError):
    """A spec that cannot be used. Carries *every* problem found, not just the first.

    ``str()`` lists at most :data:`MAX_SHOWN_PROBLEMS` of them (see :meth:`lines`); ``problems``
    holds them all.
    """

    exit_code = EXIT_INPUT

    def __init__(self, problems: list[SpecProblem] | tuple[SpecProblem, ...]):
        if not problems:
            raise ValueError("SpecError needs at least one problem")
        self.problems: tuple[SpecProblem, ...] = tuple(problems)
        super().__init__("\n".join(self.lines()))

    def lines(self, limit: int = MAX_SHOWN_PROBLEMS) -> list[str]:
        """One line per problem, the first ``limit`` of them; when there are more, a last line,
        located at the first one left out, says how many (a spec with 100 000 problems would
        otherwise make 28 MB of report)."""
        shown = [str(p) for p in self.problems[:limit]]
        rest = len(self.problems) - limit
        if rest > 0:
            first = self.problems[limit]
            shown.append(str(SpecProblem(first.file, first.line, first.col, first.field,
                                         f"and {rest} more problem{'s' if rest > 1 else ''}, not listed",
                                         "fix the ones above first")))
        return shown


class ExpressionError(HybridRouteError):
    """An expression string that is not allowed. ``offset`` is the 0-based column in the text.

    Raised by :mod:`hybridroute.spec.expr`; the spec loader turns it into a located
    :class:`SpecProblem`.
    """

    exit_code = EXIT_INPUT

    def __init__(self, message: str, offset: int = 0, expected: str = ""):
        self.message = message
        self.offset = offset
        self.expected = expected
        super().__init__(message)


class SymbolicTimeout(HybridRouteError):
    """A symbolic computation ran past its time bound (see :mod:`hybridroute.timebox`)."""

    exit_code = EXIT_FAILED
