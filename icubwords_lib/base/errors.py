"""The one exception type for bad input given by a user.

Every check of user-supplied values (object names, offsets, file contents,
command-line options) raises :class:`InputError` with a one-line message that
names the bad value and says what is allowed. The command line turns it into
that line on stderr and exit status 2, without a traceback.
"""


class InputError(ValueError):
    """A value given by the user is not allowed; the message says why in one line."""
