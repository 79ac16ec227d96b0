"""The one exception of the bag package: its message is a single line for the user."""


class BagError(Exception):
    """A bag that cannot be written, repaired or read; the message says what and where."""
