# pre-commit install   (then every commit runs these on the files it changes)
# Versions pinned to those of the `test` extra in pyproject.toml: ruff==0.17.7, mypy==2.4.1.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff-check
      - id: ruff-format
  - repo: local
    hooks:
      # mypy of the project's own venv (the README's test command creates .venv): it checks the
      # layers listed in [tool.mypy] of pyproject.toml (files =), whatever the commit touched,
      # against the installed dependencies and their types.
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
