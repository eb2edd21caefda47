# The checks of .ci/run, before each commit: `pip install -e '.[dev]' && pre-commit install`.
# Local hooks run the pinned tools of the `dev` extra, so nothing is fetched from elsewhere.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (lint)
        entry: ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff (format)
        entry: ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (strict on core/ and models/)
        entry: mypy sphere_opt
        language: system
        pass_filenames: false
        types: [python]
      - id: import-linter
        name: import-linter (the layer contract)
        entry: lint-imports
        language: system
        pass_filenames: false
        types: [python]
