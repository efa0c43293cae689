# The lint CI runs (`make lint`), before every commit: `pre-commit install` once in a
# checkout with `make setup` done. The hooks use the project's own .venv, so the versions
# are those of constraints.txt.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check
        language: system
        types: [python]
      - id: pyright
        name: pyright (standard)
        entry: .venv/bin/pyright
        language: system
        types: [python]
        pass_filenames: false
