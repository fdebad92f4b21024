"""A non-editable install ships every module of every subpackage."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_contains_every_module(tmp_path):
    src = tmp_path / "src"        # build from a copy: setuptools writes build/ beside pyproject.toml
    shutil.copytree(ROOT / "hcs_lib", src / "hcs_lib", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", src)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp_path), str(src)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("hcs_lib-*.whl")
    shipped = set(zipfile.ZipFile(wheel).namelist())
    sources = {p.relative_to(ROOT).as_posix() for p in (ROOT / "hcs_lib").rglob("*.py")}
    assert {"hcs_lib/plant/roads.py", "hcs_lib/experiments/ch04.py"} <= sources
    assert sources <= shipped, sorted(sources - shipped)
