"""The package version, for the code (``adcs_mj.__version__``, ``--version``, records);
``pyproject.toml`` and ``CITATION.cff`` state the same, and ``tests/test_package.py``
checks that all three agree."""

__version__ = "0.1.0"
