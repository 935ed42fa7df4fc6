# pre-commit install   (once, after pip install -e '.[dev]')
# The hooks run the tools of the test extra from your environment, so they
# check with the same versions CI uses.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: import-rules
        name: layers, cycles and private names (import-linter)
        entry: python tools/check_imports.py
        language: system
        pass_filenames: false
        types: [python]
