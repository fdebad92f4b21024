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
    finished, s_model, s_moe = capsys.readouterr().out.split()
    assert finished in ("True", "False")
    assert 0.0 <= float(s_model) <= 1.0 + 1e-9 and 0.0 <= float(s_moe) <= 1.0 + 1e-9
