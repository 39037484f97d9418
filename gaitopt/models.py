"""The model library: the paper's four length-changing two-link swimmers, the scallop,
and Purcell's three-link and the N-link swimmers.

Every model is built from its geometry (paper Section 4) through :class:`gaitopt.body.Swimmer`;
nothing is typed in from the paper's printed matrices. Body frame of the two-link models:
origin at the hinge, x-axis along the bisector, link "+" along angle +sigma and link "-"
along -sigma (paper Fig. 2, eq. G03).
"""

from __future__ import annotations

from math import pi
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np

from .body import Segment, Swimmer, check_integer, check_positive, degrees_hint, float_vector
from .limits import check_limit, check_model_scales
from .errors import InputError, UnknownNameError

SIGMA_RANGE = (pi / 12, 11 * pi / 12)


def _direction(angle: Any) -> ca.SX:
    return ca.vertcat(ca.cos(angle), ca.sin(angle))


def _range(name: str, value: Sequence[float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a pair (lower, upper), got {value!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise InputError(f"{name} must satisfy lower < upper, got {value!r}")
    return lo, hi


def _sigma_range(value: Sequence[float]) -> tuple[float, float]:
    """Bounds of the half-angle between two links, inside (0, pi): at 0 or pi the links lie on each other."""
    lo, hi = _range("sigma_range", value)
    for v in (lo, hi):
        if not 0.0 < v < pi:
            raise InputError(
                f"sigma_range = {value!r}: the half-angle between the links must lie in (0, pi) rad, got {v:g} "
                "(beyond, the links lie on or cross each other)" + degrees_hint(v, 0.0, pi, open_interval=True)
            )
    return lo, hi


def _joint_limit(value: float) -> float:
    """A joint-angle bound in (0, pi]: beyond pi a link folds through its neighbour."""
    lim = check_positive("joint_limit", value)
    if lim > pi:
        raise InputError(
            f"joint_limit must lie in (0, pi] rad (beyond pi a link folds through its neighbour), got {lim:g}" + degrees_hint(lim, 0.0, pi)
        )
    return lim


def _two_link_mirror(n: int, flip: Sequence[int] = (), offset: Sequence[float] | None = None, swap: tuple[int, int] | None = None):
    """Shape map of the reflection across the bisector (swaps the + and - links)."""
    P = np.eye(n)
    if swap is not None:
        i, j = swap
        P[[i, j]] = P[[j, i]]
    for k in flip:
        P[k, k] = -1.0
    c = np.zeros(n) if offset is None else np.asarray(offset, float)
    return P, c


def stretching(
    *,
    c_par: float = 1.0,
    c_perp: float = 2.0,
    length: float = 1.0,
    sigma_range: Sequence[float] = SIGMA_RANGE,
    gamma_range: Sequence[float] | None = None,
) -> Swimmer:
    """Stretching links (paper Sec. 4.1): ``s = (sigma, gamma_plus, gamma_minus)``.

    Each link is ``S = [0, 1]`` with ``p(eta) = eta * gamma * e_pm``: a uniform active
    strain ``gamma`` (the link's length). Reference shape ``s* = (pi/4, length, length)``.

    Parameters
    ----------
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    length
        Rest length ``L`` of each link, the reference value of ``gamma``.
    sigma_range
        Bounds ``(lower, upper)`` of the half-angle ``sigma`` between the links (rad).
    gamma_range
        Bounds of ``gamma_plus`` and ``gamma_minus``; default ``(0.5 L, 1.5 L)``.
    """
    L = check_positive("length", length)
    sig = _sigma_range(sigma_range)
    gam = _range("gamma_range", gamma_range if gamma_range is not None else (0.5 * L, 1.5 * L))
    if gam[0] <= 0:
        raise InputError(f"gamma_range must be positive (a link length), got {gamma_range!r}")

    def segments(s: ca.SX, eta: ca.SX) -> list[Segment]:
        sigma, gp, gm = s[0], s[1], s[2]
        return [
            Segment(0, 1, eta * gp * _direction(sigma), "+"),
            Segment(0, 1, eta * gm * _direction(-sigma), "-"),
        ]

    return Swimmer(
        "stretching",
        ("sigma", "gamma_plus", "gamma_minus"),
        segments,
        lower=(sig[0], gam[0], gam[0]),
        upper=(sig[1], gam[1], gam[1]),
        reference_shape=(pi / 4, L, L),
        c_par=c_par,
        c_perp=c_perp,
        parameters=dict(c_par=c_par, c_perp=c_perp, length=L, sigma_range=sig, gamma_range=gam),
        length_scale=2 * L,
        mirror=_two_link_mirror(3, swap=(1, 2)),
    )


def sliding(
    *,
    c_par: float = 1.0,
    c_perp: float = 2.0,
    length: float = 1.0,
    beta: float | None = None,
    slide_rate: float | None = None,
    sigma_range: Sequence[float] = SIGMA_RANGE,
) -> Swimmer:
    """Sliding links (paper Sec. 4.2): ``s = (sigma, a)``.

    An inextensible wire of length ``L`` slides through the hinge:
    ``S+ = [a, 0]`` with ``p = (eta - a) e+`` and ``S- = [-L - a, 0]`` with
    ``p = (eta + L + a) e-``, for ``a`` in ``[-L + beta, -beta]`` (default ``beta = L/10``).
    Reference shape ``s* = (pi/4, -L/2)``.

    ``slide_rate`` (default ``4 L`` per unit time) is the planner's default bound on
    ``|a_dot|``: at ``sigma = pi/2`` the wire is straight and sliding it through the
    hinge dissipates nothing (``M_aa = 0``), so without a bound an energy-optimal gait
    slides infinitely fast there.

    Parameters
    ----------
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    length
        Length ``L`` of the wire.
    beta
        Shortest link length: ``a`` lies in ``[-L + beta, -beta]``; default ``L/10``.
    slide_rate
        Default planner bound on ``|a_dot|``; default ``4 L`` per unit time.
    sigma_range
        Bounds ``(lower, upper)`` of the half-angle ``sigma`` between the links (rad).
    """
    L = check_positive("length", length)
    b = check_positive("beta", beta if beta is not None else 0.1 * L)
    rate = check_positive("slide_rate", slide_rate if slide_rate is not None else 4.0 * L)
    if b >= L / 2:
        raise InputError(f"beta must be < length/2 = {L / 2:g}, got {b:g}")
    sig = _sigma_range(sigma_range)

    def segments(s: ca.SX, eta: ca.SX) -> list[Segment]:
        sigma, a = s[0], s[1]
        return [
            Segment(a, 0, (eta - a) * _direction(sigma), "+"),
            Segment(-L - a, 0, (eta + L + a) * _direction(-sigma), "-"),
        ]

    return Swimmer(
        "sliding",
        ("sigma", "a"),
        segments,
        lower=(sig[0], -L + b),
        upper=(sig[1], -b),
        reference_shape=(pi / 4, -L / 2),
        c_par=c_par,
        c_perp=c_perp,
        parameters=dict(c_par=c_par, c_perp=c_perp, length=L, beta=b, slide_rate=rate, sigma_range=sig),
        length_scale=L,
        max_rate=(None, rate),
        # mirror: l+ = -a <-> l- = L + a, i.e. a -> -L - a
        mirror=_two_link_mirror(2, flip=(1,), offset=(0.0, -L)),
    )


def growing(
    *,
    c_par: float = 1.0,
    c_perp: float = 2.0,
    length: float = 1.0,
    min_length: float | None = None,
    max_length: float | None = None,
    growth_rate: float = 2.0,
    sigma_range: Sequence[float] = SIGMA_RANGE,
) -> Swimmer:
    """Growing links (paper Sec. 4.3): ``s = (sigma, b_plus, b_minus)``.

    ``S = [0, b]`` with ``p = eta e_pm``: material is fixed and new material appears at
    the tip, so the b-controls produce no velocity or dissipation of their own.
    ``b`` lies in ``[min_length, max_length]`` (defaults ``0.1 L`` and ``2 L``);
    ``growth_rate`` is the default bound on ``|b_dot|`` used by the planner, since
    physical growth has a finite speed. Reference shape ``s* = (pi/4, L, L)``.

    Parameters
    ----------
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    length
        Reference link length ``L``.
    min_length, max_length
        Bounds of ``b_plus`` and ``b_minus``; defaults ``0.1 L`` and ``2 L``.
    growth_rate
        Default planner bound on ``|b_dot|``.
    sigma_range
        Bounds ``(lower, upper)`` of the half-angle ``sigma`` between the links (rad).
    """
    L = check_positive("length", length)
    lo = check_positive("min_length", min_length if min_length is not None else 0.1 * L)
    hi = check_positive("max_length", max_length if max_length is not None else 2.0 * L)
    rate = check_positive("growth_rate", growth_rate)
    sig = _sigma_range(sigma_range)

    def segments(s: ca.SX, eta: ca.SX) -> list[Segment]:
        sigma, bp, bm = s[0], s[1], s[2]
        return [
            Segment(0, bp, eta * _direction(sigma), "+"),
            Segment(0, bm, eta * _direction(-sigma), "-"),
        ]

    return Swimmer(
        "growing",
        ("sigma", "b_plus", "b_minus"),
        segments,
        lower=(sig[0], lo, lo),
        upper=(sig[1], hi, hi),
        reference_shape=(pi / 4, L, L),
        c_par=c_par,
        c_perp=c_perp,
        parameters=dict(
            c_par=c_par, c_perp=c_perp, length=L, min_length=lo, max_length=hi, growth_rate=rate, sigma_range=sig
        ),
        length_scale=2 * L,
        max_rate=(None, rate, rate),
        mirror=_two_link_mirror(3, swap=(1, 2)),
    )


def telescopic(
    *,
    c_par: float = 1.0,
    c_perp: float = 2.0,
    length: float = 1.0,
    extension_range: Sequence[float] | None = None,
    sigma_range: Sequence[float] = SIGMA_RANGE,
) -> Swimmer:
    """Telescopic links (paper Sec. 4.4): ``s = (sigma, a_plus, a_minus)``.

    Each link has a fixed outer section ``[0, L]`` (``p = eta e_pm``) and an exposed inner
    section ``[a_hat, 0]`` at ``p = (L + eta - a_hat) e_pm``; new material appears at the
    junction. ``a_hat = -(exposed inner length)`` lies in ``-extension_range`` (default
    exposed length in ``[0.1 L, 1.5 L]``). Reference shape ``s* = (pi/4, -L, -L)``.

    Parameters
    ----------
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    length
        Length ``L`` of each outer section.
    extension_range
        Bounds of the exposed inner length ``-a_hat``; default ``(0.1 L, 1.5 L)``.
    sigma_range
        Bounds ``(lower, upper)`` of the half-angle ``sigma`` between the links (rad).
    """
    L = check_positive("length", length)
    ext = _range("extension_range", extension_range if extension_range is not None else (0.1 * L, 1.5 * L))
    if ext[0] <= 0:
        raise InputError(f"extension_range must be positive (exposed lengths), got {extension_range!r}")
    sig = _sigma_range(sigma_range)

    def segments(s: ca.SX, eta: ca.SX) -> list[Segment]:
        sigma, ap, am = s[0], s[1], s[2]
        ep, em = _direction(sigma), _direction(-sigma)
        return [
            Segment(0, L, eta * ep, "+ outer"),
            Segment(0, L, eta * em, "- outer"),
            Segment(ap, 0, (L + eta - ap) * ep, "+ inner"),
            Segment(am, 0, (L + eta - am) * em, "- inner"),
        ]

    return Swimmer(
        "telescopic",
        ("sigma", "a_plus", "a_minus"),
        segments,
        lower=(sig[0], -ext[1], -ext[1]),
        upper=(sig[1], -ext[0], -ext[0]),
        reference_shape=(pi / 4, -L, -L),
        c_par=c_par,
        c_perp=c_perp,
        parameters=dict(c_par=c_par, c_perp=c_perp, length=L, extension_range=ext, sigma_range=sig),
        length_scale=4 * L,
        mirror=_two_link_mirror(3, swap=(1, 2)),
    )


def scallop(
    *, c_par: float = 1.0, c_perp: float = 2.0, length: float = 1.0, sigma_range: Sequence[float] = SIGMA_RANGE
) -> Swimmer:
    """Purcell's scallop: two rigid links of length ``L`` and one shape variable ``sigma``.

    No periodic gait moves it (the scallop theorem); it is the reference for a negative
    verdict. An open free stroke (``periodic=False``, ``end`` not ``"start"``) does move it.

    Parameters
    ----------
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    length
        Length ``L`` of each link.
    sigma_range
        Bounds ``(lower, upper)`` of the half-angle ``sigma`` between the links (rad).
    """
    L = check_positive("length", length)
    sig = _sigma_range(sigma_range)

    def segments(s: ca.SX, eta: ca.SX) -> list[Segment]:
        return [Segment(0, L, eta * _direction(s[0]), "+"), Segment(0, L, eta * _direction(-s[0]), "-")]

    return Swimmer(
        "scallop",
        ("sigma",),
        segments,
        lower=(sig[0],),
        upper=(sig[1],),
        reference_shape=(pi / 4,),
        c_par=c_par,
        c_perp=c_perp,
        parameters=dict(c_par=c_par, c_perp=c_perp, length=L, sigma_range=sig),
        length_scale=2 * L,
        mirror=(np.eye(1), np.zeros(1)),
    )


def nlink(
    n: int = 4,
    *,
    link_lengths: Sequence[float] | None = None,
    frame_link: int | None = None,
    c_par: float = 1.0,
    c_perp: float = 2.0,
    joint_limit: float = 2 * pi / 3,
    reference_shape: Sequence[float] | None = None,
    name: str = "nlink",
) -> Swimmer:
    """N-link swimmer: ``n`` straight links in a chain, ``n - 1`` joint angles.

    Chain convention: the heading of link ``k + 1`` is that of link ``k`` plus
    ``alpha_{k+1}`` (links counted from 0). The body frame sits at the middle of link
    ``frame_link`` with x along it. Joint angles are bounded by ``|alpha| <= joint_limit``.

    Parameters
    ----------
    n
        Number of links (>= 2).
    link_lengths
        Lengths of the ``n`` links; default all 1.
    frame_link
        0-based index of the link carrying the body frame; default the central link
        ``(n - 1) // 2``.
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    joint_limit
        Bound ``|alpha_k| <= joint_limit`` of every joint angle (rad).
    reference_shape
        The shape ``s*``; default the zig-zag ``alpha_k = (-1)^(k-1) pi/6``.
    name
        Model name of the swimmer.
    """
    return _chain(n, link_lengths, frame_link, c_par, c_perp, joint_limit, reference_shape, name=name,
                  recorded=("n", "link_lengths", "frame_link", "c_par", "c_perp", "joint_limit", "reference_shape"))


def purcell(
    *,
    link_lengths: Sequence[float] = (1.0, 1.0, 1.0),
    c_par: float = 1.0,
    c_perp: float = 2.0,
    joint_limit: float = 2 * pi / 3,
    reference_shape: Sequence[float] | None = None,
) -> Swimmer:
    """Purcell's three-link swimmer: ``s = (alpha_1, alpha_2)``, the two joint angles in
    the chain convention of :func:`nlink`, with the body frame at the middle of the
    central link.

    Parameters
    ----------
    link_lengths
        Lengths of the three links.
    c_par, c_perp
        RFT drag coefficients ``C_par``, ``C_perp`` (paper eq. 3.1).
    joint_limit
        Bound ``|alpha_k| <= joint_limit`` of both joint angles (rad).
    reference_shape
        The shape ``s*``; default ``(pi/6, -pi/6)``.
    """
    return _chain(3, link_lengths, 1, c_par, c_perp, joint_limit, reference_shape, name="purcell",
                  recorded=("link_lengths", "c_par", "c_perp", "joint_limit", "reference_shape"))


def _chain(
    n: int,
    link_lengths: Sequence[float] | None,
    frame_link: int | None,
    c_par: float,
    c_perp: float,
    joint_limit: float,
    reference_shape: Sequence[float] | None,
    *,
    name: str,
    recorded: Sequence[str],
) -> Swimmer:
    """The chain of :func:`nlink`; ``recorded`` names the parameters that rebuild it."""
    n = check_integer("n (number of links)", n, 2)
    check_limit("n", n, "n (number of links)")  # before anything is built: the chain's SX grows with n^2
    lengths = tuple(float_vector(link_lengths, "link_lengths", n, f"{n} positive link lengths")) if link_lengths is not None else (1.0,) * n
    for k, l in enumerate(lengths):
        check_positive(f"link_lengths[{k}]", l)
    f = check_integer("frame_link", (n - 1) // 2 if frame_link is None else frame_link, 0, n - 1)
    lim = _joint_limit(joint_limit)
    if reference_shape is None:
        ref = tuple(pi / 6 * (-1) ** k for k in range(n - 1))
    else:
        ref = tuple(float_vector(reference_shape, "reference_shape", n - 1, f"{n - 1} joint angles (rad)"))

    def segments(s: ca.SX, eta: ca.SX) -> list[Segment]:
        headings: list[Any] = [0] * n
        for k in range(f + 1, n):
            headings[k] = headings[k - 1] + s[k - 1]
        for k in range(f - 1, -1, -1):
            headings[k] = headings[k + 1] - s[k]
        segs: dict[int, Segment] = {}
        lf = lengths[f]
        segs[f] = Segment(-lf / 2, lf / 2, eta * ca.vertcat(1, 0), f"link {f + 1}")
        joint: Any = ca.vertcat(lf / 2, 0)
        for k in range(f + 1, n):  # links ahead of the frame link: eta from their rear joint
            segs[k] = Segment(0, lengths[k], joint + eta * _direction(headings[k]), f"link {k + 1}")
            joint = joint + lengths[k] * _direction(headings[k])
        joint = ca.vertcat(-lf / 2, 0)
        for k in range(f - 1, -1, -1):  # links behind: eta from their front joint, backwards
            segs[k] = Segment(0, lengths[k], joint - eta * _direction(headings[k]), f"link {k + 1}")
            joint = joint - lengths[k] * _direction(headings[k])
        return [segs[k] for k in range(n)]

    everything = dict(
        n=n, link_lengths=lengths, frame_link=f, c_par=c_par, c_perp=c_perp, joint_limit=lim, reference_shape=ref
    )
    return Swimmer(
        name,
        tuple(f"alpha_{k}" for k in range(1, n)),
        segments,
        lower=(-lim,) * (n - 1),
        upper=(lim,) * (n - 1),
        reference_shape=ref,
        c_par=c_par,
        c_perp=c_perp,
        parameters={k: v for k, v in everything.items() if k in recorded},
        length_scale=float(sum(lengths)),
    )


_FACTORIES: dict[str, Callable[..., Swimmer]] = {
    "stretching": stretching,
    "sliding": sliding,
    "growing": growing,
    "telescopic": telescopic,
    "scallop": scallop,
    "purcell": purcell,
    "nlink": nlink,
}


def available() -> tuple[str, ...]:
    """Names of the models in the library (the ``name`` accepted by :func:`create`)."""
    return tuple(_FACTORIES)


def create(name: str, **parameters: Any) -> Swimmer:
    """Build the library model ``name`` with keyword ``parameters``.

    Parameters
    ----------
    name
        One of :func:`available`.
    **parameters
        Keyword arguments of the model's factory (e.g. ``length``, ``c_perp``).

    Raises
    ------
    UnknownNameError
        ``name`` is not a library model, or a parameter is not one of the model's.
    InputError
        A parameter's value is not accepted: lengths and drag coefficients outside
        ``[MIN_SCALE, MAX_SCALE]`` (:mod:`gaitopt.limits`), as in a problem file, and each
        factory's own checks.
    """
    if name not in _FACTORIES:
        raise UnknownNameError(f"unknown model {name!r}; available: {', '.join(_FACTORIES)}")
    factory = _FACTORIES[name]
    import inspect

    accepted = [p for p in inspect.signature(factory).parameters]
    for key in parameters:
        if key not in accepted:
            raise UnknownNameError(f"model {name!r} has no parameter {key!r}; accepted: {', '.join(accepted)}")
    check_model_scales(parameters, ratio=False)  # the ratio as the factories take it: Gait.load rebuilds any saved model
    return factory(**parameters)
