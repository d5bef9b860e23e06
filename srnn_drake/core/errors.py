"""Errors that mean "bad input": the CLI reports them on one line and exits 2."""


class ConfigError(ValueError):
    """A scenario, parameter or command-line value is outside its allowed range."""


class ModelFileError(ConfigError):
    """A saved model file is missing, damaged, or does not match what was expected."""


class UsageError(ConfigError):
    """Bad input from the user on the command line: reported on one line, exit code 2."""
