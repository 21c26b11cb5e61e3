# Lint on every commit: `pre-commit install` once (pip install -e '.[dev]'); `pre-commit run --all-files`
# checks the whole tree, as `ruff check .` does.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v5.0.0
    hooks:
      - id: check-toml
      - id: check-yaml
