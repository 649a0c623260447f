"""The exceptions seegrasp raises, one class per kind of C++ error (docs/python.md, "Errors").

Each carries the C++ message unchanged: it names the file, the field and the expected value.
"""


class Error(RuntimeError):
    """Anything seegrasp refuses at run time (C++ ``seegrasp::Error``); the base of the others."""


class FileError(Error, OSError):
    """A file cannot be opened, read, written or renamed (C++ ``seegrasp::FileError``)."""


class FormatError(Error, ValueError):
    """A file's contents are malformed: truncated, wrong shape, NaN... (``seegrasp::FormatError``)."""


class ConfigError(Error, ValueError):
    """A configuration field or argument is out of its allowed range (``seegrasp::ConfigError``)."""


# Shown as seegrasp.FileError, where they are imported from.
for _cls in (Error, FileError, FormatError, ConfigError):
    _cls.__module__ = "seegrasp"
del _cls
