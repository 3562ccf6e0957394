# pre-commit install: ruff checks the staged Python files before each commit, with the
# configuration in pyproject.toml ([tool.ruff]); the same check as make lint.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7  # the ruff of the dev extra in .venv (ruff --version); bump them together
    hooks:
      - id: ruff  # ruff check (the hook is also called ruff-check in recent revisions)
