"""``python -m granulargas`` is the same as the ``granulargas`` command."""

from granulargas.cli.main import main

main()
