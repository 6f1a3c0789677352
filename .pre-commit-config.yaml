# Contributor checks before each commit, the same as .ci/run's:
#   pip install -e ".[dev]" && pre-commit install
# Local hooks run the ruff of the environment (pinned in pyproject's test
# extra), so no hook is downloaded and there is one version to keep.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types_or: [python, pyi]
