"""Run-time configuration: the one place that reads the quick-mode flag.

``HCS_QUICK=1`` (set by the test harness) shrinks experiment sizes so that every
chapter executes in seconds; ``0`` or no value means full size.  The flag reads 1/0, true/false,
yes/no or on/off (any case); anything else is refused at import, with a message, rather than
silently building at full size.
"""
from __future__ import annotations

import os
from pathlib import Path

_TRUE, _FALSE = frozenset({"1", "true", "yes", "on"}), frozenset({"0", "false", "no", "off", ""})


def env_flag(name: str, default: bool = False) -> bool:
    """The yes/no environment variable ``name`` (1/0, true/false, yes/no, on/off; unset or empty: ``default``).

    Raises ValueError, naming the variable and the values it takes, for anything else."""
    raw = os.environ.get(name)
    if raw is None or not raw.strip():
        return default
    v = raw.strip().lower()
    if v in _TRUE:
        return True
    if v in _FALSE:
        return False
    raise ValueError(f"{name} must be 1 or 0 (or true/false, yes/no, on/off), got {raw!r}")


#: True when the environment asks for quick mode (tests, CI).
QUICK: bool = env_flag("HCS_QUICK")


def quick_or_full(quick, full):
    """Return ``quick`` in quick mode and ``full`` otherwise."""
    return quick if QUICK else full


#: Where expensive results are cached (see :mod:`hcs_lib._cache`).
CACHE_DIR: Path = Path(
    os.environ.get("HCS_CACHE_DIR", Path(__file__).resolve().parent.parent / ".hcs_cache")
)
