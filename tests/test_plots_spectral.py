"""Tests for the pure-Python helpers: ``plots``, ``spectral``, ``_io``, ``_progress``.

None of these tests needs the compiled extension. Result objects are
``types.SimpleNamespace`` stand-ins with the documented attributes.

Analytic anchors (SI units):

* Welch PSD of ``A sin(2 pi f0 t)``, sampled at fs = 1 kHz for 10 s, with
  A = 0.02 m and f0 = 10.1 Hz:
  - the peak lies within one resolution bin, fs / nperseg = 1000/2048 Hz,
    of f0;
  - the area under the one-sided density is the mean square A**2 / 2
    (Parseval), to within 2 %.
* N(0, sigma**2) samples, n = 100 001: the sample mean has standard error
  sigma / sqrt(n), and the sample standard deviation has standard error
  sigma / sqrt(2 (n - 1)). Both are checked to 5 standard errors.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import math
import os
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes
from pipeflow import _io, _progress, plots, spectral


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# ---------------------------------------------------------------------------
# _io
# ---------------------------------------------------------------------------


def test_atomic_write_bytes_and_text_leave_only_the_target(tmp_path):
    target = tmp_path / "out.bin"
    _io.atomic_write_bytes(target, b"\x00\x01payload")
    assert target.read_bytes() == b"\x00\x01payload"
    _io.atomic_write_text(target, "line 1\nline 2 µ\n")
    assert target.read_bytes() == "line 1\nline 2 µ\n".encode()
    assert os.listdir(tmp_path) == ["out.bin"]


def test_atomic_path_yields_hidden_sibling_and_replaces_on_success(tmp_path):
    target = tmp_path / "result.txt"
    target.write_text("old")
    with _io.atomic_path(target) as tmp:
        assert tmp.parent == target.parent
        assert tmp.name.startswith(".result.tmp-") and tmp.suffix == ".txt"
        assert not tmp.exists()
        tmp.write_text("new")
        assert target.read_text() == "old"
    assert target.read_text() == "new"
    assert os.listdir(tmp_path) == ["result.txt"]


def test_atomic_path_removes_temporary_and_keeps_old_content_on_error(tmp_path):
    target = tmp_path / "result.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="interrupted"):
        with _io.atomic_path(target) as tmp:
            tmp.write_text("half-writ")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["result.txt"]


def test_atomic_path_leaves_no_file_when_body_raises_and_no_target_existed(tmp_path):
    target = tmp_path / "fresh.txt"
    with pytest.raises(KeyboardInterrupt):
        with _io.atomic_path(target) as tmp:
            tmp.write_bytes(b"partial")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_atomic_path_raises_if_body_wrote_nothing(tmp_path):
    target = tmp_path / "result.txt"
    target.write_text("old")
    with pytest.raises(FileNotFoundError, match="did not create"):
        with _io.atomic_path(target):
            pass
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["result.txt"]


def test_atomic_path_with_savefig_needs_explicit_format(tmp_path):
    target = tmp_path / "fig.png"
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    with _io.atomic_path(target) as tmp:
        fig.savefig(tmp, format="png")
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert os.listdir(tmp_path) == ["fig.png"]


# ---------------------------------------------------------------------------
# _progress
# ---------------------------------------------------------------------------


def test_progress_disabled_yields_items_and_prints_nothing(capsys):
    assert list(_progress.progress(range(5), desc="sweep", enabled=False)) == [0, 1, 2, 3, 4]
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == ""


def test_progress_enabled_writes_to_stderr_only(capsys):
    assert list(_progress.progress(["a", "b"], desc="sweep")) == ["a", "b"]
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "sweep" in captured.err
    assert "2/2" in captured.err


def test_progress_manual_updates_with_total(capsys):
    with _progress.progress(total=3, desc="steps") as bar:
        bar.update(3)
    assert "3/3" in capsys.readouterr().err


# ---------------------------------------------------------------------------
# spectral.random_base_acceleration
# ---------------------------------------------------------------------------


def test_random_base_acceleration_length_includes_both_ends():
    # 0.9 / 1e-3 = 900.0000000000001 in floating point: 900 steps, 901 samples.
    assert spectral.random_base_acceleration(0.9, 1e-3, seed=0).shape == (901,)
    assert spectral.random_base_acceleration(1.0, 1.0, seed=0).shape == (2,)


def test_random_base_acceleration_is_reproducible_by_seed():
    a = spectral.random_base_acceleration(1.0, 1e-3, std=0.3, seed=42)
    b = spectral.random_base_acceleration(1.0, 1e-3, std=0.3, seed=42)
    c = spectral.random_base_acceleration(1.0, 1e-3, std=0.3, seed=43)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # The documented generator contract: default_rng(seed).normal(0, std, n).
    expected = np.random.default_rng(42).normal(0.0, 0.3, 1001)
    np.testing.assert_array_equal(a, expected)


def test_random_base_acceleration_statistics():
    sigma = 2.5
    a = spectral.random_base_acceleration(100.0, 1e-3, std=sigma, seed=12345)
    n = a.size
    assert n == 100_001
    assert abs(a.mean()) <= 5.0 * sigma / math.sqrt(n)
    assert abs(a.std(ddof=1) - sigma) <= 5.0 * sigma / math.sqrt(2.0 * (n - 1))


def test_random_base_acceleration_zero_std_is_zero():
    np.testing.assert_array_equal(
        spectral.random_base_acceleration(0.01, 1e-3, std=0.0, seed=1), np.zeros(11)
    )


@pytest.mark.parametrize(
    ("duration", "dt", "std", "name"),
    [
        (0.0, 1e-3, 1.0, "`duration`"),
        (-1.0, 1e-3, 1.0, "`duration`"),
        (math.inf, 1e-3, 1.0, "`duration`"),
        (math.nan, 1e-3, 1.0, "`duration`"),
        (1.0, 0.0, 1.0, "`dt`"),
        (1.0, -1e-3, 1.0, "`dt`"),
        (1.0, 2.0, 1.0, "`dt`"),
        (1.0, math.nan, 1.0, "`dt`"),
        (1.0, 0.3, 1.0, r"`duration` = 1.* integer multiple of dt"),
        (1.0, 1e-3, -0.1, "`std`"),
        (1.0, 1e-3, math.inf, "`std`"),
        (1.0, 1e-3, math.nan, "`std`"),
    ],
)
def test_random_base_acceleration_rejects_bad_arguments(duration, dt, std, name):
    with pytest.raises(ValueError, match=name):
        spectral.random_base_acceleration(duration, dt, std=std, seed=0)


def test_random_base_acceleration_step_message_gives_values():
    with pytest.raises(ValueError, match=r"`duration` = 1 .*dt = 0\.3 s \(duration/dt = 3\.33"):
        spectral.random_base_acceleration(1.0, 0.3)


# ---------------------------------------------------------------------------
# spectral.spectrum / peak_frequency
# ---------------------------------------------------------------------------

FS = 1000.0  # Hz
AMPLITUDE = 0.02  # m
F0 = 10.1  # Hz


def _sinusoid(duration=10.0, fs=FS, amplitude=AMPLITUDE, f0=F0):
    t = np.arange(round(duration * fs)) / fs
    return SimpleNamespace(t=t, tip_displacement=amplitude * np.sin(2.0 * np.pi * f0 * t))


def test_spectrum_of_sinusoid_peaks_at_f0():
    spec = spectral.spectrum(_sinusoid())
    assert isinstance(spec, spectral.Spectrum)
    assert spec.nperseg == 2048
    assert spec.nfft == 16384
    assert spec.window == "hann"
    assert spec.resolution == pytest.approx(FS / 2048)
    assert spec.frequency.shape == spec.psd.shape == (16384 // 2 + 1,)
    assert spec.frequency[-1] == pytest.approx(FS / 2)
    assert abs(spectral.peak_frequency(spec) - F0) <= FS / 2048


def test_spectrum_of_sinusoid_satisfies_parseval():
    spec = spectral.spectrum(_sinusoid())
    area = np.trapezoid(spec.psd, spec.frequency)
    assert area == pytest.approx(AMPLITUDE**2 / 2.0, rel=0.02)


def test_spectrum_short_record_uses_whole_record():
    res = _sinusoid(duration=0.5)  # 500 samples < 2048
    spec = spectral.spectrum(res)
    assert spec.nperseg == 500
    assert spec.nfft == 16384
    assert spec.resolution == pytest.approx(FS / 500)
    spec = spectral.spectrum(res, nperseg=1024, nfft=None)
    assert spec.nperseg == spec.nfft == 500


@pytest.mark.parametrize("n", [0, 1, 7])
def test_spectrum_rejects_records_shorter_than_8(n):
    res = SimpleNamespace(t=np.arange(n) * 1e-3, tip_displacement=np.zeros(n))
    with pytest.raises(ValueError, match="at least 8 samples"):
        spectral.spectrum(res)


def test_spectrum_accepts_8_samples():
    res = SimpleNamespace(t=np.arange(8) * 1e-3, tip_displacement=np.arange(8.0))
    assert spectral.spectrum(res).nperseg == 8


@pytest.mark.parametrize("nperseg", [7, 0, -4])
def test_spectrum_rejects_small_nperseg(nperseg):
    with pytest.raises(ValueError, match="`nperseg`"):
        spectral.spectrum(_sinusoid(), nperseg=nperseg)


def test_spectrum_rejects_nfft_below_nperseg():
    with pytest.raises(ValueError, match="`nfft`"):
        spectral.spectrum(_sinusoid(), nperseg=2048, nfft=1024)


def test_spectrum_rejects_mismatched_and_nonuniform_time():
    res = _sinusoid(duration=0.1)
    with pytest.raises(ValueError, match="same length"):
        spectral.spectrum(SimpleNamespace(t=res.t, tip_displacement=res.tip_displacement[:-1]))
    t = res.t.copy()
    t[50] += 3e-4
    with pytest.raises(ValueError, match="uniformly spaced"):
        spectral.spectrum(SimpleNamespace(t=t, tip_displacement=res.tip_displacement))


def test_peak_frequency_fmin_skips_lower_peak():
    t = np.arange(10_000) / FS
    w = 1.0 * np.sin(2 * np.pi * 2.0 * t) + 0.1 * np.sin(2 * np.pi * 10.1 * t)
    spec = spectral.spectrum(SimpleNamespace(t=t, tip_displacement=w))
    assert abs(spectral.peak_frequency(spec) - 2.0) <= spec.resolution
    assert abs(spectral.peak_frequency(spec, fmin=5.0) - 10.1) <= spec.resolution


def test_peak_frequency_excludes_dc_and_rejects_empty_band():
    spec = SimpleNamespace(frequency=np.array([0.0, 1.0, 2.0]), psd=np.array([9.0, 1.0, 2.0]))
    assert spectral.peak_frequency(spec) == 2.0
    with pytest.raises(ValueError, match="`fmin`"):
        spectral.peak_frequency(spec, fmin=2.0)


def test_spectrum_is_frozen():
    spec = spectral.spectrum(_sinusoid(duration=1.0))
    with pytest.raises(AttributeError):
        spec.nperseg = 4  # type: ignore[misc]


# ---------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------

_T = np.linspace(0.0, 0.9, 901)


def _result(scale=1.0, r=2):
    return SimpleNamespace(
        t=_T,
        tip_displacement=scale * np.sin(2 * np.pi * 10 * _T),
        control_input=scale
        * np.column_stack([np.cos(2 * np.pi * k * _T) for k in range(1, r + 1)]),
    )


def _spec(scale=1.0):
    f = np.linspace(0.0, 500.0, 1001)
    return SimpleNamespace(frequency=f, psd=scale / (1.0 + (f - 10.0) ** 2))


_X = np.linspace(0.0, 0.6858, 11)
_SHAPES = np.array([k * 1e-3 * np.sin(np.pi * _X / 0.6858) for k in range(-2, 3)])
_LOCI = SimpleNamespace(
    flow_speed=np.linspace(0.0, 25.0, 26),
    eigenvalues=np.column_stack(
        [(-1.0 + 0.1 * np.linspace(0, 25, 26) * j) + 1j * 50.0 * j for j in (1, 2, 3)]
    ),
)

# name -> (callable taking ax, expected number of Line2D on the Axes, x-label unit,
#          y-label unit). The cost J of eq. (15) has the units of the weights Q, W.
PLOT_CASES = {
    "tip_response_one": (lambda ax: plots.plot_tip_response(_result(), ax=ax), 1, "[s]", "[m]"),
    "tip_response_many": (
        lambda ax: plots.plot_tip_response(
            [_result(), _result(0.5), _result(0.1)], labels=["a", "b", "c"], ax=ax
        ),
        3,
        "[s]",
        "[m]",
    ),
    "control_input": (
        lambda ax: plots.plot_control_input([_result(), _result(2.0)], ax=ax, actuator=1),
        2,
        "[s]",
        "[N·m]",
    ),
    "cost_vs_location": (
        lambda ax: plots.plot_cost_vs_location(
            [0.2, 0.4, 0.5, 0.7], [3.0, 2.0, 1.0, 2.5], ax=ax, label="22 m/s"
        ),
        1,
        "x/L [-]",
        "J",
    ),
    "shapes": (lambda ax: plots.plot_shapes(_X, _SHAPES, ax=ax), 5, "[m]", "[m]"),
    "shapes_direction": (
        lambda ax: plots.plot_shapes(_X, _SHAPES, direction=[-1, -1, 1, 1, -1], ax=ax),
        5,
        "[m]",
        "[m]",
    ),
    "spectrum": (
        lambda ax: plots.plot_spectrum([_spec(), _spec(0.1)], labels=["u", "c"], ax=ax, fmax=50.0),
        2,
        "[Hz]",
        "[m²/Hz]",
    ),
    "base_acceleration": (
        lambda ax: plots.plot_base_acceleration(_T, np.sin(_T), ax=ax),
        1,
        "[s]",
        "[m/s²]",
    ),
    "argand": (lambda ax: plots.plot_argand(_LOCI, ax=ax), 3 + 1, "[1/s]", "[1/s]"),
    "bifurcation": (
        lambda ax: plots.plot_bifurcation([18.0, 21.0, 22.0, 24.0], [0.0, 0.0, 0.01, 0.03], ax=ax),
        1,
        "[m/s]",
        "[m]",
    ),
    "energy": (lambda ax: plots.plot_energy(_T, np.exp(-_T), ax=ax), 1, "[s]", "[J]"),
}


@pytest.mark.parametrize("case", sorted(PLOT_CASES))
def test_plot_draws_on_given_axes(case):
    draw, n_lines, xunit, yunit = PLOT_CASES[case]
    fig, ax = plt.subplots()
    out = draw(ax)
    assert out is ax
    assert len(ax.lines) == n_lines
    assert xunit in ax.get_xlabel()
    assert yunit in ax.get_ylabel()
    assert len(fig.axes) == 1


@pytest.mark.parametrize("case", sorted(PLOT_CASES))
def test_plot_creates_new_axes(case):
    draw, n_lines, _, _ = PLOT_CASES[case]
    before = set(plt.get_fignums())
    ax = draw(None)
    assert isinstance(ax, Axes)
    assert len(ax.lines) == n_lines
    assert len(set(plt.get_fignums()) - before) == 1


def test_plot_tip_response_uses_data_and_labels():
    res = _result()
    ax = plots.plot_tip_response([res], labels=["uncontrolled"], color="r")
    (line,) = ax.lines
    np.testing.assert_array_equal(line.get_xdata(), res.t)
    np.testing.assert_array_equal(line.get_ydata(), res.tip_displacement)
    assert line.get_label() == "uncontrolled"
    assert line.get_color() == "r"
    assert ax.get_legend() is not None


def test_plot_tip_response_rejects_wrong_number_of_labels():
    with pytest.raises(ValueError, match="`labels`"):
        plots.plot_tip_response([_result(), _result()], labels=["only one"])


def test_plot_control_input_selects_actuator_column():
    res = _result(r=3)
    ax = plots.plot_control_input(res, actuator=2)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), res.control_input[:, 2])
    assert "N·m" in ax.get_ylabel()
    with pytest.raises(ValueError, match="`actuator`"):
        plots.plot_control_input(res, actuator=3)


def test_plot_shapes_direction_styles():
    ax = plots.plot_shapes(_X, _SHAPES, direction=[-1, 1, -1, 1, 1])
    styles = [line.get_linestyle() for line in ax.lines]
    assert styles == ["-", ":", "-", ":", ":"]
    legend_texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend_texts == ["downward motion", "upward motion"]
    with pytest.raises(ValueError, match="`direction`"):
        plots.plot_shapes(_X, _SHAPES, direction=[1, 1])
    with pytest.raises(ValueError, match="`direction`"):
        plots.plot_shapes(_X, _SHAPES, direction=[1, 0, 1, 1, 1])
    with pytest.raises(ValueError, match="`shapes`"):
        plots.plot_shapes(_X[:-1], _SHAPES)


def test_plot_spectrum_is_semilogy_and_respects_fmax():
    ax = plots.plot_spectrum(_spec(), fmax=50.0)
    assert ax.get_yscale() == "log"
    assert ax.get_xlim() == (0.0, 50.0)
    assert ax.lines[0].get_xdata().max() <= 50.0


def test_plot_argand_axes_and_zero_line():
    ax = plots.plot_argand(_LOCI)
    np.testing.assert_array_equal(ax.lines[1].get_xdata(), _LOCI.eigenvalues[:, 1].real)
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), _LOCI.eigenvalues[:, 1].imag)
    zero = ax.lines[-1]
    np.testing.assert_array_equal(zero.get_xdata(), [0.0, 0.0])
    assert ax.get_xlabel() == "Re λ [1/s]"
    assert ax.get_ylabel() == "Im λ [1/s]"
    with pytest.raises(ValueError, match="eigenvalues"):
        plots.plot_argand(SimpleNamespace(flow_speed=np.zeros(3), eigenvalues=np.zeros((4, 2))))


def test_plot_tip_response_in_millimetres_with_colours_styles_and_no_legend():
    res = [_result(0.05), _result(0.01)]
    ax = plots.plot_tip_response(res, labels=["a", "b"], colors=["0.5", "#0072B2"],
                                 styles=[{"linewidth": 2.0}, None], unit="mm", legend=False)
    assert ax.get_ylabel() == "tip displacement w [mm]" and ax.get_legend() is None
    np.testing.assert_allclose(ax.lines[0].get_ydata(), 1e3 * res[0].tip_displacement)
    assert ax.lines[0].get_linewidth() == 2.0 and ax.lines[1].get_color() == "#0072B2"
    with pytest.raises(ValueError, match="unit"):
        plots.plot_tip_response(res[0], unit="cm")
    with pytest.raises(ValueError, match="colors"):
        plots.plot_tip_response(res, colors=["k"])


def test_plot_cost_vs_location_log_axis_and_dimensionless_unit():
    ax = plots.plot_cost_vs_location([0.1, 0.5, 1.0], [5.0, 4.0, 120.0], log=True)
    assert ax.get_yscale() == "log" and "[-]" in ax.get_ylabel()


def test_plot_shapes_colours_each_snapshot_and_scales_for_display():
    colours = ["#000000", "#111111", "#222222", "#333333", "#444444"]
    ax = plots.plot_shapes(_X, _SHAPES, direction=[-1, -1, 1, 1, -1], colors=colours, scale=1e3,
                           ylabel="w [mm]", legend=False)
    assert [ln.get_color() for ln in ax.lines] == colours and ax.get_legend() is None
    np.testing.assert_allclose(ax.lines[4].get_ydata(), 1e3 * _SHAPES[4])


def test_plot_bifurcation_squared_amplitude():
    ax = plots.plot_bifurcation([22.0, 23.0], [0.1, 0.2], squared=True)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [0.01, 0.04])
    assert "A² [m²]" in ax.get_ylabel()
