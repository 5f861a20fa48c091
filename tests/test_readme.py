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


def test_bring_your_own_controller_example_runs_in_ten_lines(capsys):
    section = README.read_text().split("## Bring your own controller", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, flags=re.S).group(1)
    assert len(code.strip().splitlines()) <= 10
    exec(compile(code, str(README), "exec"), {})
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and all(line.startswith("cost") for line in lines)
    tips = [float(line.split("tip")[1].split()[0]) for line in lines]
    assert tips[0] < 1e-5 and tips[1] < 1e-5  # the paper's law and the LQR settle the 22 m/s pipe
