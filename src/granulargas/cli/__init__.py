"""Command-line interface (``granulargas ...``)."""
