"""The built-in laws, one module each; every module defines ``LAW`` (a :class:`losca.flight.laws.Law`).

A user's law is written the same way in the user's own module: see docs/laws.md.
"""
