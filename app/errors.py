"""The base of every error armcap reports to a user.

Each module raises its own subclass; the command line turns any of them into
one line on stderr and a non-zero exit.
"""


class ArmcapError(Exception):
    """An error caused by the input or the setup, worth one clear line."""
