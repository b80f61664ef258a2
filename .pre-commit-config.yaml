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
      # mypy checks the layers listed in [tool.mypy] of pyproject.toml (files =), whatever the
      # commit touched; numpy is needed for its types, numba and h5py are ignored there.
      - id: mypy
        name: mypy
        entry: mypy
        language: python
        additional_dependencies: ["mypy==2.4.1", "numpy>=1.26"]
        types: [python]
        pass_filenames: false
