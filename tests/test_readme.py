"""The README's quickstart runs as printed (in quick mode, as every test)."""
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")


def test_readme_quickstart_runs(capsys):
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    block = re.search(r"## Quickstart\s+```python\n(.*?)```", text, re.S)
    assert block, "the README has no Quickstart python block"
    code = block.group(1)
    assert len(code.strip().splitlines()) <= 10
    exec(compile(code, "README quickstart", "exec"), {})
    out = capsys.readouterr().out.strip()
    m = re.fullmatch(r"Larry's Ck model (kept road #5|lost road #5 after \d+ s); sigma to Larry (\d\.\d\d), "
                     r"Moe's sigma to Larry (\d\.\d\d)", out)
    assert m, out                                   # what happened, in words, and the two sigma
    assert all(0.0 <= float(g) <= 1.0 for g in m.groups()[1:])
