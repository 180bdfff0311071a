"""Errors that name what is wrong and where; entry points print them without a traceback."""

from __future__ import annotations

from pathlib import Path


class NodgazeError(Exception):
    """Base of the project's user-facing errors."""


class DataError(NodgazeError):
    """A file or folder that cannot be read as expected.

    ``DataError(path, "what is wrong")`` formats as ``"<path>: what is wrong"``; ``row`` (1-based line,
    frame or record number) is appended when given.
    """

    def __init__(self, path: str | Path, message: str, row: int | None = None):
        self.path = str(path)
        self.row = row
        self.message = message
        where = self.path if row is None else f"{self.path} (row {row})"
        super().__init__(f"{where}: {message}")


class ConfigError(NodgazeError):
    """A configuration value that is missing, of the wrong type or out of range."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"config value '{key}': {message}")


def require(condition: bool, key: str, message: str) -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``condition``."""
    if not condition:
        raise ConfigError(key, message)
