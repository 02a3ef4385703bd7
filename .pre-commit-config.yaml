# The checks scripts/test.sh runs before the tests, on the files of each commit:
#   .venv/bin/pip install pre-commit && .venv/bin/pre-commit install
# Local hooks with the project's own tools (bootstrap's .venv, Debian's clang-format), so nothing is
# downloaded and the versions are the ones pyproject's `test` extra pins.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude
        language: system
        types_or: [python, pyi]
      - id: clang-format
        name: clang-format
        entry: clang-format -i
        language: system
        types_or: [c++, c]
        files: ^(cpp|tests/cpp|bench|python/src)/
      - id: mypy
        name: mypy
        # the whole package (pyproject's files), as one change can break a caller elsewhere
        entry: .venv/bin/mypy
        language: system
        types_or: [python, pyi]
        files: ^python/devcomp/
        pass_filenames: false
        require_serial: true
