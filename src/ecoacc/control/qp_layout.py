"""A QP's layout declared once: named blocks of variables and of constraint rows.

A model predictive controller written as one sparse QP ``min 1/2 z'Pz + q'z s.t. l <= Az <= u``
has many kinds of variables (states, inputs, slacks) and of constraints (dynamics, bounds,
terminal sets). Hand-kept offsets (``self.r_tl = r; r += N``) must then be mirrored exactly
wherever the vectors are filled. Here each block is declared once, by name and size, in the
order that fixes its offset; the code that builds ``A``, ``P`` and fills ``l``, ``u``, ``q``
refers to blocks by name, so adding a constraint is one declaration and the lines that use it.

:class:`SparseTriplets` collects the entries of ``A`` block-wise; entries tagged at build time
can be updated in place later (their positions in the CSC data array are returned), which is
how the linearised drag of the ACC's dynamics is refreshed without rebuilding the matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class QpLayout:
    """Variable and constraint-row blocks of a QP; offsets follow the declaration order."""

    def __init__(self) -> None:
        self._vars: dict[str, slice] = {}
        self._rows: dict[str, slice] = {}
        self._var_step: dict[str, int] = {}  # entries per prediction step (0: not per step)
        self._row_step: dict[str, int] = {}
        self.n_vars = 0
        self.n_rows = 0

    def add_variables(self, name: str, size: int, *, per_step: int = 0) -> slice:
        """Declare the next ``size`` variables as block ``name``; ``per_step``: the block holds
        ``per_step`` entries for each prediction step, in step order (0: not indexed by step)."""
        if name in self._vars:
            raise ValueError(f"variable block {name!r} declared twice")
        _check_per_step(name, size, per_step)
        self._var_step[name] = per_step
        self._vars[name] = slice(self.n_vars, self.n_vars + size)
        self.n_vars += size
        return self._vars[name]

    def add_rows(self, name: str, size: int, *, per_step: int = 0) -> slice:
        """Declare the next ``size`` constraint rows as block ``name`` (``per_step`` as for
        :meth:`add_variables`)."""
        if name in self._rows:
            raise ValueError(f"row block {name!r} declared twice")
        _check_per_step(name, size, per_step)
        self._row_step[name] = per_step
        self._rows[name] = slice(self.n_rows, self.n_rows + size)
        self.n_rows += size
        return self._rows[name]

    def var(self, name: str) -> slice:
        """The variables of block ``name``."""
        return self._vars[name]

    def rows(self, name: str) -> slice:
        """The rows of block ``name``."""
        return self._rows[name]

    def v(self, name: str, k: int = 0) -> int:
        """Index of the ``k``-th variable of block ``name``."""
        sl = self._vars[name]
        if not 0 <= k < sl.stop - sl.start:
            raise IndexError(f"variable {name}[{k}] outside its block of {sl.stop - sl.start}")
        return sl.start + k

    def r(self, name: str, k: int = 0) -> int:
        """Index of the ``k``-th row of block ``name``."""
        sl = self._rows[name]
        if not 0 <= k < sl.stop - sl.start:
            raise IndexError(f"row {name}[{k}] outside its block of {sl.stop - sl.start}")
        return sl.start + k

    def variable_blocks(self) -> dict[str, slice]:
        return dict(self._vars)

    def row_blocks(self) -> dict[str, slice]:
        return dict(self._rows)

    def shift_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """Index arrays ``(iz, iy)`` that move a primal ``z`` / dual ``y`` one prediction step
        ahead: in ``z[iz]`` step ``k`` holds step ``k + 1`` of ``z`` (the last step repeated) in
        every per-step block; other blocks stay. The receding-horizon warm start."""
        return _shifted(self._vars, self._var_step, self.n_vars), _shifted(self._rows, self._row_step, self.n_rows)


def _check_per_step(name: str, size: int, per_step: int) -> None:
    if per_step < 0 or (per_step and size % per_step):
        raise ValueError(f"block {name!r}: size {size} is not a whole number of steps of {per_step}")


def _shifted(blocks: dict[str, slice], steps: dict[str, int], total: int) -> np.ndarray:
    idx = np.arange(total)
    for name, sl in blocks.items():
        stride = steps[name]
        size = sl.stop - sl.start
        if stride and size > stride:
            local = np.arange(size) + stride
            last = local >= size
            local[last] -= stride  # the last step stays where it is
            idx[sl] = sl.start + local
    return idx


class SparseTriplets:
    """The entries ``(row, column, value)`` of a sparse matrix on a :class:`QpLayout`."""

    def __init__(self, layout: QpLayout) -> None:
        self.layout = layout
        self._rows: list[int] = []
        self._cols: list[int] = []
        self._vals: list[float] = []
        self._tags: dict[str, list[int]] = {}

    def add(self, row: int, col: int, value: float, tag: str | None = None) -> None:
        """One entry; a ``tag`` remembers where it lands in the CSC data (for in-place updates)."""
        if tag is not None:
            self._tags.setdefault(tag, []).append(len(self._vals))
        self._rows.append(row)
        self._cols.append(col)
        self._vals.append(value)

    def csc(self) -> tuple[sp.csc_matrix, dict[str, np.ndarray]]:
        """The CSC matrix (``n_rows x n_vars``) and, per tag, its entries' positions in ``A.data``
        (in the order they were added)."""
        n = len(self._vals)
        ids = np.arange(1, n + 1, dtype=float)
        A = sp.csc_matrix((ids, (self._rows, self._cols)), shape=(self.layout.n_rows, self.layout.n_vars))
        A.sort_indices()
        order = A.data.astype(int) - 1  # entry id at each CSC position
        if len(order) != n:
            raise ValueError("two entries of the QP matrix share a position")
        pos_of_id = np.empty(n, dtype=int)
        pos_of_id[order] = np.arange(n)
        A.data = np.asarray(self._vals, dtype=float)[order]
        return A, {tag: pos_of_id[np.asarray(ids_)] for tag, ids_ in self._tags.items()}
