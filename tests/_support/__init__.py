"""What the tests share that is not a fixture: the repository's paths and helper modules.

``tests/`` is on ``sys.path`` (``pythonpath`` in pyproject.toml's pytest section), so a test
in any folder imports ``from _support import ROOT``; the shared fixtures are in
tests/conftest.py. The modules here:

- ``campaigns``: the small campaign scenario of the campaign tests and the comparisons of
  their tables (the same bytes, equal rows);
- ``blas_trap``: make every later call into BLAS or LAPACK kill the process;
- ``determinism_child``: the process of one variant of tests/acceptance/test_determinism.py.
"""

from __future__ import annotations

from pathlib import Path

#: This folder, tests/_support/.
SUPPORT = Path(__file__).resolve().parent
#: The repository's root, the one definition the tests use.
ROOT = SUPPORT.parents[1]
#: The shipped scenarios.
SCENARIOS = ROOT / "scenarios"
