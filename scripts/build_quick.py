"""The strict quick build of ``make test``, from the chapters nbval has just executed.

``make test`` runs nbval over every chapter in quick mode with ``HCS_EXECUTED_DIR`` set, and each
chapter whose every cell passed is written there as an executed notebook (``conftest.py``).  This
copies the book's sources to ``OUT/src``, puts each executed notebook in place of its chapter's
MyST file, and builds the HTML strictly (``-W -n``) with execution switched off: every chapter is
executed once, not twice, and the page a reader sees is made from exactly the outputs nbval
checked.  A chapter with no executed notebook (its nbval run failed, or was not run) stops the
build with its name.  The log gets one line per chapter in the form ``make timings KIND=quick``
reads ("Executed notebook in N seconds", the chapter's cell time under nbval).

Usage: ``python scripts/build_quick.py EXECUTED_DIR OUT [--banner TEXT] [--log FILE]``; the HTML lands in
``OUT/_build/html`` and the log in ``FILE`` (default ``OUT/book.log``).
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: What the book's pages need besides the chapters (copied as they are).
SOURCES = ("book", "_static", "_ext", "_toc.yml")


def quick_config(banner: str | None) -> str:
    """_config.yml with execution off, the banner on every page and the local extension found."""
    text = (ROOT / "_config.yml").read_text()
    if "\n  execute_notebooks: force\n" not in text or "\nhtml:\n" not in text:
        raise SystemExit("_config.yml needs its execute: section (execute_notebooks: force) and html: section")
    text = text.replace("\n  execute_notebooks: force\n", '\n  execute_notebooks: "off"\n', 1)
    if banner:
        text = text.replace("\nhtml:\n", f'\nhtml:\n  announcement: "{banner}"\n', 1)
    return text


def prepare(executed: Path, src: Path, banner: str | None) -> list:
    """Fill ``src`` with the book's sources and the executed chapters; the chapters' (name, seconds)."""
    chapters = sorted(p.stem for p in (ROOT / "chapters").glob("*.md"))
    missing = [c for c in chapters if not (executed / f"{c}.ipynb").is_file()]
    if missing:
        raise SystemExit(f"no executed notebook for {', '.join(missing)} in {executed}: nbval did not pass "
                         "for it (see the test report above), so it is not built")
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    for name in SOURCES:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(p, src / name)
    (src / "chapters").mkdir()
    times = []
    for c in chapters:
        shutil.copy2(executed / f"{c}.ipynb", src / "chapters" / f"{c}.ipynb")
        meta = executed / f"{c}.json"
        times.append((c, json.loads(meta.read_text())["seconds"] if meta.is_file() else float("nan")))
    (src / "_config.yml").write_text(quick_config(banner))
    return times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("executed", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--banner", default=None)
    ap.add_argument("--log", type=Path, default=None, help="the build's log (default OUT/book.log)")
    args = ap.parse_args(argv)
    src = args.out / "src"
    times = prepare(args.executed.resolve(), src.resolve(), args.banner)
    jb = Path(sys.executable).with_name("jupyter-book")
    cmd = [str(jb), "build", str(src.resolve()), "-W", "-n", "--keep-going", "--all",
           "--path-output", str(args.out.resolve())]
    log = args.log or args.out / "book.log"
    with log.open("w") as fh:
        for c, s in times:          # the per-page lines make timings reads (here: nbval's cell time)
            fh.write(f"{ROOT / 'chapters' / c}.md: Executed notebook in {s:.2f} seconds [nbval]\n")
        fh.flush()
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for line in proc.stdout:
            sys.stdout.write(line)
            fh.write(line)
        rc = proc.wait()
    return rc


if __name__ == "__main__":
    sys.exit(main())
