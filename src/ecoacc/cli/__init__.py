"""Command-line interface: the CLI parses and delegates, the library does the work.

:func:`main` is the entry point (:mod:`ecoacc.cli.app`); :mod:`ecoacc.cli.options` holds what
every command shares (numeric options with bounds, the scenario argument, one-line errors).
Importing it imports no heavy module (NumPy, the scenario schema): the handlers import what
they use.
"""

from ecoacc.cli.app import main
from ecoacc.cli.options import add_number_option, parse_number

__all__ = ["add_number_option", "main", "parse_number"]
