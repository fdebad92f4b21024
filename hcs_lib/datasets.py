"""Real data shipped with the book: the UCI Japanese Vowels speakers (in place of the Navlab runs).

See ``data/japanese_vowels/README.md`` for source, attribution and licence (CC BY 4.0).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["load_japanese_vowels", "read_ts", "DATA_DIR"]

DATA_DIR = Path(__file__).resolve().parent.parent / "data"


def read_ts(path) -> tuple[list, np.ndarray]:
    """Read a multivariate ``.ts`` file (time-series-classification archive format).

    Returns a list of (T_i, D) float arrays and an integer label array.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path} not found; the book ships it under data/")
    series, labels = [], []
    dims = None
    in_data = False
    for n, line in enumerate(path.read_text().splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if not in_data:
            if line.lower().startswith("@dimensions"):
                dims = int(line.split()[1])
            if line.lower() == "@data":
                in_data = True
            continue
        *chans, label = line.split(":")
        arr = [np.array([float(v) for v in c.split(",")]) for c in chans]
        if dims is not None and len(arr) != dims:
            raise ValueError(f"{path.name}:{n}: {len(arr)} dimensions, header says {dims}")
        if len({a.size for a in arr}) != 1:
            raise ValueError(f"{path.name}:{n}: dimensions of unequal length")
        series.append(np.stack(arr, axis=1))
        labels.append(int(label))
    if not series:
        raise ValueError(f"{path.name}: no @data section or no series")
    return series, np.array(labels)


def load_japanese_vowels():
    """The Japanese Vowels data: ``(X_train, y_train, X_test, y_test)``.

    ``X_*`` are lists of (T, 12) arrays (T = 7..29 frames); ``y_*`` speaker labels 1..9.
    """
    d = DATA_DIR / "japanese_vowels"
    Xtr, ytr = read_ts(d / "JapaneseVowels_TRAIN.ts")
    Xte, yte = read_ts(d / "JapaneseVowels_TEST.ts")
    return Xtr, ytr, Xte, yte
