"""Runs X^(i,j): the "human" driving data of Appendix A, its file format and statistics.

A :class:`Run` holds one drive sampled at 50 Hz with the columns of
:data:`COLUMNS` (SI units, radians) and metadata (units, sample rate,
provenance).  :func:`hcs_lib.experiments.load_run` generates the virtual
subjects' runs deterministically and caches them; :meth:`Run.save` / :meth:`Run.load` read and
write the documented ``.npz`` format so that a reader's own recorded runs load
the same way.

File format (``.npz``, no pickles): one float64 array per column of
:data:`COLUMNS` (and, optionally, of :data:`OPTIONAL`: ``s``), all of one length, and
``meta``: a JSON string with
``format`` (``"hcs-run"``), ``version`` (1), ``sample_rate_hz`` (50),
``units`` (the unit of every column present: :data:`UNITS`, :data:`OPTIONAL`) and
``provenance`` (free-form dict; ``finished`` says whether the drive reached its road's end).
"""
from __future__ import annotations

import errno
import json
import math
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..base import real_array
from .roads import OFFROAD_DXI
from .sim import DT

__all__ = ["Run", "COLUMNS", "UNITS", "OPTIONAL", "read_npz", "run_statistics", "STAT_NAMES", "MPS_TO_MPH",
           "MPH_TO_MPS"]

COLUMNS = ("t", "v_xi", "v_eta", "omega", "delta", "phi", "d_xi", "x", "y", "theta")
UNITS = {"t": "s", "v_xi": "m/s", "v_eta": "m/s", "omega": "rad/s", "delta": "rad", "phi": "N",
         "d_xi": "m", "x": "m", "y": "m", "theta": "rad"}
#: Columns a run may carry besides :data:`COLUMNS`: ``s``, the arc length along the road (m)
#: that the simulator tracked while driving.
OPTIONAL = {"s": "m"}
FORMAT, VERSION, RATE = "hcs-run", 1, 50.0
MILE = 1609.344                  #: metres in a mile
MPS_TO_MPH = 3600.0 / MILE       #: m/s -> mi/h
MPH_TO_MPS = MILE / 3600.0       #: mi/h -> m/s


@dataclass
class Run:
    """One drive X^(i,j), 50 Hz.  Columns are attributes or items: ``run.v_eta``, ``run["phi"]``.

    Every drive of the library is a ``Run``: the virtual subjects' (:func:`~hcs_lib.plant.subjects.drive_subject`),
    any controller's in closed loop (:func:`~hcs_lib.plant.control.drive`), and a file's
    (:meth:`load`).  ``meta["provenance"]`` says where it came from; ``finished`` whether
    it reached the end of its road (when known).
    """

    columns: dict
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        missing = [c for c in COLUMNS if c not in self.columns]
        if missing:
            raise ValueError(f"run is missing column(s) {missing}; a run needs {list(COLUMNS)}")
        unknown = sorted(set(self.columns) - set(COLUMNS) - set(OPTIONAL))
        if unknown:
            raise ValueError(f"run has unknown column(s) {unknown}; columns are {list(COLUMNS)} and "
                             f"optionally {list(OPTIONAL)}")
        if not isinstance(self.meta, dict) or not isinstance(self.meta.get("provenance", {}), dict):
            raise TypeError(f"meta must be a dict (its 'provenance' a dict), got {type(self.meta).__name__}: "
                            f"{self.meta!r:.80}")
        cols = {c: real_array(f"column {c!r}", self.columns[c]) for c in (*COLUMNS, *OPTIONAL)
                if c in self.columns}
        n = cols["t"].size
        for c, a in cols.items():
            if a.ndim != 1 or a.size != n:
                raise ValueError(f"column {c!r} has shape {a.shape}; every column must be 1-D of length {n}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"column {c!r} contains NaN or infinite values")
        if n < 2:
            raise ValueError("a run needs at least two samples")
        steps = np.diff(cols["t"])
        if not np.allclose(steps, DT, rtol=0, atol=1e-6):
            bad = float(steps[np.argmax(np.abs(steps - DT))])
            raise ValueError(f"time base is not 50 Hz: found a step of {bad:.6g} s where 0.02 s is required")
        self.columns = cols
        self.meta = {"format": FORMAT, "version": VERSION, "sample_rate_hz": RATE,
                     "units": {c: UNITS.get(c) or OPTIONAL[c] for c in cols},
                     "provenance": dict(self.meta.get("provenance", {}))}

    def __getattr__(self, name):
        cols = self.__dict__.get("columns", {})
        if name in cols:
            return cols[name]
        raise AttributeError(name)

    def __getitem__(self, name):
        try:
            return self.columns[name]
        except KeyError:
            raise KeyError(f"run has no column {name!r}; it has {list(self.columns)}") from None

    def __len__(self):
        return self.columns["t"].size

    @property
    def finished(self) -> bool | None:
        """Whether the drive reached the end of its road (None when the provenance does not say)."""
        return self.meta["provenance"].get("finished")

    @property
    def speed(self) -> np.ndarray:
        """Speed |v| (m/s)."""
        return np.hypot(self.v_xi, self.v_eta)

    @property
    def offroad(self) -> np.ndarray:
        """Boolean mask of samples with |d_xi| > 5 m."""
        return np.abs(self.d_xi) > OFFROAD_DXI

    def save(self, path) -> Path:
        """Write the run to ``path`` (``.npz``) in the documented format."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"runs are saved as .npz files, got {path.name!r}")
        if not path.parent.is_dir():
            raise FileNotFoundError(errno.ENOENT, "no such folder to save the run in (create it first)",
                                    str(path.parent))
        np.savez(path, meta=np.array(json.dumps(self.meta)), **self.columns)
        return path

    @classmethod
    def load(cls, path) -> Run:
        """Read a run written by :meth:`save` (or by a reader's own recorder) and check it.

        Any damage to the file (a broken zip, an array that declares more data than the file
        holds, metadata that is not the documented JSON object) raises a ValueError that says
        what is wrong; nothing in the file is unpickled or executed.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(errno.ENOENT, "no such run file" if not path.exists() else
                                    "not a file (a run is one .npz file)", str(path))
        try:
            arrays = read_npz(path)
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path.name}: not a readable run file ({exc})") from None
        if "meta" not in arrays:
            raise ValueError(f"{path.name}: no 'meta' entry; see hcs_lib.plant.runs for the file format")
        try:
            meta = json.loads(str(arrays["meta"]))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path.name}: 'meta' is not JSON ({exc})") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{path.name}: 'meta' must be a JSON object, got {type(meta).__name__}")
        missing = [c for c in COLUMNS if c not in arrays]
        if missing:
            raise ValueError(f"{path.name}: missing column(s) {missing}")
        cols = {c: arrays[c] for c in (*COLUMNS, *OPTIONAL) if c in arrays}
        bad = [c for c, a in cols.items() if a.dtype.kind not in "fiu"]
        if bad:
            raise ValueError(f"{path.name}: column(s) {bad} are not numeric arrays")
        if meta.get("version") != VERSION:
            raise ValueError(f"{path.name}: format version {meta.get('version')!r} is not supported; "
                             f"this library reads version {VERSION}")
        if not isinstance(meta.get("units", {}), dict) or not isinstance(meta.get("provenance", {}), dict):
            raise ValueError(f"{path.name}: 'units' and 'provenance' must be JSON objects")
        if meta.get("format") != FORMAT:
            raise ValueError(f"{path.name}: format is {meta.get('format')!r}, expected {FORMAT!r}")
        units = meta.get("units", {})
        want = {c: UNITS.get(c) or OPTIONAL[c] for c in cols}
        wrong = {c: units.get(c) for c in cols if units.get(c) != want[c]}
        if wrong:
            raise ValueError(f"{path.name}: wrong units metadata {wrong}; expected "
                             f"{ {c: want[c] for c in wrong} }")
        if not isinstance(meta.get("sample_rate_hz"), (int, float)) or float(meta["sample_rate_hz"]) != RATE:
            raise ValueError(f"{path.name}: sample_rate_hz is {meta.get('sample_rate_hz')!r}; runs must be 50 Hz")
        return cls(cols, meta)


def read_npz(path, max_bytes: int = 2**31) -> dict:
    """Every array of an ``.npz`` file, without pickles, after checking each member's header.

    An array must declare exactly the bytes its member holds (so a small file cannot make
    the reader allocate gigabytes), and no more than ``max_bytes`` in all.  Raises
    ValueError (or OSError) for any damage.
    """
    path = Path(path)
    total = 0
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    raise ValueError(f"member {info.filename!r} is not an .npy array")
                with zf.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                            else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read(f)
                    header = f.tell()
                if dtype.hasobject:
                    raise ValueError(f"member {info.filename!r} holds Python objects")
                nbytes = math.prod(int(n) for n in shape) * dtype.itemsize     # Python ints: no overflow
                if nbytes != info.file_size - header:
                    raise ValueError(f"member {info.filename!r} declares shape {shape} ({nbytes} bytes) but holds "
                                     f"{info.file_size - header} bytes")
                total += nbytes
                if total > max_bytes:
                    raise ValueError(f"the arrays exceed {max_bytes} bytes")
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, RuntimeError, NotImplementedError, EOFError, KeyError, zlib.error) as exc:
        raise ValueError(f"damaged archive ({type(exc).__name__}: {exc})") from None


STAT_NAMES = ("v mean (mi/h)", "v std (mi/h)", "omega std (rad/s)", "delta std (rad)",
              "phi mean (kN)", "phi std (kN)", "off road (%)")


def run_statistics(run) -> np.ndarray:
    """The Table A-1 statistics of a :class:`Run`, in STAT_NAMES order."""
    v = np.hypot(run["v_xi"], run["v_eta"]) * MPS_TO_MPH
    phi = run["phi"] / 1e3
    return np.array([v.mean(), v.std(), run["omega"].std(), run["delta"].std(), phi.mean(), phi.std(),
                     100.0 * np.mean(np.abs(run["d_xi"]) > OFFROAD_DXI)])
