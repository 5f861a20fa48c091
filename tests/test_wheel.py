"""The distribution: metadata in one place, and the built wheel on another Python.

The fast checks run by default: the version is written once (Cargo's workspace
version, which pyproject takes as ``dynamic``) and repeated only where a test
checks it (CITATION.cff, the extension's ``__version__``); the licence, citation
and changelog files exist; ``pipe-core`` packages on its own without a warning.

``-m wheel`` (deselected by default: a release build takes minutes; ``.ci/run``
runs it after the README's test command) builds the wheel and sdist with
``scripts/build-wheels`` and checks them: one abi3 wheel tagged manylinux2014,
the extension stripped and needing glibc ≤ 2.17, LICENSE in the wheel and the
sdist, PEP 639 metadata. Then it installs the wheel into a fresh venv of another
CPython (3.13, else 3.12 or 3.10; ``PIPEFLOW_WHEEL_PYTHON`` chooses one) and runs a
smoke test there from an empty folder: the CLI entry point, ``python -m pipeflow``,
the critical speed and a short controlled run, equal to this Python's numbers.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pipeflow as pf
import pytest

ROOT = Path(__file__).resolve().parent.parent

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _cargo_version() -> str:
    return tomllib.loads((ROOT / "Cargo.toml").read_text())["workspace"]["package"]["version"]


def test_version_written_once():
    version = _cargo_version()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    for crate in ("pipe-core", "pipe-py"):
        package = tomllib.loads((ROOT / "crates" / crate / "Cargo.toml").read_text())["package"]
        assert package["version"] == {"workspace": True}, crate
    assert pf.__version__ == version  # the built extension (env!("CARGO_PKG_VERSION"))
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(rf"^version: {re.escape(version)}$", cff, flags=re.M), "CITATION.cff version"


def test_licence_citation_changelog():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]  # PEP 639
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert project["name"] == "pipeflow-dynamics"  # "pipeflow" on the index is another project
    cff = (ROOT / "CITATION.cff").read_text()
    assert "cff-version: 1.2.0" in cff and "preferred-citation:" in cff and "Journal of Sound and Vibration" in cff
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog
    # every version heading's link reference is defined (Keep a Changelog's footer)
    for version in re.findall(r"^## \[([^\]]+)\]", changelog, flags=re.M):
        assert re.search(rf"^\[{re.escape(version)}\]: https://", changelog, flags=re.M), version
    assert re.search(r"^repository-code: \"https://", cff, flags=re.M), "CITATION.cff repository-code"
    assert re.search(r'^date-released: "\d{4}-\d\d-\d\d"$', cff, flags=re.M), "CITATION.cff date-released"
    assert project["urls"]["Documentation"].startswith("https://")


def test_pipe_core_packages_without_warnings():
    if shutil.which("cargo") is None:
        pytest.skip("cargo is not installed")
    proc = subprocess.run(["cargo", "package", "-p", "pipe-core", "--allow-dirty", "--no-verify", "--offline"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    if proc.returncode != 0 and "offline" in proc.stderr:
        proc = subprocess.run(["cargo", "package", "-p", "pipe-core", "--allow-dirty", "--no-verify"],
                              cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr.lower(), proc.stderr


# --- the built wheel (-m wheel) -----------------------------------------------------------------------------------


def _other_python() -> Path | None:
    """A CPython >= 3.10 other than this one: $PIPEFLOW_WHEEL_PYTHON, else pyenv's 3.13, 3.12, 3.10."""
    chosen = os.environ.get("PIPEFLOW_WHEEL_PYTHON")
    if chosen:
        return Path(chosen)
    root = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"
    mine = f"{sys.version_info.major}.{sys.version_info.minor}"
    for minor in ("3.13", "3.12", "3.10"):
        if minor == mine:
            continue
        found = shutil.which(f"python{minor}")
        for candidate in [*sorted(root.glob(f"{minor}.*/bin/python{minor}"), reverse=True), *([found] if found else [])]:
            ok = subprocess.run([str(candidate), "-c", "import venv"], capture_output=True, timeout=60, check=False)
            if ok.returncode == 0:  # not a pyenv shim of a version that is not selected
                return Path(candidate)
    return None


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([str(ROOT / "scripts" / "build-wheels"), str(out)], cwd=ROOT, check=True, timeout=3000)
    return out


def _elf_has_symtab(data: bytes) -> bool:
    """Whether an ELF64 little-endian file has a .symtab section (i.e. is not stripped)."""
    import struct

    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    types = [struct.unpack_from("<I", data, shoff + i * shentsize + 4)[0] for i in range(shnum)]
    return 2 in types  # SHT_SYMTAB


@pytest.mark.wheel
def test_wheel_and_sdist(dist):
    version = _cargo_version()
    (wheel,) = dist.glob("*.whl")
    assert wheel.name == f"pipeflow_dynamics-{version}-cp310-abi3-manylinux2014_x86_64.manylinux_2_17_x86_64.whl"
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        info = f"pipeflow_dynamics-{version}.dist-info"
        assert f"{info}/licenses/LICENSE" in names
        meta = z.read(f"{info}/METADATA").decode()
        so = z.read("pipeflow/_core.abi3.so")
    assert "pipeflow/__main__.py" in names and "pipeflow/py.typed" in names and "pipeflow/_core.pyi" in names
    assert "License-Expression: MIT" in meta and "License-File: LICENSE" in meta
    assert "Name: pipeflow-dynamics" in meta and "Requires-Python: >=3.10" in meta
    assert not _elf_has_symtab(so), "the extension is not stripped"
    glibc = {tuple(map(int, v.split(b"."))) for v in re.findall(rb"GLIBC_(\d+\.\d+(?:\.\d+)?)", so)}
    assert max(glibc) <= (2, 17), f"needs glibc {max(glibc)} > 2.17 (manylinux2014)"
    (sdist,) = dist.glob("*.tar.gz")
    with tarfile.open(sdist) as t:
        members = {m.split("/", 1)[1] for m in t.getnames() if "/" in m}
    for name in ("LICENSE", "CITATION.cff", "CHANGELOG.md", "README.md", "pyproject.toml", "Cargo.toml",
                 "crates/pipe-core/README.md", "python/pipeflow/__init__.py",
                 # the tests and the docs' sources, for downstream packagers
                 "tests/conftest.py", "tests/test_interop.py", "tests/reference/numpy_pipe.py", "docs/conf.py",
                 "docs/theory.md"):
        assert name in members, name


_SMOKE = """
import json, sys
import pipeflow as pf
pipe = pf.Pipe.lin_tsai_1997()
res = pf.simulate(pipe, 22.0, 0.1, control=pf.Control([0.5], 6.0))
print(json.dumps(dict(file=pf.__file__, version=pf.__version__, python=sys.version_info[:2],
                      critical=pf.flutter(pipe).flow_speed, tip=float(res.tip_displacement[-1]), cost=res.cost)))
"""


@pytest.mark.wheel
def test_wheel_on_another_python(dist, tmp_path):
    python = _other_python()
    if python is None:
        pytest.skip("no CPython >= 3.10 other than this one (set PIPEFLOW_WHEEL_PYTHON)")
    (wheel,) = dist.glob("*.whl")
    venv = tmp_path / "venv"
    subprocess.run([str(python), "-m", "venv", str(venv)], check=True, timeout=300)
    bin_ = venv / "bin"
    subprocess.run([str(bin_ / "python"), "-m", "pip", "install", "-q", str(wheel)], check=True, timeout=1800)
    work = tmp_path / "empty"  # not the checkout: the installed package, not python/pipeflow
    work.mkdir()
    run = lambda *argv: subprocess.run(argv, cwd=work, capture_output=True, text=True, timeout=600, check=True)  # noqa: E731
    version = _cargo_version()
    assert run(str(bin_ / "pipeflow"), "--version").stdout.strip() == f"pipeflow {version}"
    assert run(str(bin_ / "python"), "-m", "pipeflow", "--version").stdout.strip() == f"pipeflow {version}"
    assert "critical flow speed" in run(str(bin_ / "pipeflow"), "stability").stdout
    there = json.loads(run(str(bin_ / "python"), "-c", _SMOKE).stdout)
    assert Path(there["file"]).is_relative_to(venv) and there["version"] == version
    assert tuple(there["python"]) != sys.version_info[:2]
    pipe = pf.Pipe.lin_tsai_1997()
    here = pf.simulate(pipe, 22.0, 0.1, control=pf.Control([0.5], 6.0))
    assert there["critical"] == pytest.approx(pf.flutter(pipe).flow_speed, rel=1e-12)
    assert there["tip"] == pytest.approx(float(here.tip_displacement[-1]), rel=1e-9, abs=1e-15)
    assert there["cost"] == pytest.approx(here.cost, rel=1e-9)
