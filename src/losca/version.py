"""The package version: bumped whenever a result changes, and part of every campaign's fingerprint."""

__version__ = "0.5.3"
