"""Field checks shared by the parameter dataclasses: one ``ConfigError`` line naming the
field and its allowed range."""

from srnn_drake.core.errors import ConfigError


def check(ok: bool, message: str) -> None:
    """Raise ConfigError(``message``) unless ``ok``."""
    if not ok:
        raise ConfigError(message)


def check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    """Raise ConfigError naming field ``name`` unless ``value`` is one of ``choices``."""
    check(value in choices, f"{name} must be one of {list(choices)}, got {value!r}")
