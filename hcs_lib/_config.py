"""Run-time configuration: the one place that reads the quick-mode flag.

``HCS_QUICK=1`` (set by the test harness) shrinks experiment sizes so that every
chapter executes in seconds; any other value, or no value, means full size.
"""
from __future__ import annotations

import os
from pathlib import Path

#: True when the environment asks for quick mode (tests, CI).
QUICK: bool = os.environ.get("HCS_QUICK", "0").strip().lower() in {"1", "true", "yes", "on"}


def quick_or_full(quick, full):
    """Return ``quick`` in quick mode and ``full`` otherwise."""
    return quick if QUICK else full


#: Where expensive results are cached (see :mod:`hcs_lib._cache`).
CACHE_DIR: Path = Path(
    os.environ.get("HCS_CACHE_DIR", Path(__file__).resolve().parent.parent / ".hcs_cache")
)
