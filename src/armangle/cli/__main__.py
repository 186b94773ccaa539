"""``python -m armangle.cli``: the ``armangle`` command."""

from armangle.cli.commands import main

if __name__ == "__main__":
    raise SystemExit(main())
