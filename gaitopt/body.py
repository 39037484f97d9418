"""Planar slender bodies made of straight segments, and their Resistive Force Theory model.

A swimmer is declared by its shape variables and a list of :class:`Segment` objects, each
giving a material domain ``[lo(s), hi(s)]`` and the body-frame position ``p(eta, s)`` of
material point ``eta``. From that geometry alone :class:`Swimmer` derives, as CasADi SX
functions of the shape ``s``:

* ``resistance(s)``: the grand resistance matrix R (3 x 3), and the shape coupling V (3 x n),
  so that the body-frame force and torque are ``[Fx, Fy, M] = R xi + V u`` (paper eq. G07_2);
* ``connection(s)``: the local connection ``A = -R^{-1} V``, ``xi = A(s) u``;
* ``metric(s)``: the dissipation metric ``M = W - V^T R^{-1} V``, ``P = u^T M u``.

RFT (paper eq. 3.1): ``f = C_par (v.t) t + C_perp (v.n) n``, with the material velocity
taken at fixed ``eta``: ``v = (vx, vy) + omega J p + (dp/ds) u``. Domains that change with
``s`` (growing, telescopic links) add material without moving it, so they need no
special treatment: only ``dp/ds`` at fixed ``eta`` enters the velocity.
"""

from __future__ import annotations

import reprlib
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable, Hashable, Iterator, Mapping, Sequence, TypeVar

import casadi as ca
import numpy as np

from .errors import InputError, ModelError, ShapeBoundsError

# Two Gauss-Legendre points integrate polynomials of degree <= 3 exactly. On a straight
# segment p is affine in eta, so the tangent and |dp/deta| are constant, the velocity is
# affine in eta, and every integrand (force: degree 1; torque, resistance and power:
# degree 2) is a polynomial of degree <= 2. Two points are therefore exact.
_GAUSS_X = np.array([-1.0, 1.0]) / np.sqrt(3.0)
_GAUSS_W = np.array([1.0, 1.0])

_J = ca.DM([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90 degrees


@dataclass(frozen=True)
class Segment:
    """A straight piece of the body.

    Parameters
    ----------
    lo, hi
        Ends of the material domain ``[lo(s), hi(s)]`` (SX expressions of the shape
        symbol, or numbers).
    position
        Body-frame position ``p(eta, s)`` (2-vector SX expression), affine in ``eta``.
    name
        Label used in plots and error messages.
    """

    lo: Any
    hi: Any
    position: Any
    name: str = ""


SegmentBuilder = Callable[[ca.SX, ca.SX], Sequence[Segment]]
T = TypeVar("T")


def float_vector(values: Any, name: str, size: int, expected: str | None = None) -> np.ndarray:
    """``values`` as a flat float array of ``size`` entries (a row or column is flattened).

    Parameters
    ----------
    values
        The numbers.
    name
        How the message names them.
    size
        The number of entries.
    expected
        What is accepted, for the message (default ``"<size> numbers"``).

    Raises
    ------
    InputError
        Not real numbers (:func:`real_array`), or not ``size`` of them.
    """
    arr = real_array(name, values, expected or f"{size} numbers").reshape(-1)
    if arr.size != size:
        if expected:
            raise InputError(f"{name} must be {expected}, got {reprlib.repr(values)}")
        raise InputError(f"{name} must have {size} entries, got {arr.size}: {values!r}")
    return arr


class Swimmer:
    """A planar RFT swimmer built from straight segments.

    Parameters
    ----------
    name
        Model name (``"stretching"``, ``"purcell"``, ... or a user's own).
    shape_names
        Names of the shape variables ``s``, in order.
    segments
        ``segments(s, eta)`` returns the list of :class:`Segment` for the shape symbol
        ``s`` (SX, n x 1) and the material-coordinate symbol ``eta`` (SX scalar).
    lower, upper
        Box bounds of the admissible shapes.
    reference_shape
        The shape ``s*`` used by the controllability analysis and as default gait start.
    c_par, c_perp
        RFT drag coefficients (paper eq. 3.1). Defaults: the slender limit 1 and 2.
    parameters
        The keyword arguments that rebuild this swimmer with ``gaitopt.models.create``.
    length_scale
        A characteristic body length, used to compare translations with rotations.
    max_rate
        Default rate bound per shape variable (``None`` where unbounded), used by the
        planner where the model itself needs one (growing links).
    mirror
        ``(P, c)`` when reflecting the body across its x-axis maps shape ``s`` to
        ``P s + c`` (the two-link models), else ``None``.
    """

    def __init__(
        self,
        name: str,
        shape_names: Sequence[str],
        segments: SegmentBuilder,
        *,
        lower: Sequence[float],
        upper: Sequence[float],
        reference_shape: Sequence[float],
        c_par: float = 1.0,
        c_perp: float = 2.0,
        parameters: Mapping[str, Any] | None = None,
        length_scale: float = 1.0,
        max_rate: Sequence[float | None] | None = None,
        mirror: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        names = tuple(str(n) for n in shape_names)
        n = len(names)
        if n < 1 or len(set(names)) != n:
            raise InputError(f"shape_names must be distinct and non-empty, got {names!r}")
        check_positive("c_par", c_par)
        check_positive("c_perp", c_perp)
        check_positive("length_scale", length_scale)
        lo = float_vector(lower, "lower", n)
        hi = float_vector(upper, "upper", n)
        ref = float_vector(reference_shape, "reference_shape", n)
        for i, nm in enumerate(names):
            if not (np.isfinite(lo[i]) and np.isfinite(hi[i]) and lo[i] < hi[i]):
                raise InputError(f"bounds of {nm} must be finite with lower < upper, got [{lo[i]}, {hi[i]}]")
            if not (lo[i] < ref[i] < hi[i]):
                raise InputError(
                    f"bounds [{lo[i]:g}, {hi[i]:g}] of {nm} exclude the reference shape {nm} = {ref[i]:g}"
                )
        rates: tuple[float | None, ...] = (None,) * n
        if max_rate is not None:
            if len(max_rate) != n:
                raise InputError(f"max_rate must have {n} entries, got {len(max_rate)}")
            rates = tuple(None if r is None else float(r) for r in max_rate)
            for nm, r in zip(names, rates):
                if r is not None:
                    check_positive(f"max_rate of {nm}", r)

        self.name = str(name)
        self.shape_names = names
        self.n_shape = n
        self.lower = frozen_array(lo)
        self.upper = frozen_array(hi)
        self.reference_shape = frozen_array(ref)
        self.c_par = float(c_par)
        self.c_perp = float(c_perp)
        self.parameters: Mapping[str, Any] = MappingProxyType(dict(parameters or {}))
        self.length_scale = float(length_scale)
        self.max_rate = rates
        self.mirror = None if mirror is None else (frozen_array(np.asarray(mirror[0], float)), frozen_array(np.asarray(mirror[1], float)))
        # Objects built once per swimmer by other modules (brackets, integrators): see cached().
        self._cache: dict[Hashable, Any] = {}

        self.shape_symbol = ca.SX.sym("s", n)
        eta = ca.SX.sym("eta")
        segs = list(segments(self.shape_symbol, eta))
        if not segs:
            raise ModelError(f"swimmer {name!r} has no segments")
        self._segment_functions = [self._segment_function(seg, eta, k) for k, seg in enumerate(segs)]
        self.segment_names = tuple(seg.name or f"segment {k}" for k, seg in enumerate(segs))
        R, V, W = self._rft_matrices(segs, eta)
        xi, u = ca.SX.sym("xi", 3), ca.SX.sym("u", n)
        force, power = self._force_and_power(segs, eta, xi, u)
        A = -ca.solve(R, V)
        M = W + ca.mtimes(V.T, A)  # W - V^T R^{-1} V, the Schur complement: power with xi eliminated
        s = self.shape_symbol
        self.resistance_function = ca.Function("resistance", [s], [R, V], ["s"], ["R", "V"])
        # R, V and W = int (dp/ds)^T K (dp/ds) dl: the power is [xi; u]^T [[R, V], [V^T, W]] [xi; u]
        self.rft_function = ca.Function("rft", [s], [R, V, W], ["s"], ["R", "V", "W"])
        # The same force R xi + V u and power [xi; u]^T [[R, V], [V^T, W]] [xi; u], summed
        # point by point without forming the matrices: half the operations, and its
        # second derivatives (the planner's Hessian) are cheaper still.
        self.force_power_function = ca.Function("force_power", [s, xi, u], [force, power], ["s", "xi", "u"], ["force", "power"])
        self.connection_function = ca.Function("connection", [s], [A], ["s"], ["A"])
        self.metric_function = ca.Function("metric", [s], [M], ["s"], ["M"])
        self.connection_expression = A
        self.metric_expression = M
        self._check_physical()

    # ------------------------------------------------------------------ building
    def _segment_function(self, seg: Segment, eta: ca.SX, k: int) -> ca.Function:
        p = ca.SX(seg.position)
        if p.shape != (2, 1):
            raise ModelError(f"segment {k} of {self.name!r}: position must be a 2-vector, got shape {p.shape}")
        if not ca.jacobian(ca.jacobian(p, eta), eta).is_zero():
            raise ModelError(
                f"segment {k} of {self.name!r} is not straight: position must be affine in eta"
            )
        return ca.Function(f"segment_{k}", [self.shape_symbol, eta], [p, ca.SX(seg.lo), ca.SX(seg.hi)])

    def _quadrature(self, segs: Sequence[Segment], eta: ca.SX) -> Iterator[tuple[ca.SX, ca.SX, ca.SX, ca.SX]]:
        """At each Gauss point of each segment: line element dl, unit tangent t, position p
        and dp/ds (velocity per unit shape rate), as SX expressions of the shape."""
        s = self.shape_symbol
        for seg in segs:
            p = ca.SX(seg.position)
            lo, hi = ca.SX(seg.lo), ca.SX(seg.hi)
            dp_deta = ca.jacobian(p, eta)
            dp_ds = ca.jacobian(p, s)
            speed = ca.norm_2(dp_deta)
            t = dp_deta / speed
            for x, w in zip(_GAUSS_X, _GAUSS_W):
                eta_q = lo + (hi - lo) * (x + 1) / 2
                dl = w * (hi - lo) / 2 * ca.substitute(speed, eta, eta_q)
                yield dl, ca.substitute(t, eta, eta_q), ca.substitute(p, eta, eta_q), ca.substitute(dp_ds, eta, eta_q)

    def _rft_matrices(self, segs: Sequence[Segment], eta: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        n = self.n_shape
        R = ca.SX.zeros(3, 3)
        V = ca.SX.zeros(3, n)
        W = ca.SX.zeros(n, n)
        for dl, t, pq, Bu in self._quadrature(segs, eta):
            nrm = ca.mtimes(_J, t)
            Kq = self.c_par * ca.mtimes(t, t.T) + self.c_perp * ca.mtimes(nrm, nrm.T)
            Bxi = ca.horzcat(ca.DM.eye(2), ca.mtimes(_J, pq))  # velocity per unit xi
            R += dl * ca.mtimes([Bxi.T, Kq, Bxi])
            V += dl * ca.mtimes([Bxi.T, Kq, Bu])
            W += dl * ca.mtimes([Bu.T, Kq, Bu])
        return R, V, W

    def _force_and_power(self, segs: Sequence[Segment], eta: ca.SX, xi: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX]:
        force, power = ca.SX.zeros(3), ca.SX(0)
        for dl, tq, pq, Bu in self._quadrature(segs, eta):
            vel = xi[:2] + xi[2] * ca.mtimes(_J, pq) + ca.mtimes(Bu, u)
            along, across = ca.dot(tq, vel), tq[0] * vel[1] - tq[1] * vel[0]
            f = self.c_par * along * tq + self.c_perp * across * ca.mtimes(_J, tq)  # K v, eq. 3.1
            force += dl * ca.vertcat(f[0], f[1], pq[0] * f[1] - pq[1] * f[0])
            power += dl * ca.dot(vel, f)
        return force, power

    def _check_physical(self) -> None:
        R, _ = self.resistance_function(self.reference_shape)
        R = np.asarray(R)  # issue 16: an overflowing model is a ModelError, not a LinAlgError
        finite = np.all(np.isfinite(R)) and np.all(np.isfinite(self.metric(self.reference_shape, check_bounds=False)))
        if not finite:
            scalars = {"c_par": self.c_par, "c_perp": self.c_perp, **{k: v for k, v in self.parameters.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}}
            shown = ", ".join(f"{k}={float(v):g}" for k, v in scalars.items())
            raise ModelError(
                f"the resistance matrix of {self.name!r} at the reference shape overflows ({shown}): give drag "
                "coefficients and lengths whose products stay finite, e.g. of order 1 (a gait depends on c_perp / c_par only)"
            )
        eig = np.linalg.eigvalsh(R)
        if not np.all(np.isfinite(eig)) or eig.min() <= 0:
            raise ModelError(
                f"the resistance matrix of {self.name!r} at the reference shape is not positive "
                f"definite (eigenvalues {eig}); check that every segment has hi > lo"
            )

    # ------------------------------------------------------------------ validation
    def validate_shape(self, s: Any, *, check_bounds: bool = True, name: str = "shape") -> np.ndarray:
        """Return ``s`` as a float array after checking its length, finiteness and bounds.

        Parameters
        ----------
        s
            The shape, ``n`` numbers.
        check_bounds
            Whether an entry outside ``[lower, upper]`` is an error.
        name
            How ``s`` is named in error messages.

        Raises
        ------
        InputError
            Wrong length or a non-finite entry.
        ShapeBoundsError
            An entry outside ``[lower, upper]`` (unless ``check_bounds=False``).
        """
        arr = float_vector(s, name, self.n_shape)
        for i, nm in enumerate(self.shape_names):
            if not np.isfinite(arr[i]):
                raise InputError(f"{name}: {nm} = {arr[i]} is not finite")
        if check_bounds:
            tol = 1e-9 * (1 + np.abs(self.upper - self.lower))
            for i, nm in enumerate(self.shape_names):
                if not (self.lower[i] - tol[i] <= arr[i] <= self.upper[i] + tol[i]):
                    raise ShapeBoundsError(
                        f"{name}: {nm} = {arr[i]:g} is outside the bounds "
                        f"[{self.lower[i]:g}, {self.upper[i]:g}] of model {self.name!r} "
                        "(the model is valid inside them only; the API's check_bounds=False evaluates anyway)"
                        + degrees_hint(arr[i], self.lower[i], self.upper[i], nm)
                    )
        return arr

    @property
    def segment_functions(self) -> tuple[ca.Function, ...]:
        """The body's geometry: per segment, the CasADi Function ``(s, eta) -> (p, lo(s), hi(s))``
        of the body-frame position ``p(eta, s)`` of material point ``eta`` and the segment's
        material domain ``[lo(s), hi(s)]`` (what RFT, the Stokes model and the figures share)."""
        return tuple(self._segment_functions)

    @property
    def pose_scale(self) -> np.ndarray:
        """Weights ``diag(1/l, 1/l, 1)`` that make pose coordinates (x, y, theta) dimensionless (l = ``length_scale``)."""
        return np.array([1 / self.length_scale, 1 / self.length_scale, 1.0])

    def index(self, variable: int | str) -> int:
        """Index of a shape variable given by name or index.

        Parameters
        ----------
        variable
            A name in ``shape_names`` or an index ``0..n-1`` (not a bool).
        """
        from .errors import UnknownNameError

        if isinstance(variable, (bool, np.bool_)):
            raise InputError(f"a shape variable is a name or an index, got {variable!r}")
        if isinstance(variable, (int, np.integer)):
            if not 0 <= int(variable) < self.n_shape:
                raise InputError(
                    f"shape index {variable} is out of range 0..{self.n_shape - 1} for model {self.name!r}"
                )
            return int(variable)
        if isinstance(variable, str):
            if variable not in self.shape_names:
                raise UnknownNameError(
                    f"unknown shape variable {variable!r} of model {self.name!r}; "
                    f"accepted: {', '.join(self.shape_names)}"
                )
            return self.shape_names.index(variable)
        raise InputError(f"a shape variable is a name or an index, got {variable!r}")

    # ------------------------------------------------------------------ numeric API
    def resistance(self, s: Any, *, check_bounds: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Grand resistance matrix R (3 x 3) and shape coupling V (3 x n) at shape ``s``.

        Parameters
        ----------
        s
            The shape.
        check_bounds
            Whether a shape outside ``[lower, upper]`` is an error.
        """
        R, V = self.resistance_function(self.validate_shape(s, check_bounds=check_bounds))
        return np.asarray(R), np.asarray(V)

    def connection(self, s: Any, *, check_bounds: bool = True) -> np.ndarray:
        """Local connection A(s) (3 x n): body velocity ``xi = A(s) u``.

        Parameters
        ----------
        s
            The shape.
        check_bounds
            Whether a shape outside ``[lower, upper]`` is an error.
        """
        return np.asarray(self.connection_function(self.validate_shape(s, check_bounds=check_bounds)))

    def connections(self, shapes: Any) -> np.ndarray:
        """A(s) at many shapes at once (no bounds check): ``shapes`` (m, n) -> (m, 3, n).

        Parameters
        ----------
        shapes
            ``m`` shapes, one per row.
        """
        S = np.atleast_2d(np.asarray(shapes, dtype=float))
        m = S.shape[0]
        out = np.asarray(self.connection_function.map(m)(S.T))  # 3 x (n m), block c = A(s_c)
        return out.T.reshape(m, self.n_shape, 3).transpose(0, 2, 1)

    def metric(self, s: Any, *, check_bounds: bool = True) -> np.ndarray:
        """Dissipation metric M(s) (n x n): power ``P = u^T M(s) u``.

        Parameters
        ----------
        s
            The shape.
        check_bounds
            Whether a shape outside ``[lower, upper]`` is an error.
        """
        return np.asarray(self.metric_function(self.validate_shape(s, check_bounds=check_bounds)))

    def body_points(
        self, s: Any, pose: Sequence[float] = (0.0, 0.0, 0.0), samples: int = 2, *, check_bounds: bool = True
    ) -> list[np.ndarray]:
        """Lab-frame polylines of each segment (``samples`` x 2 arrays), for drawing.

        Parameters
        ----------
        s
            The shape.
        pose
            The pose ``g = (x, y, theta)`` of the body frame.
        samples
            Points per segment (>= 2; the segments are straight, so 2 draw them exactly).
        check_bounds
            Whether a shape outside ``[lower, upper]`` is an error.
        """
        s = self.validate_shape(s, check_bounds=check_bounds)
        g = float_vector(pose, "pose", 3)
        if int(samples) < 2:
            raise InputError(f"samples must be >= 2, got {samples}")
        c, sn = np.cos(g[2]), np.sin(g[2])
        rot = np.array([[c, -sn], [sn, c]])
        lines = []
        for f in self._segment_functions:
            _, lo, hi = f(s, 0.0)
            etas = np.linspace(float(lo), float(hi), int(samples))
            pts = np.hstack([np.asarray(f(s, e)[0]) for e in etas]).T
            lines.append(pts @ rot.T + g[:2])
        return lines

    def cached(self, key: Hashable, build: Callable[[], T]) -> T:
        """The object stored under ``key``, built by ``build()`` on first use.

        Symbolic brackets and integrators depend only on the model, so they are built once
        per swimmer and kept with it.

        Parameters
        ----------
        key
            A hashable name of the object, e.g. ``("field", word)``; callers prefix keys
            with their own tag so that different modules never share one.
        build
            Called without arguments, once, to make the object.
        """
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    def __repr__(self) -> str:
        return f"<Swimmer {self.name} shape=({', '.join(self.shape_names)})>"


def check_positive(name: str, value: Any) -> float:
    """Return ``value`` as a float after checking that it is finite and > 0.

    Parameters
    ----------
    name
        How the value is named in the error message.
    value
        The value to check.
    """
    if isinstance(value, _NOT_REAL) or (isinstance(value, np.ndarray) and value.dtype.kind in "bcUS"):  # float() would take them
        raise InputError(f"{name} must be a positive number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a positive number, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise InputError(f"{name} must be a positive finite number, got {value!r}")
    return v


def shape_unit(name: str) -> str:
    """Unit of a shape variable: ``rad`` for angles (``sigma``, ``alpha_k``), ``length`` otherwise.

    Parameters
    ----------
    name
        The shape variable's name.
    """
    return "rad" if name.startswith(("sigma", "alpha")) else "length"


def degrees_hint(value: float, lower: float, upper: float, name: str | None = None, *, open_interval: bool = False) -> str:
    """The end of a bounds message for an angle that is outside ``[lower, upper]`` in radians
    but inside in degrees (the commonest slip with angles), else ``""``.

    Parameters
    ----------
    value
        The offending value.
    lower, upper
        The bounds it was checked against.
    name
        The shape variable it is a value of (no hint unless :func:`shape_unit` says an angle),
        or ``None`` for an angle by construction (e.g. a model's ``joint_limit``).
    open_interval
        The bounds themselves are excluded.
    """
    if name is not None and shape_unit(name) != "rad":
        return ""
    radians = float(np.radians(value))
    inside = lower < radians < upper if open_interval else lower <= radians <= upper
    if abs(value) > 2 * np.pi and inside:
        return f"; if that is in degrees: angles are in radians, and {value:g} degrees is {radians:.6g}, which is inside"
    return ""


def check_integer(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int after checking that it is an integer (not a bool) in range.

    Parameters
    ----------
    name
        How the value is named in the error message.
    value
        The value to check: a Python or numpy integer.
    minimum, maximum
        Accepted range ``minimum <= value <= maximum`` (no upper limit when ``maximum`` is
        ``None``).

    Raises
    ------
    InputError
        ``"<name> must be an integer >= <minimum>, got <value>"`` (or ``in <minimum>..<maximum>``).
    """
    accepted = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or value < minimum
        or (maximum is not None and value > maximum)
    ):
        raise InputError(f"{name} must be an integer {accepted}, got {value!r}")
    return int(value)


def real_array(name: str, value: Any, expected: str) -> np.ndarray:
    """Return ``value`` as a float array, refusing what numpy would convert silently or fail on.

    Strings, booleans (alone or among numbers, which numpy upcasts), complex numbers (numpy
    would drop the imaginary part with a warning), dates and ragged nestings are refused;
    real numbers of any type (numpy's, ``Fraction``, ``Decimal``) are converted. Shape and
    finiteness are the caller's.

    Parameters
    ----------
    name
        How the value is named in the error message.
    value
        The value to convert.
    expected
        What is accepted, for the message (e.g. ``"3 weights on (x, y, theta)"``).

    Raises
    ------
    InputError
        ``"<name> must be <expected>, got <value>"``.
    """
    try:
        raw = np.asarray(value)  # ValueError for a ragged nesting
        # kinds: b bool, c complex, U/S strings, M/m dates and durations, V raw bytes
        ok = raw.dtype.kind not in "bcUSMmV" and not any(isinstance(x, _NOT_REAL) for x in _leaves(value, raw))
        if ok:
            return np.asarray(raw, dtype=float)
    except (TypeError, ValueError, ArithmeticError):
        pass
    raise InputError(f"{name} must be {expected}, got {reprlib.repr(value)}")


_NOT_REAL = (bool, np.bool_, str, bytes, complex, np.complexfloating)


def _leaves(value: Any, raw: np.ndarray) -> Iterator[Any]:
    """The scalars of a nesting of lists and tuples (numpy upcasts a bool among numbers), or of an object array."""
    if raw.dtype.kind == "O":
        yield from raw.ravel().tolist()
    elif isinstance(value, (list, tuple)):
        for item in value:
            if isinstance(item, (list, tuple)):
                yield from _leaves(item, raw)
            else:
                yield item


def frozen_array(a: Any) -> np.ndarray:
    """A read-only float copy of ``a`` (the arrays of immutable results and models)."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a
