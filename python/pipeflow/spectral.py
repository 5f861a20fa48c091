"""Random base excitation and response spectra (Lin & Tsai 1997, Section 4).

The last example in Lin & Tsai (1997) drives the cantilever with a random
base excitation "with a normal distribution" (Fig. 10). Figs. 11 and 12
show the tip response and the control input. Fig. 13 shows the spectra of
the vertical tip response, with a peak near 10 Hz from the second
(fluttering) mode at 22 m/s. This module supplies both ends of that
example:

* :func:`random_base_acceleration` draws the excitation record;
* :func:`spectrum` estimates the one-sided power spectral density of a tip
  response with Welch's method, and :func:`peak_frequency` locates its
  maximum.

The paper does not give the standard deviation, seed or filtering of its
excitation. The standard deviation is therefore an explicit input, and the
samples are white: independent draws, one for each time step.

Units are SI throughout: seconds, metres, m/s² for the base acceleration,
Hz for frequency and m²/Hz for the displacement PSD.

References
----------
.. [1] Y.-H. Lin and Y.-K. Tsai (1997), "Non-linear active vibration
   control of a cantilever pipe conveying fluid", Section 4 and
   Figs. 10-13.
.. [2] P. D. Welch, "The use of fast Fourier transform for the estimation
   of power spectra", IEEE Trans. Audio Electroacoust. 15 (1967) 70-73.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import pipeflow._core as _core

__all__ = ["MAX_NFFT", "Spectrum", "peak_frequency", "random_base_acceleration", "spectrum"]


#: Largest standard deviation of :func:`random_base_acceleration` [m/s²]: its samples
#: (within ~40 σ of 0) stay finite.
_MAX_STD = 1e300
#: Shortest record (and segment) for which a spectrum is computed.
_MIN_SAMPLES = 8
#: Largest FFT length :func:`spectrum` zero-pads to (2**20: ~0.1 s and ~50 MB per
#: segment); a segment longer than that is transformed at its own length.
MAX_NFFT = 2**20


def _real(name: str, value: Any) -> float:
    """`value` as a float, or an ``InvalidParameterError`` naming `name` (the binding's one
    number converter: bools, complex, strings, arrays and ints beyond the float range refused)."""
    return _core._real(name, value)


def _integer(name: str, value: Any) -> int:
    """`value` as an int >= 0, or an ``InvalidParameterError`` naming `name` (the binding's
    one count converter)."""
    return _core._integer(name, value)


def _n_steps(duration: float, dt: float) -> int:
    """N = duration/dt by the one step-count rule (:func:`pipeflow.simulation.n_steps_for`)."""
    from pipeflow.simulation import n_steps_for

    return n_steps_for(duration, dt)


def random_base_acceleration(
    duration: float,
    dt: float,
    *,
    std: float = 1.0,
    seed: int | np.random.Generator | None = None,
    max_record_bytes: int | None = None,
) -> NDArray[np.float64]:
    """Draw a white Gaussian base-acceleration record (Lin & Tsai 1997, Fig. 10).

    One independent sample is drawn at each time ``t_k = k dt`` for
    ``k = 0, ..., n_steps``, where ``n_steps = duration / dt``. The samples
    are ``numpy.random.default_rng(seed).normal(0.0, std, n_steps + 1)``,
    so a given seed always gives the same record.

    Parameters
    ----------
    duration : float
        Length of the record [s]. Must be finite and positive.
    dt : float
        Time step [s]. Must satisfy ``0 < dt <= duration``, and
        ``duration / dt`` must be within ``1e-9 * N`` of an integer ``N``.
        Use the same `dt` as the simulation so that each Newmark step
        gets one sample.
    std : float, default 1.0
        Standard deviation of the acceleration [m/s²]. Must be finite,
        non-negative and at most 1e300 (so that every sample is finite). The
        paper does not report the value it used.
    seed : int, numpy.random.Generator or None, optional
        Passed to :func:`numpy.random.default_rng`: an integer >= 0, a
        generator, or None, which draws fresh entropy, so the record is not
        reproducible.
    max_record_bytes : int or None, optional
        The largest record [bytes] that is drawn (8 bytes a sample); a
        longer one is refused before anything is allocated. None: the
        default of :class:`pipeflow.Simulation`'s ``max_record_bytes``
        (:data:`pipeflow.simulation.MAX_RECORD_BYTES`, 4 GiB), the bound of
        the run this record drives.

    Returns
    -------
    a : ndarray, shape (n_steps + 1,)
        Base acceleration [m/s²] at ``t = dt * arange(n_steps + 1)``.

    Raises
    ------
    pipeflow.InvalidParameterError
        (a ``ValueError``) If `duration`, `dt`, `std` or `seed` is out of
        range, `duration` is not a whole number of steps, or the record
        would take more than `max_record_bytes`. The message names the
        argument, gives its value and states the valid range.
    TypeError
        If an argument is not a real number.

    See Also
    --------
    spectrum : PSD of the resulting tip response (Fig. 13).

    Examples
    --------
    >>> a = random_base_acceleration(0.9, 1e-3, std=0.5, seed=1)
    >>> a.shape
    (901,)
    """
    from pipeflow.errors import InvalidParameterError
    from pipeflow.simulation import MAX_RECORD_BYTES

    duration = _real("duration", duration)
    dt = _real("dt", dt)
    std = _real("std", std)
    limit = MAX_RECORD_BYTES if max_record_bytes is None else _integer("max_record_bytes", max_record_bytes)
    if limit < 0:
        raise InvalidParameterError(f"`max_record_bytes` = {limit!r} is invalid: expected an integer >= 0")
    n_steps = _n_steps(duration, dt)
    if not (math.isfinite(std) and 0.0 <= std <= _MAX_STD):
        raise InvalidParameterError(f"`std` must be finite, >= 0 and <= {_MAX_STD:g} m/s^2 (every sample "
                                    f"finite), got {std!r}.")
    nbytes = 8 * (n_steps + 1)
    if nbytes > limit:
        raise InvalidParameterError(
            f"`duration` = {duration!r} s is invalid: at dt = {dt!r} s the record has {n_steps + 1} samples, "
            f"{nbytes:.4g} bytes, more than `max_record_bytes` = {limit} (the record limit of a Simulation); "
            f"expected a record that fits: shorten `duration`, use a larger `dt` or raise `max_record_bytes`")
    rng = _generator(seed)
    return rng.normal(0.0, std, n_steps + 1)


def _generator(seed: Any) -> np.random.Generator:
    """``numpy.random.default_rng(seed)``, a bad `seed` named."""
    from pipeflow.errors import InvalidParameterError

    if isinstance(seed, (bool, np.bool_)):
        raise InvalidParameterError(f"`seed` = {seed!r} is invalid: expected an integer >= 0, a "
                                    f"numpy.random.Generator or None (not a bool)")
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidParameterError(f"`seed` = {seed!r:.80} is invalid: expected an integer >= 0, a "
                                    f"numpy.random.Generator or None ({exc})") from None


@dataclass(frozen=True, eq=False)
class Spectrum:
    """One-sided power spectral density of a tip response.

    Instances compare by identity, because the fields are NumPy arrays.

    Attributes
    ----------
    frequency : ndarray, shape (nfft // 2 + 1,)
        Frequencies [Hz], from 0 to the Nyquist frequency in steps of
        ``fs / nfft``.
    psd : ndarray, shape (nfft // 2 + 1,)
        One-sided PSD of the tip displacement [m²/Hz]. Its integral over
        `frequency` is the mean-square of the (segment-mean-removed)
        displacement [m²].
    resolution : float
        Frequency resolution ``fs / nperseg`` [Hz]. This is the width of the
        analysis window, not the (finer, zero-padded) bin spacing
        ``fs / nfft``.
    nperseg : int
        Samples per Welch segment actually used.
    nfft : int
        FFT length actually used (``>= nperseg``; zero-padded).
    window : str or tuple
        Window passed to :func:`scipy.signal.get_window`.
    """

    frequency: NDArray[np.float64]
    psd: NDArray[np.float64]
    resolution: float
    nperseg: int
    nfft: int
    window: str | tuple[Any, ...]


def spectrum(
    result: Any,
    *,
    nperseg: int = 2048,
    window: str | tuple[Any, ...] = "hann",
    nfft: int | None = 16384,
) -> Spectrum:
    """Welch PSD of the vertical tip displacement (Lin & Tsai 1997, Fig. 13).

    The record is split into segments of `nperseg` samples that overlap by
    half. Each segment has its mean removed, is windowed, and is
    zero-padded to `nfft`. The averaged periodograms are scaled as a
    density (:func:`scipy.signal.welch` with ``scaling="density"``). With
    this scaling, the area under the PSD equals the mean-square of the
    signal: a sinusoid ``A sin(2 pi f0 t)`` has area ``A**2 / 2``
    (Parseval).

    Parameters
    ----------
    result : object
        Any object with attributes ``t``, shape (n,), the uniformly spaced
        sample times [s], and ``tip_displacement``, shape (n,), the tip
        displacement [m]. This includes a ``SimulationResult``. The
        sampling rate is ``fs = 1 / (t[1] - t[0])``.
    nperseg : int, default 2048
        Segment length in samples, at least 8. If the record is shorter,
        the whole record is used as a single segment.
    window : str or tuple, default "hann"
        Window name or ``(name, parameter)`` tuple for
        :func:`scipy.signal.get_window`.
    nfft : int or None, default 16384
        FFT length, at least the segment length actually used and at most
        ``max(MAX_NFFT, segment length)`` (``MAX_NFFT`` = 2**20). None means
        no zero-padding.

    Returns
    -------
    Spectrum
        Frequencies [Hz], PSD [m²/Hz] and the settings actually used.

    Raises
    ------
    ValueError
        If the record has fewer than 8 samples, if `t` and
        `tip_displacement` are not 1-D arrays of the same length, if `t` is
        not strictly increasing with uniform spacing, if the data are not
        finite, if `nperseg` < 8, or if `nfft` is smaller than the segment
        actually used or larger than ``max(MAX_NFFT, segment)``.
    TypeError
        If `nperseg` or `nfft` is not an integer (bools refused).

    See Also
    --------
    peak_frequency : The frequency of the largest PSD value.

    Notes
    -----
    Two frequencies can be told apart only if they are at least
    ``resolution = fs / nperseg`` apart. Zero-padding to `nfft` makes the
    curve smoother and places the peak more precisely, but it does not
    improve the resolution. In the paper's 22 m/s case (dt = 1 ms), the
    default 2048-sample segment gives a resolution of about 0.49 Hz
    around the 10 Hz second-mode peak.
    """
    t = np.asarray(result.t, dtype=float)
    w = np.asarray(result.tip_displacement, dtype=float)
    if t.ndim != 1 or w.ndim != 1:
        raise ValueError(
            f"`result.t` and `result.tip_displacement` must be 1-D, got shapes "
            f"{t.shape} and {w.shape}."
        )
    if t.shape != w.shape:
        raise ValueError(
            f"`result.t` and `result.tip_displacement` must have the same length, "
            f"got {t.size} and {w.size}."
        )
    if w.size < _MIN_SAMPLES:
        raise ValueError(
            f"`result.tip_displacement` must have at least {_MIN_SAMPLES} samples "
            f"for a spectrum, got {w.size}."
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))):
        raise ValueError("`result.t` and `result.tip_displacement` must be finite.")
    dt = float(t[1] - t[0])
    if not dt > 0.0:
        raise ValueError(f"`result.t` must be strictly increasing, got t[1] - t[0] = {dt!r} s.")
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=0.0):
        raise ValueError("`result.t` must be uniformly spaced (within 1e-6 relative).")

    nperseg = _integer("nperseg", nperseg)
    if nperseg < _MIN_SAMPLES:
        raise ValueError(f"`nperseg` must be >= {_MIN_SAMPLES}, got {nperseg}.")
    # a record shorter than the segment is one segment (as documented), and `nfft` is
    # checked against the segment actually used
    nperseg = min(nperseg, w.size)
    if nfft is None:
        nfft = nperseg
    else:
        nfft = _integer("nfft", nfft)
        if nfft < nperseg:
            raise ValueError(f"`nfft` must be >= the segment length (= {nperseg}), got {nfft}.")
        if nfft > max(MAX_NFFT, nperseg):
            raise ValueError(f"`nfft` must be <= {max(MAX_NFFT, nperseg)} (MAX_NFFT = 2**20 or the segment "
                             f"length), got {nfft}.")

    fs = 1.0 / dt
    from scipy import signal  # imported here: scipy.signal costs ~0.6 s at `import pipeflow`

    frequency, psd = signal.welch(
        w,
        fs=fs,
        window=window,
        nperseg=nperseg,
        nfft=nfft,
        detrend="constant",
        return_onesided=True,
        scaling="density",
    )
    return Spectrum(
        frequency=frequency,
        psd=psd,
        resolution=fs / nperseg,
        nperseg=nperseg,
        nfft=nfft,
        window=window,
    )


def peak_frequency(spec: Any, *, fmin: float = 0.0) -> float:
    """Frequency of the largest PSD value above `fmin`.

    Parameters
    ----------
    spec : Spectrum or object
        Anything with 1-D ``frequency`` [Hz] and ``psd`` attributes of the
        same length.
    fmin : float, default 0.0
        Only bins with ``frequency > fmin`` are searched, so the DC bin is
        never returned. Raise `fmin` to skip low-frequency drift.

    Returns
    -------
    float
        Frequency [Hz] of the bin with the largest PSD. Its precision is the
        bin spacing; the two-peak resolution is ``spec.resolution``.

    Raises
    ------
    ValueError
        If `fmin` is not finite, the arrays do not match, or no bin lies
        above `fmin`.

    Examples
    --------
    The second-mode peak of Fig. 13 is near 10 Hz:
    ``peak_frequency(spectrum(result), fmin=1.0)``.
    """
    fmin = _real("fmin", fmin)
    if not math.isfinite(fmin):
        raise ValueError(f"`fmin` must be finite, got {fmin!r}.")
    frequency = np.asarray(spec.frequency, dtype=float)
    psd = np.asarray(spec.psd, dtype=float)
    if frequency.ndim != 1 or frequency.shape != psd.shape:
        raise ValueError(
            f"`spec.frequency` and `spec.psd` must be 1-D of the same length, got "
            f"shapes {frequency.shape} and {psd.shape}."
        )
    above = frequency > fmin
    if not np.any(above):
        raise ValueError(
            f"`fmin` must be below the highest frequency "
            f"({frequency.max(initial=-np.inf)!r} Hz), got {fmin!r}."
        )
    candidates = np.flatnonzero(above)
    return float(frequency[candidates[np.argmax(psd[candidates])]])
