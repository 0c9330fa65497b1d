"""The exception raised for bad user input (files, values, options)."""


class InputError(ValueError):
    """Bad user input: the message names the file, key, column or value at fault.

    The command-line interface turns it into a message on stderr and exit code 2.
    """
