"""The shipped Japanese Vowels data and its loader."""
import numpy as np
import pytest

from hcs_lib.datasets import load_japanese_vowels, read_ts


def test_japanese_vowels_shape_and_labels():
    Xtr, ytr, Xte, yte = load_japanese_vowels()
    assert len(Xtr) == 270 and len(Xte) == 370
    assert all(x.shape[1] == 12 for x in Xtr + Xte)
    lengths = np.array([x.shape[0] for x in Xtr + Xte])
    assert lengths.min() == 7 and lengths.max() == 29
    np.testing.assert_array_equal(np.bincount(ytr)[1:], np.full(9, 30))
    counts = np.bincount(yte)[1:]
    assert counts.sum() == 370 and counts.min() == 24 and counts.max() == 88
    assert all(np.all(np.isfinite(x)) for x in Xtr + Xte)


def test_read_ts_rejects_bad_files(tmp_path):
    p = tmp_path / "bad.ts"
    p.write_text("@dimensions 2\n@data\n1,2,3:4,5:1\n")
    with pytest.raises(ValueError, match="unequal length"):
        read_ts(p)
    p.write_text("@dimensions 3\n@data\n1,2:4,5:1\n")
    with pytest.raises(ValueError, match="dimensions"):
        read_ts(p)
    with pytest.raises(FileNotFoundError):
        read_ts(tmp_path / "missing.ts")
