"""The ``armangle`` command (:mod:`armangle.cli.commands`; ``armangle view`` and ``armangle animate``
in :mod:`armangle.cli.view`)."""

from armangle.cli.commands import main

__all__ = ["main"]
