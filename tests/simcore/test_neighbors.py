"""Verlet lists against all pairs (brute force), over random boxes and seeds."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from simcore.model.geometry import minimum_image
from simcore.backends.cpu.neighbors import VerletList, build_sorted, build_verlet, scatter_windows
from simcore.model.params import make_params
from simcore.model.units import make_consts


def brute_force_pairs(pos, h, r):
    d = minimum_image(pos[:, None, :] - pos[None, :, :], h)
    r2 = (d**2).sum(-1)
    np.fill_diagonal(r2, np.inf)
    i, j = np.nonzero(r2 < r * r)
    return set(zip(i.tolist(), j.tolist()))


def consts_for_box(h):
    # a Consts tuple for an arbitrary box side h [a] (cutoff 8, only h and the cutoff matter)
    c = make_consts(make_params({"N": 1380}), np.float64)
    return c._replace(h=np.float64(h), ymax=np.float64(h - 1))


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 300),
    h=st.floats(16.0, 60.0),
    r_list=st.floats(2.0, 8.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_verlet_list_equals_all_pairs(n, h, r_list, seed):
    r_list = min(r_list, h / 2)
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, h, (n, 3))
    pos[:, 1] = rng.uniform(0, h, n)  # y spans the walls too
    c = consts_for_box(h)
    start, index = build_verlet(pos, r_list, c)
    got = {(i, int(j)) for i in range(n) for j in index[start[i]:start[i + 1]]}
    assert got == brute_force_pairs(pos, h, r_list)
    hs, hi = build_verlet(pos, r_list, c, half=True)
    got_half = {(i, int(j)) for i in range(n) for j in hi[hs[i]:hs[i + 1]]}
    assert got_half == {(i, j) for i, j in got if i < j}
    for i in range(n):  # rows sorted: sums run in a fixed order
        row = index[start[i]:start[i + 1]]
        assert (np.diff(row) > 0).all()


def half_pairs_in_original_indices(order, start, index):
    n = len(order)
    return {tuple(sorted((int(order[i]), int(order[j])))) for i in range(n) for j in index[start[i]:start[i + 1]]}


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 300), h=st.floats(16.0, 60.0), seed=st.integers(0, 2**32 - 1))
def test_cell_ordered_half_list_equals_all_pairs(n, h, seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, h, (n, 3))
    c = consts_for_box(h)
    r_list = min(8.5, h / 2)
    order, start, index = build_sorted(pos, r_list, c)
    assert sorted(order) == list(range(n))
    got = half_pairs_in_original_indices(order, start, index)
    assert got == {(i, j) for i, j in brute_force_pairs(pos, h, r_list) if i < j}
    for i in range(n):
        row = index[start[i]:start[i + 1]]
        assert (row > i).all() and (np.diff(row) > 0).all()
    lo, hi, off = scatter_windows(start, index, n, 16)
    for k in range(16):  # every row of block k and all its j lie inside the block's window
        i0, i1 = (n * k) // 16, (n * (k + 1)) // 16
        touched = np.concatenate([np.arange(i0, i1), index[start[i0]:start[i1]]])
        if touched.size:
            assert lo[k] <= touched.min() and touched.max() < hi[k]
        assert off[k + 1] - off[k] == hi[k] - lo[k]


def test_smallest_box_has_no_skin_and_stays_exact():
    # h = 2 R_c exactly: the skin shrinks to 0, one or two cells per side
    h = 16.0
    nl = VerletList(8.0, h)
    assert nl.skin == 0.0
    rng = np.random.default_rng(5)
    pos = rng.uniform(0, h, (120, 3))
    c = consts_for_box(h)
    order = nl.update(pos, c)
    got = half_pairs_in_original_indices(order, nl.start, nl.index)
    assert got == {(i, j) for i, j in brute_force_pairs(pos, h, 8.0) if i < j}
    pos2 = pos[order] + 1e-9
    assert nl.update(pos2, c) is not None  # any motion rebuilds a skinless list


def test_rebuild_only_after_half_skin():
    h = 40.0
    nl = VerletList(8.0, h, skin=0.5)
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, h, (300, 3))
    c = consts_for_box(h)
    order = nl.update(pos, c)
    moved = pos[order]
    moved[7, 0] += 0.24
    assert nl.update(moved, c) is None
    moved[7, 0] += 0.02  # 0.26 > skin / 2
    assert nl.update(moved, c, allow_sort=False) is True
    assert nl.builds == 2
