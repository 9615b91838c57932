"""The package version (pyproject.toml has the same), kept in core so that any layer may record it."""

VERSION = "0.1.0"
