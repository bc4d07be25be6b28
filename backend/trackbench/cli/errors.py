"""How a sub-command reports bad input: raise UsageError; the entry point exits 2 with it."""

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input at the command-line boundary: the message is the one sentence shown."""
