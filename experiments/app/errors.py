"""The app's one error type: a user's configuration error, one line naming the key."""

from __future__ import annotations


class ConfigError(ValueError):
    """A user's configuration error; its message is one line that names the key."""
