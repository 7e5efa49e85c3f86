"""simcore.testing: the tolerance table, the error measures (on known errors, swapped arguments,
differing shapes and zeros: a helper whose array branch compares the reference with itself
passes everything), the comparison on a given state and the check states."""

import math

import numpy as np
import pytest

from simcore.bench import bench_config
from simcore.model.params import make_params
from simcore.testing import (QUANTITIES, TOL, chain_columns, chained, chains_of, compare, contact_tolerance,
                             evaluate_and_step, failures, folded, lattice, plate_force_error, random_pinned,
                             rel_err, sorted_pairs)

# ---- the table ---------------------------------------------------------------------------


def test_one_table_per_precision_with_every_case():
    assert set(TOL) == {"float64", "float32"}
    for precision in TOL:
        assert set(TOL[precision]) == set(QUANTITIES) | {"contacts_per_pair"}
        assert all(v >= 0 for v in TOL[precision].values())
    assert all(TOL["float32"][q] >= TOL["float64"][q] for q in TOL["float64"])
    # what the table promises: float64 to rounding (1e-10), counts exact in float64
    assert all(TOL["float64"][q] == 1e-10 for q in ("forces", "moments", "plate_forces", "heun_step"))
    assert all(TOL["float64"][q] == 0 for q in ("heun_pinning", "contacts", "contacts_per_pair", "chains"))


def test_contact_tolerance():
    assert contact_tolerance("float64", 10**6) == 0
    assert contact_tolerance("float32", 300) == 2  # the fixed allowance below 30000 pairs
    assert contact_tolerance("float32", 30000) == 3
    assert contact_tolerance("float32", 10**6) == 100


# ---- rel_err --------------------------------------------------------------------------------

B = np.array([[1.0, -2.0, 0.5], [0.25, 4.0, -3.0]])  # max |B| = 4


def test_rel_err_of_equal_arrays_is_zero():
    assert rel_err(B, B) == 0.0
    assert rel_err(B.copy(), B) == 0.0
    assert rel_err(B.tolist(), B) == 0.0


@pytest.mark.parametrize("index", list(np.ndindex(B.shape)))
def test_rel_err_sees_a_known_error_in_any_one_element(index):
    a = B.copy()
    a[index] += 4e-3  # a change in this element only, relative to max |B| = 4
    assert rel_err(a, B) == pytest.approx(1e-3, rel=1e-12)
    a[index] -= 8e-3
    assert rel_err(a, B) == pytest.approx(1e-3, rel=1e-12)


def test_rel_err_scales_by_the_second_argument():
    a = 2.0 * B  # max |a - B| = 4; max |a| = 8, max |B| = 4
    assert rel_err(a, B) == pytest.approx(1.0)
    assert rel_err(B, a) == pytest.approx(0.5)
    c = B.copy()
    c[0, 0] = 100.0  # the reference's largest value decides the scale, not the other's
    assert rel_err(B, c) == pytest.approx(99.0 / 100.0)
    assert rel_err(c, B) == pytest.approx(99.0 / 4.0)


def test_rel_err_refuses_shapes_that_differ():
    with pytest.raises(ValueError, match="shapes differ"):
        rel_err(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="shapes differ"):
        rel_err(B, B[0])  # would broadcast
    with pytest.raises(ValueError, match="shapes differ"):
        rel_err(B.T, B)


def test_rel_err_with_zeros():
    assert rel_err(np.zeros(3), np.zeros(3)) == 0.0
    assert rel_err([1e-3, 0.0], [0.0, 0.0]) == pytest.approx(1e-3)  # vanishing reference: absolute
    assert rel_err([-1e-3, 0.0], [0.0, 0.0]) == pytest.approx(1e-3)
    assert rel_err(np.zeros(2), [1.0, -2.0]) == pytest.approx(1.0)  # everything missing: 100 %
    assert rel_err(np.zeros((0, 3)), np.zeros((0, 3))) == 0.0
    assert rel_err(3.0, 2.0) == pytest.approx(0.5)  # scalars


def test_rel_err_nan_passes_no_tolerance():
    a = B.copy()
    a[1, 2] = np.nan
    for err in (rel_err(a, B), rel_err(B, a), rel_err([np.nan], [0.0])):
        assert math.isnan(err) and not err <= 1.0


# ---- the other measures ---------------------------------------------------------------------


def test_folded_is_the_minimum_image_in_x_and_z():
    h = 10.0
    d = np.array([[9.0, 9.0, -9.0], [4.9, -6.0, 5.1], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(folded(d, h), [[-1.0, 9.0, 1.0], [4.9, -6.0, -4.9], [0.0, 0.0, 0.0]])
    assert folded(d, h) is not d and d[0, 0] == 9.0  # a new array; the input is left alone
    # a particle that crossed the periodic edge moved a little, not a box length
    x0, x1 = np.array([[9.99, 5.0, 0.01]]), np.array([[0.01, 5.0, 9.99]])
    np.testing.assert_allclose(folded(x1 - x0, h), [[0.02, 0.0, -0.02]], atol=1e-12)


def test_plate_force_error():
    fx = np.array([1.0, -3.0, 2.0, 5.0, -7.0])
    pinned = np.array([-1, -1, 1, 0, 1], np.int8)
    ref = np.array([fx[pinned > 0].sum(), fx[pinned < 0].sum()])  # (-5, -2): sum |F_x| pinned = 13
    assert plate_force_error(ref, ref, fx, pinned) == 0.0
    assert plate_force_error(ref + [0.0, 0.13], ref, fx, pinned) == pytest.approx(0.01)
    assert plate_force_error(ref - [0.26, 0.0], ref, fx, pinned) == pytest.approx(0.02)
    # nothing pinned carries a force: the absolute difference
    assert plate_force_error([1e-3, 0.0], [0.0, 0.0], np.zeros(5), pinned) == pytest.approx(1e-3)
    assert plate_force_error([0.5, 0.0], [0.0, 0.0], fx, np.zeros(5, np.int8)) == pytest.approx(0.5)


def test_sorted_pairs_and_chains():
    pairs = sorted_pairs([[7, 9], [1, 0], [2, 1], [9, 3]])
    np.testing.assert_array_equal(pairs, [[0, 1], [1, 2], [3, 9], [7, 9]])
    assert pairs.dtype == np.int64 and sorted_pairs([]).shape == (0, 2)
    pinned = np.zeros(12, np.int8)
    pinned[0], pinned[3] = -1, 1
    # {0, 1, 2} bottom only, {3, 7, 9} top only: two chains of six particles, none spanning
    assert chains_of(pairs, pinned) == (4, 2, 6, 0, 1, 1)
    pinned[2] = 1  # now {0, 1, 2} touches both walls
    assert chains_of(pairs, pinned) == (4, 2, 6, 1, 2, 1)


def test_failures():
    cases = [("a", 0.0, 0.0, ""), ("b", 1e-11, 1e-10, ""), ("c", 2e-10, 1e-10, ""), ("d", math.nan, 1.0, ""),
             ("e", None, None, "ValueError"), ("f", 3, 2, "")]
    assert [c[0] for c in failures(cases)] == ["c", "d", "e", "f"]
    assert failures([]) == []


# ---- compare -----------------------------------------------------------------------------


def fake_result(rng, n=50):
    pos = rng.uniform(1, 9, (n, 3))
    pinned = np.zeros(n, np.int8)
    pinned[:5], pinned[-5:] = -1, 1
    forces = rng.standard_normal((n, 3))
    contacts = sorted_pairs([[0, 1], [1, 2], [7, 9]])
    return pos, pinned, {
        "forces": forces, "moments": rng.standard_normal((n, 3)),
        "plate_forces": np.array([forces[pinned > 0, 0].sum(), forces[pinned < 0, 0].sum()]),
        "contacts": contacts, "chains": chains_of(contacts, pinned),
        "pos_next": pos + rng.uniform(-1e-3, 1e-3, (n, 3)), "pinned_next": pinned.copy(),
    }


def copy_of(result):
    return {k: (v.copy() if hasattr(v, "copy") else v) for k, v in result.items()}


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_compare_of_equal_results(precision):
    pos, pinned, ref = fake_result(np.random.default_rng(1))
    cases = compare(ref, copy_of(ref), pos, pinned, 10.0, precision)
    assert tuple(c[0] for c in cases) == QUANTITIES
    assert all(err == 0 for _, err, _, _ in cases) and failures(cases) == []
    for q, _, tol, _ in cases:  # each case carries its entry of the table
        assert tol == (contact_tolerance(precision, 3) if q == "contacts" else TOL[precision][q])


def test_compare_measures_known_errors():
    pos, pinned, ref = fake_result(np.random.default_rng(0))
    got = copy_of(ref)
    got["forces"][3, 1] += 1e-6 * np.abs(ref["forces"]).max()  # one element off by 1e-6 of the max
    got["plate_forces"] = ref["plate_forces"] + [0.0, 2e-7]
    disp = np.abs(ref["pos_next"] - pos).max()
    got["pos_next"][7, 2] += 3e-5 * disp
    got["pinned_next"][20] = 1
    got["contacts"] = sorted_pairs([[1, 0], [7, 9], [3, 4]])  # (1, 2) lost, (3, 4) new
    got["chains"] = (3, 3, 6, 0, 5, 4)  # one number off the union-find of its own pairs
    cases = compare(ref, got, pos, pinned, 10.0, "float32")
    err = {q: e for q, e, _, _ in cases}
    assert err["forces"] == pytest.approx(1e-6, rel=1e-9)
    assert err["moments"] == 0
    assert err["plate_forces"] == pytest.approx(2e-7 / np.abs(ref["forces"][pinned != 0, 0]).sum(), rel=1e-9)
    assert err["heun_step"] == pytest.approx(3e-5, rel=1e-6)
    assert err["heun_pinning"] == 1 and err["contacts"] == 2
    # {0, 1}, {3, 4}, {7, 9}: 3 chains of 6 particles, none spanning; 0..4 bottom, 45..49 top pinned
    assert chains_of(got["contacts"], pinned) == (3, 3, 6, 0, 5, 5)
    assert err["chains"] == 1
    # float32: forces, plates and contacts within tolerance; the step, the pinning and the chains not
    assert [c[0] for c in failures(cases)] == ["heun_step", "heun_pinning", "chains"]
    assert [c[0] for c in failures(compare(ref, got, pos, pinned, 10.0, "float64"))] == [
        "forces", "plate_forces", "heun_step", "heun_pinning", "contacts", "chains"]


def test_compare_scales_by_the_reference():
    """Swapped arguments: the reference's forces and displacement set the scale."""
    pos, pinned, ref = fake_result(np.random.default_rng(2))
    got = copy_of(ref)
    got["forces"] = 2.0 * ref["forces"]
    got["pos_next"] = pos + 2.0 * (ref["pos_next"] - pos)
    a = {q: e for q, e, _, _ in compare(ref, got, pos, pinned, 10.0, "float64")}
    b = {q: e for q, e, _, _ in compare(got, ref, pos, pinned, 10.0, "float64")}
    assert a["forces"] == pytest.approx(1.0) and b["forces"] == pytest.approx(0.5)
    assert a["heun_step"] == pytest.approx(1.0) and b["heun_step"] == pytest.approx(0.5)


def test_compare_folds_the_step():
    """A particle that crosses the periodic edge in one backend and not the other moved alike."""
    pos, pinned, ref = fake_result(np.random.default_rng(3))
    h = 10.0
    got = copy_of(ref)
    got["pos_next"][4, 0] += h  # the same position, one image over
    err = {q: e for q, e, _, _ in compare(ref, got, pos, pinned, h, "float64")}
    assert err["heun_step"] == pytest.approx(0.0, abs=1e-12)


# ---- evaluate_and_step and the states ---------------------------------------------------


@pytest.fixture(scope="module")
def p300():
    return make_params(bench_config(300))


def test_evaluate_and_step_on_the_cpu(p300):
    p = p300
    pos, pinned = random_pinned(p, seed=2)
    pos0, pinned0 = pos.copy(), pinned.copy()
    out = evaluate_and_step("cpu", p, "float64", pos, pinned)
    np.testing.assert_array_equal(pos, pos0)  # the state is not modified
    np.testing.assert_array_equal(pinned, pinned0)
    assert out["forces"].shape == out["moments"].shape == out["pos_next"].shape == (p.N, 3)
    assert out["forces"].dtype == np.float64 and out["pinned_next"].dtype == np.int8
    fx = out["forces"][:, 0]
    np.testing.assert_allclose(out["plate_forces"], [fx[pinned > 0].sum(), fx[pinned < 0].sum()], rtol=1e-12)
    assert out["contacts"].shape[1] == 2 and (out["contacts"][:, 0] < out["contacts"][:, 1]).all()
    np.testing.assert_array_equal(out["contacts"], sorted_pairs(out["contacts"]))
    assert out["chains"] == chains_of(out["contacts"], pinned)
    assert 0 < np.abs(folded(out["pos_next"] - pos, p.h / p.a)).max() < 0.1  # one step of dt moves little
    assert ((out["pinned_next"] != 0) >= (pinned != 0)).all()  # pinned stay pinned
    again = evaluate_and_step("cpu", p, "float64", pos, pinned)
    cases = compare(out, again, pos, pinned, p.h / p.a, "float64")
    assert all(err == 0 for _, err, _, _ in cases)  # deterministic
    f32 = evaluate_and_step("cpu", p, "float32", pos, pinned)
    assert rel_err(f32["forces"], out["forces"]) > 0  # the precision is the one asked for


def min_distance(pos, h):
    """Smallest centre distance, minimum image in x and z, by brute force [a]."""
    d = folded(pos[None, :, :] - pos[:, None, :], h)
    r = np.sqrt((d**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    return r.min()


@pytest.mark.parametrize("make", [random_pinned, chained, lattice])
def test_states_are_valid(make):
    p = make_params(bench_config(1380))
    h = p.h / p.a
    pos, pinned = make(p, seed=1)
    assert pos.shape == (1380, 3) and pinned.shape == (1380,) and pinned.dtype == np.int8
    assert min_distance(pos, h) >= 2.0 * (1 - 1.01e-3)  # push-off tolerance: 0.1 % of 2a
    assert (pos[:, [0, 2]] >= 0).all() and (pos[:, [0, 2]] < h).all()
    assert (pos[:, 1] >= 1.0).all() and (pos[:, 1] <= h - 1.0).all()
    if make is lattice:
        assert not pinned.any()
    else:  # pinned exactly where a particle sits on a wall, and some on each
        np.testing.assert_array_equal(pinned == -1, pos[:, 1] == 1.0)
        np.testing.assert_array_equal(pinned == 1, pos[:, 1] == h - 1.0)
        assert (pinned == -1).sum() >= 5 and (pinned == 1).sum() >= 5
    again, _ = make(p, seed=1)
    np.testing.assert_array_equal(pos, again)
    other, _ = make(p, seed=2)
    assert not np.array_equal(pos, other)


def test_chained_state_has_spanning_chains():
    """Columns 2.04 a apart (h = 28.5 a: 13 gaps), wall to wall: every column is one spanning chain."""
    p = make_params(bench_config(1380))
    h = p.h / p.a
    pos, pinned = chained(p)
    ys, spanning = chain_columns(h)
    assert spanning and ys.size == 14 and np.allclose(np.diff(ys), (h - 2) / 13)
    d = folded(pos[:, None, :] - pos[None, :, :], h)
    r = np.sqrt((d**2).sum(-1))
    i, j = np.nonzero(np.triu(r < 2.2, 1))  # the contact distance
    c, n_chains, members, n_spanning, n_top, n_bottom = chains_of(sorted_pairs(np.column_stack([i, j])), pinned)
    assert n_spanning >= 1 and n_top >= 40 and n_bottom >= 40  # 49 columns, a few ends pushed off
    assert members >= 690  # at least the 49 x 14 chain particles


def test_chain_columns_hang_from_a_wall_in_small_boxes():
    ys, spanning = chain_columns(7.2)  # h - 2 = 5.2 a: k = 2 gives 2.6 a, too far for a contact
    assert not spanning and ys.tolist() == pytest.approx([1.0, 3.1, 5.2])
