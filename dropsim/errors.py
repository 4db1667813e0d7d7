"""The error a checked value raises, shared by every layer.

A model or scenario class that refuses a value raises :class:`ParameterError` with the
name of the field it checked and the reason. The scenario reader places it at the field's
YAML key from :attr:`ParameterError.field`; nothing parses the message text. The message
keeps the ``"field: reason"`` form, so a library user who never sees the reader reads the
same words.
"""

from __future__ import annotations

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A value refused by the class that checks it.

    Parameters
    ----------
    field
        The checked attribute's Python name, for example ``"mass_kg"``.
    reason
        What was expected, in words, for example ``"expected > 0, got -1"``.
    """

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}")
        self.field = field
        self.reason = reason

    def __reduce__(self) -> tuple[type[ParameterError], tuple[str, str]]:
        # Rebuilt from its two fields, so that one raised in a worker process arrives whole.
        return (type(self), (self.field, self.reason))
