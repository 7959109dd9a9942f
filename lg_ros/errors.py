"""Exceptions shared across lg_ros. Each says what was wrong in one line."""


class LgError(Exception):
    """Base of every error that lg_ros reports to a user as a one-line message."""


class ConfigError(LgError, ValueError):
    """A configuration file or value is missing, mistyped, unknown or non-physical."""


class DesignError(LgError, ValueError):
    """A design vector is malformed, non-finite or outside its bounds."""
