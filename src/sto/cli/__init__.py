"""The command line: ``sto solve|seed|case|sweep`` (main) and the pipeline commands."""

from sto.cli.app import main

__all__ = ["main"]
