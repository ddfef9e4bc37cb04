"""The error hierarchy. Exit codes are assigned to these in one place: ``commands.main``."""


def describe(exc: BaseException) -> str:
    """An exception as one line: ``Type: message``."""
    text = str(exc).strip().replace("\n", " ")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def internal_error_message(exc: BaseException) -> str:
    """How an unexpected exception (a bug, never a result) is reported."""
    return f"internal error: {describe(exc)}"


class HoldoutError(Exception):
    """Base class of every error the tool reports to its user."""


class BadInputError(HoldoutError):
    """The input or the usage is wrong (exit code 2)."""


class NoEvaluableViewsError(HoldoutError):
    """Nothing could be evaluated, so there is no score (exit code 3)."""


class GateNotMetError(HoldoutError):
    """``--min-confidence`` was given and the confidence is below it (exit code 4)."""


class CheckFailedError(HoldoutError):
    """``check`` reached a FAIL verdict (exit code 1)."""


class UnverifiedError(HoldoutError):
    """``check`` found no external reference, so accuracy is UNVERIFIED (exit code 5)."""
