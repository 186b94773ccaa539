"""The results of the exact feasible-set computation (:mod:`armangle.arm.feasible`):
:class:`FeasibleBatch`, the arrays of a batch of poses and all 8 GCs,
:class:`FeasibleArmAngles`, the set of one pose and GC with its per-joint sets, and
:class:`FeasibleSets`, the eight sets of one pose as a lazy mapping."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._validation import check_arm_angle
from armangle.arm.configurations import GC, GC4_INDEX, GCS, gc_index, gc_label
from armangle.arm.intervals import IntervalSet, member
from armangle.exceptions import InvalidArgumentError, ShapeError

#: Fixed leading entries of the two flat arrays of ``armangle._core.feasible_flat``.
FLAT_FIXED, INT_FIXED = int(_core.FLAT_FIXED), int(_core.INT_FIXED)

__all__ = ["FeasibleArmAngles", "FeasibleBatch", "FeasibleSets", "batch_from_flat", "select_flat"]


class FeasibleBatch(NamedTuple):
    """Feasible arm angles of a batch of poses, all 8 GCs (order of ``armangle.GCS``).

    Interval arrays are NaN-padded along the interval axis. The per-joint sets are
    kept in raw form (sorted boundary candidates and piece flags) and expanded by
    :meth:`select`, which is what a caller inspecting one pose needs.

    Attributes:
        intervals: Total feasible set per GC [rad], shape (..., 8, K, 2).
        count: Number of intervals, shape (..., 8).
        binding: 1-based joint whose limit makes each endpoint, 0 where the endpoint
            is +-pi (the set continues through the wrap), shape (..., 8, K, 2).
        status: :class:`armangle.IKStatus` per pose, shape (...).
        theta4_ok: Whether the elbow angle of each GC is within its limits, (..., 8).
        joint_roots: Sorted boundary candidates per GC4 and psi-dependent joint
            [rad], padded with pi, shape (..., 2, 6, 8).
        joint_ok_bits: Bit p set when piece p (between consecutive candidates,
            from -pi) is within the limits, for sign +1 / -1 of the joint's GC
            entry, shape (..., 2, 2, 6).
        singular: Algorithmic singular points per GC4 [rad]: where theta_2 is 0, where
            it is pi, where theta_6 is 0, where it is pi (NaN where none), shape
            (..., 2, 4). There a GC and its sign twin (GC2 or GC6 flipped) meet with
            continuous joints; each such point is a member of both when some split of
            the joint sum (difference) lies within the limits.
        degenerate: Per GC4 and side (shoulder, wrist): 1 (2) where theta_2 (theta_6) is 0
            (pi) at every arm angle (the elbow stretched or folded on the joint-1 axis, or
            the tool axis along a stretched forearm), else 0, shape (..., 2, 2).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> batch = armangle.feasible_arm_angles_batch(arm, pose[None])
        >>> print(type(batch).__name__, batch.intervals.shape[:2])
        FeasibleBatch (1, 8)
    """

    intervals: NDArray[np.float64]
    count: NDArray[np.int64]  # type: ignore[assignment]  # the field shadows tuple.count by design
    binding: NDArray[np.int64]
    status: NDArray[np.int8]
    theta4_ok: NDArray[np.bool_]
    joint_roots: NDArray[np.float64]
    joint_ok_bits: NDArray[np.int64]
    singular: NDArray[np.float64]
    degenerate: NDArray[np.int8]

    @property
    def measure(self) -> NDArray[np.float64]:
        """Total length of each feasible set [rad], shape (..., 8)."""
        return np.nansum(self.intervals[..., 1] - self.intervals[..., 0], axis=-1)

    def contains(self, arm_angle: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Membership of psi [rad] (shape broadcastable to (..., 8): the batch's shape
        and its GC axis) in each GC's set.

        Raises:
            ShapeError: psi does not broadcast to (..., 8).
            InvalidArgumentError, NonFiniteInputError: psi is not real finite numbers.
        """
        psi = check_arm_angle(arm_angle)
        target = self.count.shape
        try:
            if np.broadcast_shapes(psi.shape, target) != target:
                raise ValueError
        except ValueError:
            raise ShapeError("arm_angle", psi.shape,
                             f"broadcastable to the batch's {target} (..., 8 GCs)") from None
        return member(self.intervals, psi, tol)

    def joint_sets(self, index: tuple[int, ...] | int, gc: GC | str) -> tuple[IntervalSet, ...]:
        """The seven per-joint feasible sets of one pose and GC."""
        idx = self._pose_index(index)
        k = gc_index(gc)
        i4 = GC4_INDEX[k]
        ok4 = bool(self.theta4_ok[idx][k])
        return _joint_sets(self.joint_roots[idx][i4], self.joint_ok_bits[idx][i4], ok4, GCS[k])

    def select(self, index: tuple[int, ...] | int = (),
               gc: GC | str = (1, 1, 1)) -> FeasibleArmAngles:
        """The :class:`FeasibleArmAngles` of one pose of the batch and one GC.

        Raises:
            InvalidArgumentError: ``index`` does not name one pose of the batch, or
                ``gc`` is no GC.
        """
        idx = self._pose_index(index)
        k = gc_index(gc)
        return self._select(idx, k)

    def _pose_index(self, index: tuple[int, ...] | int) -> tuple[int, ...]:
        """``index`` as a tuple of ints that names one pose of the batch, or raise."""
        idx = index if isinstance(index, tuple) else (index,)
        batch = self.status.shape
        ok = len(idx) == len(batch) and all(
            isinstance(i, (int, np.integer)) and -n <= i < n for i, n in zip(idx, batch, strict=True))
        if not ok:
            raise InvalidArgumentError("index", index,
                                       f"one pose of the batch of shape {batch} (a tuple of ints)")
        return tuple(int(i) for i in idx)

    def _select(self, idx: tuple[int, ...], k: int, copy: bool = True) -> FeasibleArmAngles:
        """select() for GC index k; ``copy=False`` takes read-only views of the batch's
        arrays instead of copies (for a batch that no caller holds)."""
        at = idx + (k,)
        n = int(self.count[at])
        i4 = GC4_INDEX[k]
        roots, bits = self.joint_roots[idx][i4], self.joint_ok_bits[idx][i4]
        iv, binding = self.intervals[at][:n], self.binding[at][:n]
        if copy:
            roots, bits, iv, binding = roots.copy(), bits.copy(), iv.copy(), binding.copy()
        iv.setflags(write=False)
        source = (roots, bits, bool(self.theta4_ok[at]))
        return FeasibleArmAngles._build(iv, _NO_POINTS, GCS[k], source, binding)


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


_NO_POINTS = _frozen(np.empty(0))
_EMPTY_SET = IntervalSet.from_sorted(_frozen(np.empty((0, 2))), _NO_POINTS)
_FULL_SET = IntervalSet.from_sorted(_frozen(np.array([[-np.pi, np.pi]])), _NO_POINTS)


def _joint_sets(roots: NDArray[np.float64], bits: NDArray[np.int64], theta4_ok: bool,
                gc: GC) -> tuple[IntervalSet, ...]:
    """The seven per-joint sets of one GC from its GC4's boundaries (6, 8) and piece
    bits (2, 6): the pieces whose bit is set, touching ones merged (as IntervalSet
    would), built without IntervalSet's checks."""
    g2, _, g6 = gc
    out: list[IntervalSet] = []
    for j in range(6):
        sign = g2 if j < 3 else g6
        mask = int(bits[0 if sign > 0 else 1, j])
        edges = [-np.pi, *roots[j].tolist(), np.pi]
        pieces: list[list[float]] = []
        for p in range(len(edges) - 1):
            lo, hi = edges[p], edges[p + 1]
            if mask >> p & 1 and hi > lo:
                if pieces and lo <= pieces[-1][1]:
                    pieces[-1][1] = max(pieces[-1][1], hi)
                else:
                    pieces.append([lo, hi])
        out.append(IntervalSet.from_sorted(_frozen(np.array(pieces)), _NO_POINTS) if pieces else _EMPTY_SET)
    elbow = _FULL_SET if theta4_ok else _EMPTY_SET
    return tuple(out[:3]) + (elbow,) + tuple(out[3:])


class FeasibleArmAngles(IntervalSet):
    """The feasible arm angles of one pose and one GC: an :class:`IntervalSet` with
    the per-joint sets and the joints that bind.

    Attributes:
        gc: The global configuration (GC2, GC4, GC6).
        per_joint: Seven IntervalSets, the psi for which joint i alone is in limits
            (theta_4 does not depend on psi: its set is full or empty).
        binding: Shape (k, 2): the 1-based joint whose limit makes each endpoint
            (0: the endpoint is +-pi and the set continues through the wrap).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> fs = armangle.feasible_arm_angles(arm, pose, (1, 1, 1))
        >>> print(type(fs).__name__, fs.gc, f'{fs.measure:.4f}', fs.blocking_joints())
        FeasibleArmAngles (1, 1, 1) 3.7472 ()
    """

    __slots__ = ("gc", "binding", "_per_joint", "_joint_source")

    gc: GC
    binding: NDArray[np.int64]
    _per_joint: tuple[IntervalSet, ...] | None
    _joint_source: tuple[NDArray[np.float64], NDArray[np.int64], bool]

    @classmethod
    def _build(cls, iv: NDArray[np.float64], ex: NDArray[np.float64], gc: GC,
               joint_source: tuple[NDArray[np.float64], NDArray[np.int64], bool],
               binding: NDArray[np.int64]) -> FeasibleArmAngles:
        """From trusted arrays; ``joint_source`` (boundaries (6, 8), piece bits (2, 6),
        theta_4 within limits) builds :attr:`per_joint` when it is first read."""
        obj = cls.from_sorted(iv, ex)
        obj.gc = gc
        obj.binding = binding
        obj._per_joint = None
        obj._joint_source = joint_source
        return obj

    @property
    def per_joint(self) -> tuple[IntervalSet, ...]:
        """Seven IntervalSets, the psi for which joint i alone is in limits."""
        if self._per_joint is None:
            self._per_joint = _joint_sets(*self._joint_source, self.gc)
        return self._per_joint

    def blocking_joints(self) -> tuple[int, ...]:
        """1-based joints whose own set is empty, or, when each is non-empty but
        their intersection is, every joint whose set is not the full circle."""
        empty = tuple(j + 1 for j, s in enumerate(self.per_joint) if s.is_empty)
        if empty or not self.is_empty:
            return empty
        return tuple(j + 1 for j, s in enumerate(self.per_joint) if not s.is_full)

    def __repr__(self) -> str:
        gc = gc_label(self.gc)
        base = IntervalSet.__repr__(self)
        return base.replace(type(self).__name__ + "(", f"{type(self).__name__}(gc {gc}, ", 1)


def batch_from_flat(f: NDArray[np.float64], n: NDArray[np.int64]) -> FeasibleBatch:
    """The one-pose :class:`FeasibleBatch` (batch shape ()) of the two flat arrays of
    ``armangle._core.feasible_flat``, its arrays views of them (the status,
    theta4_ok and degenerate arrays in their own dtypes)."""
    k = int(n[1])
    return FeasibleBatch(
        f[FLAT_FIXED:].reshape(8, k, 2), n[2:10], n[INT_FIXED:].reshape(8, k, 2),
        np.array(n[0], dtype=np.int8), n[10:18].astype(np.bool_), f[:96].reshape(2, 6, 8),
        n[18:42].reshape(2, 2, 6), f[96:104].reshape(2, 4), n[42:46].astype(np.int8).reshape(2, 2))


def select_flat(f: NDArray[np.float64], n: NDArray[np.int64], k: int) -> FeasibleArmAngles:
    """The :class:`FeasibleArmAngles` of GC index k from the two flat arrays of
    ``armangle._core.feasible_flat`` (read-only views of them): what
    ``batch_from_flat(f, n).select((), GCS[k])`` gives, with no batch built."""
    width = 2 * int(n[1])
    c = int(n[2 + k])
    i4 = GC4_INDEX[k]
    iv = f[FLAT_FIXED + k * width:FLAT_FIXED + k * width + 2 * c].reshape(c, 2)
    iv.setflags(write=False)
    binding = n[INT_FIXED + k * width:INT_FIXED + k * width + 2 * c].reshape(c, 2)
    roots, bits = f[48 * i4:48 * i4 + 48].reshape(6, 8), n[18 + 12 * i4:30 + 12 * i4].reshape(2, 6)
    source = (roots, bits, bool(n[10 + k]))
    return FeasibleArmAngles._build(iv, _NO_POINTS, GCS[k], source, binding)


class FeasibleSets(Mapping[GC, FeasibleArmAngles]):
    """The feasible arm angles of one pose for all 8 GCs: a read-only mapping from GC
    (a tuple, or its text such as "+-+") to :class:`FeasibleArmAngles`, iterated in the
    order of ``armangle.GCS``. Each set is built when it is first looked up; the arrays
    of all eight are at hand without building any.

    Args:
        batch: A one-pose :class:`FeasibleBatch` (batch shape ()), or None with ``flat``.
        flat: The two flat arrays of ``armangle._core.feasible_flat`` instead.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> sets = armangle.feasible_arm_angles_all(arm, pose)
        >>> print(type(sets).__name__, list(sets)[:2])
        FeasibleSets [(1, 1, 1), (1, 1, -1)]
    """

    __slots__ = ("_batch", "_flat", "_built")

    def __init__(self, batch: FeasibleBatch | None = None,
                 flat: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None) -> None:
        if (batch is None) == (flat is None):
            raise InvalidArgumentError("batch", batch, "one of a one-pose FeasibleBatch or flat arrays")
        if batch is not None and batch.status.shape != ():
            raise ShapeError("batch", batch.status.shape, "() (one pose)")
        self._batch, self._flat = batch, flat
        self._built: dict[int, FeasibleArmAngles] = {}

    @property
    def batch(self) -> FeasibleBatch:
        """The sets as a one-pose :class:`FeasibleBatch` (batch shape ())."""
        if self._batch is None:
            assert self._flat is not None
            self._batch = batch_from_flat(*self._flat)
        return self._batch

    def __getitem__(self, gc: GC | str) -> FeasibleArmAngles:
        try:
            k = gc_index(gc)
        except InvalidArgumentError:
            raise KeyError(gc) from None
        fs = self._built.get(k)
        if fs is None:
            flat = self._flat
            fs = select_flat(*flat, k) if flat is not None else self.batch._select((), k, copy=False)
            self._built[k] = fs
        return fs

    def __contains__(self, gc: object) -> bool:
        try:
            gc_index(gc)  # type: ignore[arg-type]  # anything else is simply not a key
        except (InvalidArgumentError, TypeError, ValueError):
            return False
        return True

    def __iter__(self) -> Iterator[GC]:
        return iter(GCS)

    def __len__(self) -> int:
        return len(GCS)

    @property
    def intervals(self) -> NDArray[np.float64]:
        """Each GC's intervals [rad], NaN-padded, shape (8, K, 2)."""
        return self.batch.intervals

    @property
    def count(self) -> NDArray[np.int64]:
        """Number of intervals per GC, isolated members included, shape (8,)."""
        return self._flat[1][2:10] if self._flat is not None else self.batch.count

    @property
    def measure(self) -> NDArray[np.float64]:
        """Total length of each GC's set [rad], shape (8,)."""
        return self.batch.measure

    @property
    def feasible(self) -> tuple[GC, ...]:
        """The GCs with a non-empty set, in the order of ``armangle.GCS``."""
        return tuple(g for g, c in zip(GCS, self.count.tolist(), strict=True) if c > 0)

    def __repr__(self) -> str:
        parts = ", ".join(f"{gc_label(g)}: {self[g]!r}" for g in GCS)
        return f"FeasibleSets({{{parts}}})"
