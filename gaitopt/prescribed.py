"""User-given gaits: simulate a prescribed shape history and return it as a verified :class:`Gait`.

A gait found elsewhere (a GeometricSystemPlotter gait file, a paper's Fourier series, a
measured stroke) is given as the shape ``s(t)`` over one cycle of duration ``T``:

* a callable ``shapes(t) -> s`` (numbers in, n numbers out; never a string to evaluate);
* :class:`Fourier` coefficients, ``s(t) = mean + sum_k (cos_k cos(k w t) + sin_k sin(k w t))``
  with ``w = 2 pi / T``;
* sampled points ``s(t_j)``, ``j = 0 .. m - 1`` (the first and last equal for a periodic
  gait), at ``t_j = j T / (m - 1)`` or at given ``times`` (a measured stroke): equally
  spaced ones are interpolated trigonometrically when periodic; otherwise (a free stroke,
  or given times) by a piecewise-cubic Hermite curve, whose pieces the polynomials follow.

:func:`simulate_gait` interpolates ``s`` by the collocation polynomials of a
:class:`Gait` (Radau points of degree d on N intervals, equal ones or each Hermite piece's
split equally, so the cycle's end is a node), integrates the pose ``g' = g A(s) u`` and the energy along that polynomial with
CVODES, and returns a Gait with status ``"prescribed"``: every plot, ``save``,
:func:`gaitopt.verify` and the CLI take it. The polynomial is the gait; its distance from
the user's ``s(t)``, measured between the nodes, must be below ``shape_tolerance``
(else an :class:`~gaitopt.errors.InputError` asks for more intervals).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence, Union

import numpy as np

from . import _interrupt as interrupt, se2
from ._capture import captured
from ._collocation import basis
from ._simulate import DEFAULT_ATOL, DEFAULT_RTOL, check_tolerance
from .body import Swimmer, check_integer, check_positive, degrees_hint, real_array
from .errors import InputError, ShapeBoundsError
from .limits import check_duration, check_limit
from .gait import PRESCRIBED_OBJECTIVE, Gait, Status
from .options import DEFAULT_SHAPE_TOLERANCE, DEFAULT_TOLERANCE, MAX_DEGREE
from .verification import _interval_integrator, cvodes_complaint, verify

SCHEME = "radau"  # the cycle's end t = T is a node: the gait's end pose is the integrated one
PERIODIC_RTOL = 1e-9  # |s(T) - s(0)| allowed for a periodic gait, relative to the shape's size


@dataclass(frozen=True)
class Fourier:
    """Fourier coefficients of a periodic shape ``s(t)`` (see :mod:`gaitopt.prescribed`).

    Parameters
    ----------
    mean
        The mean shape (n numbers).
    cos, sin
        Coefficients of ``cos(k w t)`` and ``sin(k w t)``, ``k = 1 .. H``: arrays (H, n).
    """

    mean: np.ndarray
    cos: np.ndarray
    sin: np.ndarray

    def __post_init__(self) -> None:
        mean = real_array("Fourier coefficients: mean", self.mean, "a list of numbers, one per shape variable").reshape(-1)
        cos, sin = (
            np.atleast_2d(real_array(f"Fourier coefficients: {name}", value, "a (harmonics, shape variables) array of numbers"))
            for name, value in (("cos", self.cos), ("sin", self.sin))
        )
        # no harmonics, as an empty list (TOML's `cos = []`): a constant shape of mean's size
        cos, sin = (a.reshape(0, mean.size) if a.size == 0 else a for a in (cos, sin))
        if cos.shape != sin.shape or cos.shape[1] != mean.size:
            raise InputError(
                f"Fourier coefficients: cos and sin must both be (harmonics, {mean.size}) arrays, got {cos.shape} and {sin.shape}"
            )
        for name, a in (("mean", mean), ("cos", cos), ("sin", sin)):
            if not np.all(np.isfinite(a)):
                raise InputError(f"Fourier coefficients: {name} must be finite numbers")
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def shapes(self, t: np.ndarray, duration: float) -> np.ndarray:
        """``s(t)`` at times ``t`` (leading axis over t).

        Parameters
        ----------
        t
            Times.
        duration
            The period ``T``.
        """
        k = np.arange(1, self.cos.shape[0] + 1)
        phase = 2 * np.pi * np.outer(np.asarray(t, float), k) / duration
        return self.mean[None, :] + np.cos(phase) @ self.cos + np.sin(phase) @ self.sin


ShapeSource = Union[Callable[[float], Sequence[float]], Fourier, Sequence[Sequence[float]], np.ndarray]


def _fourier_from_samples(samples: np.ndarray) -> Fourier:
    """The trigonometric interpolant of the m - 1 distinct samples of a periodic shape."""
    values = samples[:-1]
    m = values.shape[0]
    c = np.fft.rfft(values, axis=0) / m
    H = (m - 1) // 2  # harmonics kept whole (a Nyquist term of even m would not interpolate smoothly)
    cos = 2 * c[1 : H + 1].real
    sin = -2 * c[1 : H + 1].imag
    if m % 2 == 0:  # the Nyquist term, split evenly so that the interpolant stays real and exact at the samples
        cos = np.vstack([cos, c[m // 2].real])
        sin = np.vstack([sin, np.zeros(values.shape[1])])
    return Fourier(c[0].real, cos.reshape(-1, values.shape[1]), sin.reshape(-1, values.shape[1]))


def _hermite(samples: np.ndarray, times: np.ndarray, periodic: bool) -> Callable[[np.ndarray], np.ndarray]:
    """Piecewise-cubic Hermite interpolant of samples at increasing ``times``, slopes by
    (non-uniform, second-order) central differences; a periodic one's wrap around the cycle."""
    m = samples.shape[0]
    if periodic:  # the neighbours of t_0 = 0 and t_{m-1} = T are t_{m-2} - T and T + t_1
        T = times[-1]
        t_ext = np.concatenate([[times[-2] - T], times, [T + times[1]]])
        slopes = np.gradient(np.vstack([samples[-2], samples, samples[1]]), t_ext, axis=0)[1:-1]
    else:
        slopes = np.gradient(samples, times, axis=0)

    def shapes(t: np.ndarray) -> np.ndarray:
        t = np.clip(np.asarray(t, float), times[0], times[-1])
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, m - 2)
        h = (times[k + 1] - times[k])[:, None]
        r = (t[:, None] - times[k][:, None]) / h
        h00, h10, h01, h11 = 2 * r**3 - 3 * r**2 + 1, r**3 - 2 * r**2 + r, -2 * r**3 + 3 * r**2, r**3 - r**2
        return h00 * samples[k] + h10 * h * slopes[k] + h01 * samples[k + 1] + h11 * h * slopes[k + 1]

    return shapes


def _sample_times(times: Any, m: int, duration: float) -> np.ndarray | None:
    """The checked sample times (m increasing numbers from 0 to T), or ``None`` when they are equally spaced."""
    t = real_array("times", times, f"{m} increasing numbers from 0 to the duration {duration:g}, one per sample").reshape(-1).copy()  # its end is set below: not the caller's array
    if t.size != m or not np.all(np.isfinite(t)):
        raise InputError(f"times must be {m} finite numbers, one per sample, got {t.size}: {times!r}")
    if t[0] != 0.0 or abs(t[-1] - duration) > 1e-12 * duration:
        raise InputError(f"times must run from 0 to the duration {duration:g}, got {t[0]:g} to {t[-1]:g}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        j = int(np.argmax(steps <= 0))
        raise InputError(f"times must increase: t[{j}] = {t[j]:g}, t[{j + 1}] = {t[j + 1]:g}")
    t[-1] = duration
    return None if np.allclose(t, np.linspace(0.0, duration, m), rtol=0.0, atol=1e-12 * duration) else t


def _shape_function(
    sw: Swimmer, source: Any, duration: float, periodic: bool, times: Any = None
) -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray | None]:
    """A vectorised ``s(t)`` (leading axis over t) from any accepted form, and the ends of its
    piecewise-cubic pieces as fractions of the cycle (``None`` when it is smooth)."""
    n = sw.n_shape
    if times is not None and (callable(source) or isinstance(source, (Fourier, str))):
        raise InputError("times are the times of sampled shapes: give them with an (m, n) array of samples, not with a callable or Fourier coefficients")
    if isinstance(source, Fourier):
        if source.mean.size != n:
            raise InputError(f"Fourier coefficients have {source.mean.size} shape variables; {sw.name} has {n} ({', '.join(sw.shape_names)})")
        return (lambda t: source.shapes(t, duration)), None
    if callable(source):

        def shapes(t: np.ndarray) -> np.ndarray:
            out = []
            for ti in np.asarray(t, float):
                try:
                    value = source(float(ti))
                except (TypeError, ValueError) as exc:
                    raise InputError(f"shapes(t) must return {n} numbers, failed at t = {ti:g}: {exc}") from None
                except Exception as exc:  # the user's own error (a KeyError, a ZeroDivisionError): kept, with where it arose
                    exc.add_note(f"raised by the shapes(t) given to gaitopt.simulate_gait, at t = {ti:g}")
                    raise
                if value is None:  # it would read as nan
                    raise InputError(f"shapes(t) must return {n} numbers ({', '.join(sw.shape_names)}), got None at t = {ti:g}")
                s = real_array(f"shapes(t) at t = {ti:g}", value, f"{n} numbers ({', '.join(sw.shape_names)})").reshape(-1)
                if s.shape != (n,) or not np.all(np.isfinite(s)):
                    raise InputError(f"shapes(t) must return {n} finite numbers ({', '.join(sw.shape_names)}), got {s!r} at t = {ti:g}")
                out.append(s)
            return np.array(out)

        return shapes, None
    if isinstance(source, str):
        raise InputError("shapes must be a callable, Fourier coefficients or sampled points; a string is never evaluated")
    samples = real_array("shapes", source, f"a callable, Fourier coefficients or an (m, {n}) array of sampled shapes")
    if samples.ndim != 2 or samples.shape[1] != n or samples.shape[0] < 3:
        raise InputError(f"sampled shapes must be a finite (m, {n}) array with m >= 3 ({', '.join(sw.shape_names)}), got shape {samples.shape}")
    if not np.all(np.isfinite(samples)):
        row, col = (int(i[0]) for i in np.nonzero(~np.isfinite(samples)))
        raise InputError(f"sampled shapes must be finite numbers: sample {row} has {sw.shape_names[col]} = {samples[row, col]}")
    t = None if times is None else _sample_times(times, samples.shape[0], duration)
    if periodic:
        gap = float(np.max(np.abs(samples[-1] - samples[0])))
        if gap > PERIODIC_RTOL * max(1.0, float(np.max(np.abs(samples)))):
            raise InputError(
                f"the sampled gait is not periodic: its last sample differs from its first by {gap:.3g} "
                "(the last sample is at T; periodic=False, periodic = false in [prescribed], for a free stroke)"
            )
        if t is None:
            fourier = _fourier_from_samples(samples)
            return (lambda tt: fourier.shapes(tt, duration)), None
    if t is None:
        t = np.linspace(0.0, duration, samples.shape[0])
    return _hermite(samples, t, periodic), t / duration


def _overshoot_note(source: Any, smooth: bool, i: int, lower: float, upper: float) -> str:
    """For sampled shapes whose variable ``i`` lies inside ``[lower, upper]`` at every sample: the
    end of a bounds message saying that the curve through them overshoots between the samples."""
    if callable(source) or isinstance(source, Fourier):
        return ""
    samples = np.asarray(source, dtype=float)
    if not np.all((samples[:, i] >= lower) & (samples[:, i] <= upper)):
        return ""
    curve = "trigonometric interpolant" if smooth else "Hermite curve"
    return f"; the samples lie inside, but the {curve} through them overshoots between them: give more samples near the bounds"


def check_cycles(cycles: Any, periodic: Any) -> int:
    """The number of cycles K of a prescribed gait, checked with its periodicity, or :class:`InputError`.

    Parameters
    ----------
    cycles
        K, an integer from 1 to the planner's limit (:mod:`gaitopt.limits`).
    periodic
        ``True`` or ``False``; a free stroke (``False``) is one horizon, K = 1.
    """
    cycles = check_integer("cycles", cycles, 1)
    check_limit("cycles", cycles)  # the planner's limit: a simulation's time grows with it
    if not isinstance(periodic, (bool, np.bool_)):
        raise InputError(f"periodic must be True or False, got {periodic!r}")
    if not periodic and cycles != 1:
        raise InputError(f"a free stroke (periodic=False) is one horizon: cycles must be 1, got {cycles}")
    return cycles


def validate_shapes(swimmer: Swimmer, shapes: ShapeSource, duration: float, periodic: bool = True, times: Sequence[float] | None = None) -> None:
    """Check a shape source's form and size (and a sampled gait's closure) without simulating it.

    Parameters
    ----------
    swimmer
        The model.
    shapes
        A callable, :class:`Fourier` coefficients or sampled points (see :func:`simulate_gait`).
    duration
        The cycle duration ``T``.
    periodic
        Whether the gait must close.
    times
        The sample times of sampled shapes (see :func:`simulate_gait`).

    Raises
    ------
    InputError
        As :func:`simulate_gait` would, for the shape source.
    """
    _shape_function(swimmer, shapes, check_duration("duration", duration), bool(periodic), times)


def simulate_gait(
    swimmer: Swimmer,
    shapes: ShapeSource,
    duration: float,
    cycles: int = 1,
    *,
    periodic: bool = True,
    times: Sequence[float] | None = None,
    intervals: int = 64,
    degree: int = 4,
    shape_tolerance: float = DEFAULT_SHAPE_TOLERANCE,
    check_bounds: bool = True,
    verify_tolerance: float = DEFAULT_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Gait:
    """Simulate a user-given gait and return it as a verified :class:`Gait` (status ``"prescribed"``).

    Parameters
    ----------
    swimmer
        The model.
    shapes
        The shape ``s(t)`` over one cycle, ``t`` in ``[0, T]``: a callable of a number,
        :class:`Fourier` coefficients, or an (m, n) array of samples (at ``t_j = j T / (m - 1)``
        unless ``times`` are given).
    duration
        The cycle duration ``T``.
    cycles
        Number K of repetitions (1 for a free stroke).
    periodic
        Whether ``s(T) = s(0)`` (checked; ``False`` for a free stroke, with its end free).
    times
        The times of sampled shapes, ``0 = t_0 < t_1 < ... < t_{m-1} = T`` (default: equally
        spaced). Unequal ones are interpolated by a piecewise-cubic Hermite curve (periodic
        when the gait is), equal ones as without ``times``.
    intervals, degree
        The collocation polynomials (N intervals, Radau points of degree d) that represent the
        gait. For samples interpolated by a Hermite curve (a free stroke, or given unequal
        times), N is rounded up to a multiple of its m - 1 pieces, each split into equal
        intervals, so the polynomials (degree at least 3) represent the curve exactly.
    shape_tolerance
        Largest accepted distance between the polynomials and ``s(t)`` between the nodes.
    check_bounds
        Refuse shapes outside the model's bounds (:class:`~gaitopt.errors.ShapeBoundsError`);
        with ``False`` such a gait is simulated, and its verification fails on the bounds.
    verify_tolerance
        Tolerance of the verification (:func:`gaitopt.verify`).
    rtol, atol
        Tolerances of the CVODES integration of the pose.

    Raises
    ------
    InputError
        A shape source of the wrong size or kind, a non-positive duration, ``cycles > 1``
        for a free stroke, ``cycles`` or ``intervals`` above :mod:`gaitopt.limits`, ``rtol``
        or ``atol`` outside (0, 1), a non-positive ``verify_tolerance``, a "periodic" gait
        that does not close, polynomials farther than ``shape_tolerance`` from ``s(t)``, or
        shapes where CVODES cannot integrate the model (singular or stiff there; with
        ``check_bounds=False`` outside the bounds).
    ShapeBoundsError
        The gait leaves the model's shape bounds (with ``check_bounds``).
    Exception
        Any other exception a callable ``shapes`` raises (a ``KeyError``, a
        ``ZeroDivisionError``: the caller's own error) propagates as it is, with a note
        of the time ``t`` at which it arose; a ``TypeError`` or ``ValueError`` is an InputError.
    """
    if not isinstance(swimmer, Swimmer):
        raise InputError(f"swimmer must be a gaitopt Swimmer, got {type(swimmer).__name__}")
    T = check_duration("duration", duration)
    tol = check_positive("shape_tolerance", shape_tolerance)
    rtol, atol = check_tolerance("rtol", rtol), check_tolerance("atol", atol)  # before the integrator sees them
    check_positive("verify_tolerance", verify_tolerance)
    cycles = check_cycles(cycles, periodic)
    if not isinstance(check_bounds, (bool, np.bool_)):  # "no" would count as true
        raise InputError(f"check_bounds must be True or False, got {check_bounds!r}")
    intervals, degree = (check_integer(k, v, 1) for k, v in (("intervals", intervals), ("degree", degree)))
    check_limit("intervals", intervals)  # the planner's limit: a simulation's time and memory grow with it
    if degree > MAX_DEGREE:
        raise InputError(f"degree must be at most {MAX_DEGREE}, got {degree}")
    sw, n, N, d = swimmer, swimmer.n_shape, intervals, degree
    s_of_t, breaks = _shape_function(sw, shapes, T, bool(periodic), times)
    if breaks is not None:  # a Hermite curve of cubic pieces: split each into equal intervals
        pieces = breaks.size - 1
        N = pieces * -(-N // pieces)
        d = max(d, 3)
        check_limit("intervals", N, "intervals (at least one per piece between samples)")
        q = N // pieces
        mesh = np.concatenate([np.linspace(a, b_, q + 1)[:-1] for a, b_ in zip(breaks[:-1], breaks[1:])] + [[1.0]])
    else:
        mesh = np.linspace(0.0, 1.0, N + 1)

    b = basis(d, SCHEME)
    tau = mesh[:-1, None] + np.diff(mesh)[:, None] * b.tau[None, :]  # (N, d + 1)
    nodes = s_of_t((tau * T).ravel()).reshape(N, d + 1, n)
    if periodic:
        gap = float(np.linalg.norm(nodes[-1, -1] - nodes[0, 0]))
        if gap > PERIODIC_RTOL * max(1.0, float(np.max(np.abs(nodes)))):
            raise InputError(f"the gait is not periodic: |s(T) - s(0)| = {gap:.3g} (periodic=False, periodic = false in [prescribed], for a free stroke)")
        nodes[-1, -1] = nodes[0, 0]  # close it exactly
    # the dense polynomial against the user's s(t), between the nodes
    x = np.linspace(0.0, 1.0, 4 * d + 1)[1:-1]
    t_mid = (mesh[:-1, None] + np.diff(mesh)[:, None] * x[None, :]).ravel()
    poly = np.einsum("xr,krn->kxn", b.values(x), nodes).reshape(-1, n)
    dense = s_of_t(t_mid * T)
    if check_bounds:
        every = np.vstack([nodes.reshape(-1, n), poly, dense])
        for i, var in enumerate(sw.shape_names):
            lo, hi = float(np.min(every[:, i])), float(np.max(every[:, i]))
            if lo < sw.lower[i] - 1e-12 or hi > sw.upper[i] + 1e-12:
                raise ShapeBoundsError(
                    f"the gait's {var} ranges over [{lo:g}, {hi:g}], outside the model's bounds [{sw.lower[i]:g}, {sw.upper[i]:g}] "
                    "(check_bounds=False, check_bounds = false in [prescribed], simulates it anyway)" + degrees_hint(hi if hi > sw.upper[i] else lo, sw.lower[i], sw.upper[i], var)
                    + _overshoot_note(shapes, breaks is None, i, sw.lower[i], sw.upper[i])
                )
    interpolation_error = float(np.max(np.abs(poly - dense)))
    if interpolation_error > tol:
        raise InputError(
            f"the gait's polynomials (N = {N} intervals of degree {d}) differ from s(t) by {interpolation_error:.3g} "
            f"> shape_tolerance = {tol:g}: pass more intervals (or a larger shape_tolerance)"
        )

    F = _interval_integrator(sw, d, SCHEME, rtol, atol, at=tuple(float(x) for x in b.tau[1:]))
    state = np.concatenate([nodes[0, 0], np.zeros(3)])
    node_poses = np.zeros((N, d + 1, 3))
    energy = 0.0
    for k in range(N):
        node_poses[k, 0] = state[n:]
        try:
            with captured():  # CasADi prints CVODES's complaints; the error reports its last one instead
                out = interrupt.call(F, x0=state, p=nodes[k].T.ravel(order="F"))  # Ctrl-C is a KeyboardInterrupt
        except RuntimeError as exc:  # CVODES gave up: the model is singular or stiff at these shapes
            raise InputError(
                f"the gait cannot be simulated: CVODES gave up on t in [{mesh[k] * T:.6g}, {mesh[k + 1] * T:.6g}], where the "
                f"shapes reach ({', '.join(f'{v:.4g}' for v in nodes[k, -1])}) ({cvodes_complaint(exc)}); "
                "the model is singular or stiff there"
                + (" (the shapes leave its bounds, where it need not be valid)" if not check_bounds else "")
            ) from None
        xf = np.asarray(out["xf"])
        node_poses[k, 1:] = xf[n:, :].T
        state = xf[:, -1]
        energy += float(np.asarray(out["qf"]).ravel()[-1]) / (np.diff(mesh)[k] * T)
    # effort int |u|^2 dt: Gauss-Legendre with d points integrates the degree 2d - 2 polynomial exactly
    xg, wg = np.polynomial.legendre.leggauss(d)
    xg, wg = (xg + 1) / 2, wg / 2
    rates = np.einsum("xr,krn->kxn", b.derivatives(xg), nodes)  # ds/dx
    effort = float(np.sum(wg[None, :, None] * rates**2 / (np.diff(mesh)[:, None, None] * T)))
    g_c = node_poses[-1, -1]
    gait = Gait(
        swimmer=sw,
        target=np.asarray(se2.power(g_c, cycles), dtype=float),
        cycles=int(cycles),
        duration=T,
        objective=PRESCRIBED_OBJECTIVE,
        status=Status.PRESCRIBED,
        energy=energy * cycles,
        effort=effort * cycles,
        intervals=N,
        degree=d,
        scheme=SCHEME,
        node_shapes=nodes,
        node_poses=node_poses,
        mesh=mesh,
        periodic=bool(periodic),
        end_shape=nodes[0, 0] if periodic else None,
    )
    return replace(gait, verification=verify(gait, rtol=rtol, atol=atol, tolerance=verify_tolerance))
