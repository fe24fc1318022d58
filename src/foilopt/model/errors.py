"""The model's one error type, in a module of its own: the CLI catches it without importing CasADi."""


class ModelError(ValueError):
    """A problem whose parameters the model cannot serve (one-line message)."""
