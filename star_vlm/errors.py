"""The one error type the command line turns into a clear message and exit code 2."""


class StarVLMError(Exception):
    """Bad input (file, field, value): the message names the file and the field."""
