"""The ACC's QP declared once: blocks partition the variables and rows, none is dead or doubled."""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.control.mpc import AccMpc
from ecoacc.control.qp_layout import QpLayout, SparseTriplets


def test_offsets_follow_the_declaration_order():
    L = QpLayout()
    assert L.add_variables("x", 3) == slice(0, 3) and L.add_variables("u", 2) == slice(3, 5)
    assert L.add_rows("dyn", 3) == slice(0, 3) and L.add_rows("bound", 2) == slice(3, 5)
    assert (L.n_vars, L.n_rows) == (5, 5) and L.v("u", 1) == 4 and L.r("bound", 0) == 3
    with pytest.raises(ValueError, match="twice"):
        L.add_variables("x", 1)
    with pytest.raises(IndexError):
        L.v("u", 2)


def test_tagged_entries_are_found_in_the_csc_data():
    L = QpLayout()
    L.add_variables("z", 3)
    L.add_rows("r", 2)
    T = SparseTriplets(L)
    T.add(1, 2, 5.0, "a")
    T.add(0, 0, 7.0)
    T.add(0, 2, 9.0, "a")
    A, tags = T.csc()
    assert A.toarray().tolist() == [[7.0, 0.0, 9.0], [0.0, 0.0, 5.0]]
    assert A.data[tags["a"]].tolist() == [5.0, 9.0]  # in the order added
    T.add(1, 2, 1.0)
    with pytest.raises(ValueError, match="share a position"):
        T.csc()


def test_acc_qp_blocks_partition_it_and_every_row_constrains_something():
    mpc = AccMpc(load_scenario("arcadia"), enforce_deadline=False)
    L, A = mpc.layout, mpc._A.tocsr()
    for blocks, n in ((L.variable_blocks(), L.n_vars), (L.row_blocks(), L.n_rows)):
        cover = np.zeros(n, dtype=int)
        for sl in blocks.values():
            cover[sl] += 1
        assert np.all(cover == 1)  # consecutive, no gap, no overlap
    assert A.shape == (L.n_rows, L.n_vars)
    nnz_per_row = np.diff(A.indptr)
    for name, sl in L.row_blocks().items():
        assert np.all(nnz_per_row[sl] > 0), f"row block {name} has an empty row"
    used = np.zeros(L.n_vars, dtype=bool)
    used[A.indices] = True
    assert used.all()  # every variable appears in some constraint


def test_the_receding_horizon_shift_moves_each_per_step_block_one_step():
    """Oracle: the shift written out by hand for a 3-step layout. Step k of a shifted per-step
    block holds step k + 1 (states: three entries a step), its last step repeated; a block
    without a step index (a scalar slack, a terminal-set block) stays."""
    L = QpLayout()
    L.add_variables("x", 3 * 4, per_step=3)  # states at k = 0..3
    L.add_variables("u", 3, per_step=1)
    L.add_variables("s", 1)
    L.add_rows("dyn", 3 * 3, per_step=3)
    L.add_rows("terminal", 2)
    iz, iy = L.shift_indices()
    z = np.arange(L.n_vars)
    assert z[iz].tolist() == [3, 4, 5, 6, 7, 8, 9, 10, 11, 9, 10, 11, 13, 14, 14, 15]
    y = np.arange(L.n_rows)
    assert y[iy].tolist() == [3, 4, 5, 6, 7, 8, 6, 7, 8, 9, 10]
    with pytest.raises(ValueError, match="whole number of steps"):
        L.add_variables("bad", 4, per_step=3)


def test_the_mpc_warm_starts_from_its_last_solution_one_step_ahead():
    """After a solve the MPC keeps the solution; the next start is its prediction moved one
    step ahead: states of steps 1..N (N repeated) and torques of steps 1..N-1 (N-1 repeated)."""
    from ecoacc.control.mpc import MpcInputs

    sc = load_scenario("arcadia")
    mpc = AccMpc(sc, enforce_deadline=False)
    n = sc.acc.horizon_steps
    res = mpc.solve(MpcInputs(x0=np.array([80.0, 0.0, 12.0]), torque_prev_nm=0.0,
                              v_ref_mps=np.full(n + 1, 15.0), v_max_mps=20.0))
    assert res.success
    start = mpc._z_prev[mpc._shift_z]
    L = mpc.layout
    v_start = start[L.var("x")].reshape(n + 1, 3)[:, 2]
    np.testing.assert_array_equal(v_start, np.append(res.v_mps[1:], res.v_mps[-1]))
    np.testing.assert_array_equal(start[L.var("torque")] * 1000.0,
                                  np.append(res.torque_nm[1:], res.torque_nm[-1]))
    mpc.reset()
    assert mpc._z_prev is None  # a reset starts the next solve from zero
