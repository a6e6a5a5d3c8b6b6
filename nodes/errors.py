"""The exceptions for problems a user can fix (a bad file, field or value; something that is not a bag).

They live in their own module so that ``python -m nodes.cli`` (which loads the CLI module a second time,
as ``__main__``) still catches the classes every module raises.
"""


class UserError(Exception):
    """Printed as one line naming the file, field and value; exit status 2. Never a traceback."""


class BagError(UserError):
    """The path is not a readable navloop bag (the message names the path and the problem)."""


class ConfigError(UserError):
    """A configuration problem (a file, a field, a node parameter): ``<file>: <field>: <value>: <problem>``."""
