"""The error hierarchy. Every message names the field, the constraint and the value."""


class LoscaError(Exception):
    """Base class of every error losca raises on purpose."""


class ScenarioError(LoscaError, ValueError):
    """A scenario (file, id or override) is invalid."""


class ParameterError(LoscaError, ValueError):
    """A numeric parameter of an API call is outside its domain."""
