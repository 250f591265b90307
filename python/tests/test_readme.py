"""The README's Python quick start runs as written."""

import pathlib
import re

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_the_readme_quick_start_runs(tmp_path, monkeypatch):
    text = (REPO / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "no python block in the README's Python section"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "run.parquet").exists()
