"""The README's Python quick start runs as written (tokenizers-style documentation test)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_quick_start_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "README has no python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
    out = capsys.readouterr().out
    assert "Flutter(flow_speed=21.6" in out  # 21.63 m/s with the exact I (README text)
    assert (tmp_path / "run.npz").exists()
