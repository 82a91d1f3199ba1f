"""Exceptions shared by the library layers.

Numerical functions raise plain :class:`ValueError` with a message that says
what to fix.  :class:`InputError` marks problems with user-supplied files and
folders (a capture folder, an image); it is a ``ValueError`` so callers that
only care about "bad input" catch one type.
"""


class InputError(ValueError):
    """User input (a file, a folder, an option) that cannot be used as given."""
