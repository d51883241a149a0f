"""The project's base error: anything a user can cause, reported as one line."""


class DexDrummerError(Exception):
    """An error caused by input (a file, a name, a config): the CLI prints it and exits 2."""
