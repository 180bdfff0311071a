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

    def __reduce__(self):  # picklable with its fields: raised in a worker process, it reaches the parent intact
        return type(self), (self.path, self.message, self.row)


class ConfigError(NodgazeError):
    """A configuration value that is missing, of the wrong type or out of range."""

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"config value '{key}': {message}")

    def __reduce__(self):
        return type(self), (self.key, self.message)


def require(condition: bool, key: str, message: str) -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``condition``."""
    if not condition:
        raise ConfigError(key, message)


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of a file for the readers of outside files (a UTF-8 byte-order mark is dropped).

    Raises :class:`DataError` naming the file for a missing or unreadable file, and the byte offset and
    line (``row``) of the first byte that is not UTF-8 (a UTF-16 or Latin-1 file) or is a NUL byte.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise DataError(path, f"{what} not found") from None
    except OSError as e:
        raise DataError(path, f"cannot read {what} ({e.strerror or e})") from None
    start = 3 if data.startswith(b"\xef\xbb\xbf") else 0
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise DataError(path, "UTF-16 text (a UTF-16 byte-order mark at byte 0); expected UTF-8", row=1)
    try:
        text = data[start:].decode("utf-8")
    except UnicodeDecodeError as e:
        at = start + e.start
        raise DataError(path, f"not UTF-8 text: byte {at} is 0x{data[at]:02x} (a Latin-1 or UTF-16 file?)",
                        row=data.count(b"\n", 0, at) + 1) from None
    nul = data.find(b"\0")
    if nul >= 0:
        raise DataError(path, f"NUL byte at byte {nul} (a binary file?)", row=data.count(b"\n", 0, nul) + 1)
    return text
