"""The contact-graph topology (simcore.measure.topology, simcore.measure.metrics) against networkx:
branch points (degree), cycle rank (number_connected_components), load paths
(maximum_flow_value, edge_disjoint_paths), the largest chain and the size
histogram (connected_components), on hand-made graphs with known answers, on
random graphs, and on a run's samples and snapshots."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import simcore
from simcore.testing import networkx_load_paths
from simcore.measure.metrics import contact_pairs, host_chain_counts, metrics
from simcore.model.params import make_params
from simcore.measure.topology import (SIZE_BINS, _carrying_contacts, load_paths, reachable_max_flow, size_bin_lower,
                              size_histogram, topology)


def graph(n, pairs):
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(np.asarray(pairs).reshape(-1, 2).tolist())
    return g


def nx_reference(n, pairs, pinned):
    """(n_branch_points, cycle_rank, n_load_paths, largest_chain) by networkx."""
    g = graph(n, pairs)
    branch = sum(1 for _, deg in g.degree() if deg >= 3)
    cycle_rank = g.number_of_edges() - g.number_of_nodes() + nx.number_connected_components(g)
    largest = max(len(c) for c in nx.connected_components(g))
    return branch, cycle_rank, networkx_load_paths(n, pairs, pinned), largest if largest >= 2 else 0


def core(n, pairs, pinned):
    """The same four numbers as the core records them (measure.assemble)."""
    p = make_params({"N": max(n, 245)})  # N only scales largest_chain_fraction
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    pinned = np.asarray(pinned, np.int8)
    m = metrics(p, np.zeros((n, 3)), np.zeros((n, 3)), pinned, pairs)
    c, n_chains, members, *_ = host_chain_counts(pairs, pinned)
    assert m["cycle_rank"] == c - members + n_chains
    largest = topology(n, pairs, pinned)[1]
    assert m["largest_chain_fraction"] == largest / p.N
    return m["n_branch_points"], m["cycle_rank"], m["n_load_paths"], largest


def pinning(n, pins):
    """(n,) int8 pinning from {particle: +1 top / -1 bottom}."""
    pinned = np.zeros(n, np.int8)
    for i, v in pins.items():
        pinned[i] = v
    return pinned


def chain(nodes):
    return [(nodes[k], nodes[k + 1]) for k in range(len(nodes) - 1)]


# Hand-made states: (n, pairs, pinned {particle: +1 top / -1 bottom}, expected
# (n_branch_points, cycle_rank, n_load_paths, largest_chain)), counted by hand.
HAND = {
    "nothing": (4, [], {}, (0, 0, 0, 0)),
    "one spanning chain": (5, chain([0, 1, 2, 3, 4]), {0: 1, 4: -1}, (0, 0, 1, 5)),
    "chain without pinning": (5, chain([0, 1, 2, 3, 4]), {}, (0, 0, 0, 5)),
    "chain touching the top only": (5, chain([0, 1, 2, 3, 4]), {0: 1, 2: 1}, (0, 0, 0, 5)),
    "two spanning chains": (8, chain([0, 1, 2, 3]) + chain([4, 5, 6, 7]), {0: 1, 3: -1, 4: 1, 7: -1},
                            (0, 0, 2, 4)),
    # two chains 0-1-2-3 and 4-5-6-7 with rungs 1-5 and 2-6: one loop 1-2-6-5; 1, 2, 5, 6 branch
    "ladder": (8, chain([0, 1, 2, 3]) + chain([4, 5, 6, 7]) + [(1, 5), (2, 6)],
               {0: 1, 3: -1, 4: 1, 7: -1}, (4, 1, 2, 8)),
    # two top particles merge at 2, one strand down to one bottom particle: one path
    "Y": (5, [(0, 2), (1, 2), (2, 3), (3, 4)], {0: 1, 1: 1, 4: -1}, (1, 0, 1, 5)),
    # one top particle with three contacts, three strands to three bottom particles:
    # three paths from a single pinned particle (the source links are unbounded)
    "fan": (7, [(0, 1), (0, 2), (0, 3), (1, 4), (2, 5), (3, 6)], {0: 1, 4: -1, 5: -1, 6: -1},
            (1, 0, 3, 7)),
    # a loop 1-2-3-4 between top 0 and bottom 5: one path (the contacts 0-1 and 4-5 are cuts)
    "loop in series": (6, [(0, 1), (1, 2), (2, 4), (1, 3), (3, 4), (4, 5)], {0: 1, 5: -1}, (2, 1, 1, 6)),
    # K4 among 0..3, top 0, bottom 3: three edge-disjoint paths 0-3, 0-1-3, 0-2-3
    "complete K4": (4, [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)], {0: 1, 3: -1}, (4, 3, 3, 4)),
    # the top and bottom particles touch directly, and a detached pair 2-3
    "direct contact": (4, [(0, 1), (2, 3)], {0: 1, 1: -1}, (0, 0, 1, 2)),
}


@pytest.mark.parametrize("name", list(HAND))
def test_hand_made_states(name):
    n, pairs, pins, want = HAND[name]
    pinned = pinning(n, pins)
    assert core(n, pairs, pinned) == want
    assert nx_reference(n, pairs, pinned) == want  # the reference agrees with the hand count
    tops, bottoms = np.nonzero(pinned > 0)[0], np.nonzero(pinned < 0)[0]
    if len(tops) == 1 and len(bottoms) == 1:  # one plate particle each: networkx's Menger paths
        paths = list(nx.edge_disjoint_paths(graph(n, pairs), int(tops[0]), int(bottoms[0])))
        assert len(paths) == want[2]


@pytest.mark.parametrize("seed", range(20))
def test_random_graphs_match_networkx(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 80))
    m = int(rng.integers(0, 2 * n))
    g = nx.gnm_random_graph(n, m, seed=seed)
    pairs = np.array(sorted(tuple(sorted(e)) for e in g.edges()), np.int64).reshape(-1, 2)
    pinned = rng.choice(np.array([-1, 0, 0, 0, 1], np.int8), size=n)
    assert core(n, pairs, pinned) == nx_reference(n, pairs, pinned)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 40).flatmap(lambda n: st.tuples(
    st.just(n),
    st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=3 * n),
    st.lists(st.sampled_from([-1, 0, 1]), min_size=n, max_size=n))))
def test_any_graph_matches_networkx(case):
    n, edges, pins = case
    pairs = sorted({(min(i, j), max(i, j)) for i, j in edges if i != j})
    pinned = np.array(pins, np.int8)
    assert core(n, pairs, pinned) == nx_reference(n, pairs, pinned)


def test_load_paths_on_a_large_lattice():
    """A 30 x 30 grid graph, top row pinned top, bottom row bottom: 30 disjoint columns,
    and no more (the 30 top particles have 29 + 30 contacts but the cut between rows has 30)."""
    g = nx.grid_2d_graph(30, 30)
    index = {v: k for k, v in enumerate(sorted(g.nodes()))}
    pairs = np.array(sorted(tuple(sorted((index[u], index[v]))) for u, v in g.edges()), np.int64)
    pinned = np.zeros(900, np.int8)
    for (row, col), k in index.items():
        pinned[k] = 1 if row == 0 else (-1 if row == 29 else 0)
    assert load_paths(900, pairs, pinned) == 30 == networkx_load_paths(900, pairs, pinned)


def subdivide(n, pairs, rng, longest=4):
    """Each contact replaced by a run of 0..longest new (unpinned, two-contact) particles."""
    out, m = [], n
    for i, j in np.asarray(pairs).reshape(-1, 2).tolist():
        run = list(range(m, m + int(rng.integers(0, longest + 1))))
        m += len(run)
        out += chain([i, *run, j])
    return m, out


def sorted_pairs(pairs):
    return sorted(tuple(sorted(map(int, e))) for e in np.asarray(pairs).reshape(-1, 2).tolist())


# (n, pairs, pinned, the carrying contacts), worked out by hand
CARRYING = {
    # a spanning chain contracts to one contact between its pinned ends
    "chain": (5, chain([0, 1, 2, 3, 4]), {0: 1, 4: -1}, [(0, 4)]),
    # a pinned particle inside a run stays: the run is cut there
    "pinned inside": (5, chain([0, 1, 2, 3, 4]), {0: 1, 2: 1, 4: -1}, [(0, 2), (2, 4)]),
    # a dangling tree (2-5, 5-6, 5-7) hangs off the chain: peeled off whole
    "dangling tree": (8, chain([0, 1, 2, 3, 4]) + [(2, 5), (5, 6), (5, 7)], {0: 1, 4: -1}, [(0, 4)]),
    # two parallel runs 0-1-3 and 0-2-3 between the plates: two parallel contacts
    "parallel runs": (4, [(0, 1), (1, 3), (0, 2), (2, 3)], {0: 1, 3: -1}, [(0, 3), (0, 3)]),
    # a loop 2-5-6-2 through the branch point 2 carries nothing: dropped
    "loop back": (7, chain([0, 1, 2, 3, 4]) + [(2, 5), (5, 6), (6, 2)], {0: 1, 4: -1}, [(0, 2), (2, 4)]),
    # a ring with no pinned particle and no branch point: nothing
    "free ring": (4, [(0, 1), (1, 2), (2, 3), (0, 3)], {}, []),
}


@pytest.mark.parametrize("name", list(CARRYING))
def test_the_carrying_contacts_by_hand(name):
    n, pairs, pins, want = CARRYING[name]
    pinned = pinning(n, pins)
    got = _carrying_contacts(n, np.asarray(pairs, np.int64).reshape(-1, 2), pinned)
    assert sorted_pairs(got) == sorted(want)
    assert load_paths(n, np.asarray(pairs, np.int64).reshape(-1, 2), pinned) == networkx_load_paths(n, pairs, pinned)


@pytest.mark.parametrize("seed", range(12))
def test_runs_of_two_contact_particles_carry_what_one_contact_carries(seed):
    """Subdividing every contact into a run of new particles (and hanging dead-end
    trees on it) leaves the load paths unchanged: the reductions of the max flow
    against networkx on the subdivided graph and against the original."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(4, 60))
    g = nx.gnm_random_graph(n, int(rng.integers(n, 3 * n)), seed=seed)
    pairs = sorted_pairs(list(g.edges()))
    pinned = rng.choice(np.array([-1, 0, 0, 0, 1], np.int8), size=n)
    m, sub = subdivide(n, pairs, rng)
    for _ in range(int(rng.integers(0, 10))):  # dead-end trees
        root = int(rng.integers(0, m))
        sub += chain([root, *range(m, m + int(rng.integers(1, 4)))])
        m = max(m, max(sub[-1]) + 1)
    sub_pinned = np.concatenate([pinned, np.zeros(m - n, np.int8)])
    sub = np.array(sorted_pairs(sub), np.int64)
    want = networkx_load_paths(n, pairs, pinned)
    assert load_paths(m, sub, sub_pinned) == want == networkx_load_paths(m, sub, sub_pinned)
    assert reachable_max_flow(m, sub, sub_pinned) == want  # the same search without the reduction


def test_load_paths_on_a_random_contact_graph():
    """A contact graph of 3000 random points in a box of side 30a (contact 2.2a, 3 radii per side
    pinned at each wall): the reduced max flow agrees with networkx on the whole graph."""
    rng = np.random.default_rng(7)
    h = 30.0  # 0.11 points per a^3: above the percolation threshold of a 2.2a contact
    pos = rng.uniform([0.0, 1.0, 0.0], [h, h - 1.0, h], size=(3000, 3))
    pairs = contact_pairs(pos, h, 2.2)
    pinned = np.where(pos[:, 1] > h - 3.0, 1, np.where(pos[:, 1] < 3.0, -1, 0)).astype(np.int8)
    got = load_paths(len(pos), pairs, pinned)
    assert got == networkx_load_paths(len(pos), pairs, pinned)
    assert got > 0


def test_size_histogram_bins():
    # components of sizes 1, 1, 2, 3, 4, 7, 8 (26 particles): bins [1], [2, 3], [4..7], [8..15]
    sizes = [1, 1, 2, 3, 4, 7, 8]
    pairs, start = [], 0
    for s in sizes:
        pairs += chain(list(range(start, start + s)))
        start += s
    counts, particles = size_histogram(start, np.array(pairs, np.int64))
    assert counts.shape == particles.shape == (SIZE_BINS,)
    assert counts[:4].tolist() == [2, 2, 2, 1] and counts[4:].sum() == 0
    assert particles[:4].tolist() == [2, 5, 11, 8] and particles.sum() == start
    assert size_bin_lower()[:5].tolist() == [1, 2, 4, 8, 16]


@pytest.mark.parametrize("seed", range(5))
def test_size_histogram_matches_networkx(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(10, 300))
    g = nx.gnm_random_graph(n, int(rng.integers(0, n)), seed=seed)
    g.add_nodes_from(range(n))
    pairs = np.array(list(g.edges()), np.int64).reshape(-1, 2)
    counts, particles = size_histogram(n, pairs)
    want_c, want_p = np.zeros(SIZE_BINS, int), np.zeros(SIZE_BINS, int)
    for comp in nx.connected_components(g):
        k = int(np.floor(np.log2(len(comp))))
        want_c[k] += 1
        want_p[k] += len(comp)
    np.testing.assert_array_equal(counts, want_c)
    np.testing.assert_array_equal(particles, want_p)


TINY = {"N": 300, "t_end": 20 * 5e-8, "shear_rate": 500.0, "metrics_every": 5, "snapshot_every": 5,
        "backend": "cpu", "seed": 2}


@pytest.fixture(scope="module")
def tiny_run():
    return simcore.run(TINY, progress=False)


def test_run_samples_match_networkx_on_the_snapshots(tiny_run):
    """Every sample is also a snapshot here: the core's topology of that step equals
    networkx's on the snapshot's positions and pinning (contacts found anew by the k-d tree)."""
    ds = tiny_run
    p = make_params(TINY)
    assert list(ds.step.values) == list(ds.frame_step.values)
    loaded = 0
    for f in range(ds.sizes["frame"]):
        pos, pinned = ds.position.values[f], ds.pinned.values[f]
        pairs = contact_pairs(pos, p.h, p.contact * p.a)
        branch, cycles, paths, largest = nx_reference(p.N, pairs, pinned)
        s = ds.isel(time=f)
        assert int(s.n_branch_points) == branch
        assert int(s.cycle_rank) == cycles
        assert int(s.n_load_paths) == paths
        assert float(s.largest_chain_fraction) == largest / p.N
        assert int(s.c) == len(pairs)
        loaded += paths > 0
        counts = ds.chain_count.values[f]
        assert ds.chain_particles.values[f].sum() == p.N
        assert counts.sum() == nx.number_connected_components(graph(p.N, pairs))
    assert ds.chain_count.dims == ("frame", "chain_size")
    assert ds.chain_size.values.tolist() == size_bin_lower().tolist()
    for name in ("n_branch_points", "cycle_rank", "n_load_paths", "largest_chain_fraction"):
        assert ds[name].dims == ("time",) and ds[name].attrs["units"] == "1"
    assert loaded, "no sample with load paths: the test does not exercise the max flow"


def test_aggregation_carries_the_topology_and_the_size_distribution(tiny_run, tmp_path):
    """Two runs -> timeseries.nc and summary.nc: the topology on time, the histograms on
    (frame_time, chain_size), steady means of the topology, CF conventions kept."""
    import logging

    from studies.runs import aggregate
    from studies.spec import sweep_study
    from helpers import check_cf_file

    paths = []
    for rate, ds in ((200.0, simcore.run(dict(TINY, shear_rate=200.0), progress=False)), (500.0, tiny_run)):
        paths.append(str(tmp_path / f"run{rate:g}.nc"))
        ds.to_netcdf(paths[-1], engine="netcdf4")
    out = {"timeseries": str(tmp_path / "timeseries.nc"), "summary": str(tmp_path / "summary.nc")}
    spec = sweep_study("t", "test", {"N": [300], "shear_rate": [200.0, 500.0]}, lambda point, c: dict(TINY, **c))
    aggregate(spec, paths, out, logging.getLogger("test"))
    for path in out.values():
        check_cf_file(path)
    import xarray as xr

    ts, summary = xr.open_dataset(out["timeseries"]), xr.open_dataset(out["summary"])
    assert ts["n_load_paths"].dims == ("N", "shear_rate", "time")
    assert ts["chain_particles"].dims == ("N", "shear_rate", "frame_time", "chain_size")
    np.testing.assert_array_equal(ts["chain_particles"].sel(shear_rate=500.0, N=300).values,
                                  tiny_run["chain_particles"].values)
    np.testing.assert_allclose(ts["frame_time"].values, tiny_run["frame_time"].values, rtol=0, atol=1e-12)
    for name in ("n_branch_points", "cycle_rank", "n_load_paths", "largest_chain_fraction"):
        assert summary[f"{name}_steady"].dims == ("N", "shear_rate")
        np.testing.assert_array_equal(ts[name].sel(shear_rate=500.0, N=300).values, tiny_run[name].values)


# ---- the two readings of L and the particle-weighted chain size ---------------------------

@settings(max_examples=40, deadline=None)
@given(st.integers(2, 60), st.integers(0, 90), st.integers(0, 10**6))
def test_both_readings_of_L_and_the_weighted_size_match_networkx(n, n_pairs, seed):
    """L over chains of >= 2 particles, L_all over every connected component (isolated
    particles as components of one), and sum s^2 / sum s over the chains."""
    rng = np.random.default_rng(seed)
    pairs = rng.integers(0, n, (n_pairs, 2))
    pairs = np.unique(np.sort(pairs[pairs[:, 0] != pairs[:, 1]], axis=1), axis=0)
    p = make_params({"N": 300})
    m = metrics(p, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n, np.int8), pairs)
    sizes = [len(c) for c in nx.connected_components(graph(n, pairs))]
    chains = [s for s in sizes if s >= 2]
    assert m["L"] == pytest.approx(sum(chains) / len(chains) if chains else 0.0, rel=1e-12)
    # metrics() takes p.N = 300 as the particle count of the box: the graph's n particles plus
    # 300 - n isolated ones
    assert m["L_all"] == pytest.approx(300 / (len(sizes) + 300 - n), rel=1e-12)
    assert m["L_all_over_L0"] == pytest.approx(m["L_all"] / p.L0, rel=1e-12)
    want = sum(s * s for s in chains) / sum(chains) if chains else 0.0
    assert m["chain_size_weighted"] == pytest.approx(want, rel=1e-12)


def test_a_run_without_topology_records_no_topology_and_computes_none(monkeypatch):
    import simcore.measure.metrics

    cfg = {"N": 300, "t_end": 4e-7, "dt": 1e-7, "metrics_every": 2, "backend": "cpu"}
    on = simcore.run(cfg)
    calls = []
    real = simcore.measure.metrics.contact_graph
    monkeypatch.setattr(simcore.measure.metrics, "contact_graph", lambda *a: calls.append(1) or real(*a))
    off = simcore.run(dict(cfg, topology="off"))
    topo = {"n_branch_points", "n_load_paths", "largest_chain_fraction", "chain_size_weighted"}
    assert topo <= set(on.data_vars) and not topo & set(off.data_vars)
    assert calls == []  # no contact graph on the host: the backend counts the chains itself
    for name in ("stress", "stress_bulk", "c", "L_over_L0", "L_all_over_L0", "n_spanning"):
        np.testing.assert_array_equal(on[name].values, off[name].values, err_msg=name)
