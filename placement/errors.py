"""Exception and warning classes shared by the whole package.

A :class:`PlacementError` is a *user* error: bad study file, bad dataset, bad
argument.  The CLI turns it into one line on stderr and exit status 2.  Internal
limits of a method (MDRM undefined, a feature that cannot be found) are not
errors: they give NaN plus one of the warning classes below, and the reports
count them.
"""

from __future__ import annotations

__all__ = [
    "PlacementError",
    "ConfigError",
    "DataError",
    "MachineFault",
    "StorageFault",
    "PlacementWarning",
    "SensitivityWarning",
    "FeatureWarning",
    "MeasurementWarning",
]


class PlacementError(Exception):
    """Base class of every user-facing error raised by ``placement``."""


class ConfigError(PlacementError, ValueError):
    """A study file or a call argument is invalid; the message names the key and the fix."""


class DataError(PlacementError, ValueError):
    """Input data (conditions, a dataset file, an import) is invalid; the message names where."""


class MachineFault(OSError):
    """The machine failed a running study (workers killed faster than they could be replaced).

    Not the user's input: the CLI prints the one-line message and exits with
    status 1; every finished trial is stored and a rerun continues.
    """

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.strerror = message


class StorageFault(MachineFault):
    """The study storage failed under a running study (disk full, permission, database gone).

    The trial being written is not finished and a rerun of the same command runs
    it again.
    """

    def __init__(self, message: str) -> None:
        super().__init__(message)
        #: Whether the cause was recognised (disk full, permission, database gone).
        self.known = True


class PlacementWarning(UserWarning):
    """Base class of the warnings ``placement`` counts in its reports."""


class SensitivityWarning(PlacementWarning):
    """A sensitivity index is undefined or fragile for this output and was set to NaN."""


class FeatureWarning(PlacementWarning):
    """A characteristic value could not be found on a curve and was set to NaN."""


class MeasurementWarning(PlacementWarning):
    """A simulated sensor clipped at its range or was sampled below its bandwidth."""
