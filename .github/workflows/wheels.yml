# Wheels for every platform, and the sdist, built with maturin's own action and tested.
#
# One abi3 wheel per platform (pyo3's abi3-py310: every CPython >= 3.10), release profile
# (thin LTO), the extension stripped (pyproject.toml [tool.maturin]):
#   Linux x86-64 and aarch64 (manylinux2014, in the manylinux containers the action picks),
#   macOS x86-64 and arm64 (both built on the arm64 runner, x86-64 cross-compiled),
#   Windows x86-64.
# Each wheel is then installed on its own platform, on the oldest and the newest CPython,
# and checked by scripts/smoke-test.py (run from outside the checkout). The sdist is built
# and installed from source on Linux (a Rust build), then smoke-tested too.
# Locally, scripts/build-wheels builds the Linux x86-64 wheel and the sdist (docs/architecture.md).
name: wheels

on:
  push:
    branches: [main]
    tags: ["v*"]
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

jobs:
  wheel:
    name: wheel ${{ matrix.platform.name }}
    runs-on: ${{ matrix.platform.build-on }}
    strategy:
      fail-fast: false
      matrix:
        platform:
          - { name: linux-x86_64, build-on: ubuntu-latest, target: x86_64-unknown-linux-gnu }
          - { name: linux-aarch64, build-on: ubuntu-24.04-arm, target: aarch64-unknown-linux-gnu }
          - { name: macos-x86_64, build-on: macos-14, target: x86_64-apple-darwin }
          - { name: macos-arm64, build-on: macos-14, target: aarch64-apple-darwin }
          - { name: windows-x86_64, build-on: windows-latest, target: x86_64-pc-windows-msvc }
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Build the abi3 wheel
        uses: PyO3/maturin-action@v1
        with:
          target: ${{ matrix.platform.target }}
          manylinux: "2014"  # ignored on macOS and Windows
          args: --release --out dist
      - uses: actions/upload-artifact@v4
        with:
          name: wheel-${{ matrix.platform.name }}
          path: dist/*.whl
          if-no-files-found: error

  test:
    name: test ${{ matrix.platform.name }}, Python ${{ matrix.python }}
    needs: wheel
    runs-on: ${{ matrix.platform.runner }}
    strategy:
      fail-fast: false
      matrix:
        python: ["3.10", "3.13"]
        platform:
          - { name: linux-x86_64, runner: ubuntu-latest }
          - { name: linux-aarch64, runner: ubuntu-24.04-arm }
          - { name: macos-x86_64, runner: macos-15-intel }
          - { name: macos-arm64, runner: macos-14 }
          - { name: windows-x86_64, runner: windows-latest }
    defaults:
      run:
        shell: bash
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python }}
      - uses: actions/download-artifact@v4
        with:
          name: wheel-${{ matrix.platform.name }}
          path: dist
      - name: Install the wheel (not the sources)
        run: python -m pip install dist/*.whl
      - name: Smoke test, from outside the checkout
        run: |
          mkdir -p "$RUNNER_TEMP/empty" && cd "$RUNNER_TEMP/empty"
          pipeflow --version
          python -m pipeflow --version
          python "$GITHUB_WORKSPACE/scripts/smoke-test.py"

  sdist:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Build the sdist
        uses: PyO3/maturin-action@v1
        with:
          command: sdist
          args: --out dist
      - name: Install from the sdist (a Rust build) and smoke-test it
        run: |
          python -m pip install dist/*.tar.gz
          mkdir -p "$RUNNER_TEMP/empty" && cd "$RUNNER_TEMP/empty"
          python "$GITHUB_WORKSPACE/scripts/smoke-test.py"
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist/*.tar.gz
          if-no-files-found: error
