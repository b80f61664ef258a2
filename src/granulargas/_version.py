"""The package's version, in one place: pyproject.toml reads it (setuptools' dynamic version),
``granulargas.__version__`` re-exports it, and result files record it. A module of its own so
that every layer can import it without importing the package's top level."""

__version__ = "0.1.0"
