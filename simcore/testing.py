"""Verification of one backend against another: the tolerances, the error
measures, the comparison on a given state and the states to compare on.

The CPU backend in float64 is the reference. :func:`evaluate_and_step` runs
one evaluation and one Heun step of a named backend and precision on a given
state; :func:`compare` turns a result and its reference into the cases of
:data:`TOL`. The CUDA tests under the simulator (tests/simcore/cuda_sim_cases.py),
``simcore bench --backend cuda`` and the GPU check (bench/gpu_check.py) all
measure with these functions against this table.

    >>> from simcore.testing import TOL, compare, evaluate_and_step, random_pinned
    >>> pos, pinned = random_pinned(p)
    >>> ref = evaluate_and_step("cpu", p, "float64", pos, pinned)
    >>> got = evaluate_and_step("cuda", p, "float32", pos, pinned)
    >>> cases = compare(ref, got, pos, pinned, p.h / p.a, "float32")   # [(quantity, error, tolerance, note)]

States: positions (N, 3) float64 in units of the radius a, with y in
[a, h - a] (:mod:`simcore.model.units`); ``pinned`` (N,) int8 is -1 on the bottom
wall (y = 1), +1 on the top wall (y = h - 1), 0 elsewhere. Every state is
drawn from ``numpy.random.default_rng(seed)`` and has no overlap (r_ij >= 2a,
up to the 0.1 % tolerance of :func:`simcore.model.initial.remove_overlaps`).
"""

from __future__ import annotations

import math

import numpy as np

from .backends.registry import create
from .model.geometry import minimum_image
from .model.initial import remove_overlaps
from .model.units import make_consts

# ---- the tolerances ---------------------------------------------------------------------

#: The cases of :func:`compare`, in its order.
QUANTITIES = ("forces", "moments", "plate_forces", "heun_step", "heun_pinning", "contacts", "chains")

#: Largest error accepted per quantity, a backend in float64 or float32
#: against the CPU backend in float64 on the same state.
#:
#: Errors (:func:`compare`): ``forces``, ``moments``: :func:`rel_err` of the
#: first evaluation; ``plate_forces``: :func:`plate_force_error`;
#: ``heun_step``: positions after a Heun step, max |x - x_ref| (minimum image)
#: over the largest displacement of the reference; ``heun_pinning``: particles
#: pinned differently after the step; ``contacts``: pairs in one contact list
#: and not the other, at most ``max(contacts, contacts_per_pair * pairs)``
#: (:func:`contact_tolerance`); ``chains``: numbers of (c, chains, members,
#: spanning, top, bottom) that differ from :mod:`simcore.measure.metrics` on the same
#: contact list.
#:
#: Where each number comes from. Three tables were merged, each quantity
#: keeping the tightest value that the CUDA cases under the simulator
#: (tests/simcore/cuda_sim_cases.py, N = 300 at the paper's settings over three
#: steps, and 64 dilute particles) and the GPU check's rehearsal
#: (bench/gpu_check.sh, N = 100 and 160 at R_c = 4a) pass:
#:
#: * float64, every measured error: 1e-10. Measured under the simulator:
#:   1e-15 (forces 1.1e-15, moments 4.6e-16, plate forces 2.5e-15, positions
#:   1.9e-15). On a GPU another summation order and NVVM's fused
#:   multiply-adds change results by a few ulps; 1e-10 leaves five orders of
#:   magnitude for that and still catches a wrong term, a missed neighbour or
#:   a race (1e-6 or more). The same value in all three former tables.
#: * float32 ``forces`` 2e-5, ``moments`` 3e-6, ``heun_step`` 1e-5: the
#:   simulator cases' values (measured forces 1.8e-6 to 2.0e-6, moments
#:   2.6e-7 to 2.9e-7, positions 1.1e-6 to 1.3e-6: about ten times the
#:   float32 rounding seen); the GPU check had 1e-4, 2e-5 and 1e-4, the bench
#:   1e-4 for all three.
#: * float32 ``plate_forces`` 1e-4: the same in the simulator cases and the
#:   GPU check (measured 7.4e-6 with three top- and one bottom-pinned
#:   particle, where few terms decide the sum).
#: * ``heun_pinning`` 0 in both precisions: positions and the Heun stages
#:   are float64 in float32 runs too, and the simulator cases require equal
#:   pinning after every step in float32 (the GPU check allowed 2).
#: * ``contacts`` 0 / 2: all three tables (a pair within float32 rounding of
#:   the contact distance 2.2 a may flip); ``contacts_per_pair`` 1e-4 of the
#:   pairs in float32 is the GPU check's allowance for its large states
#:   (N = 10480: about 3 pairs).
#: * ``chains`` 0: chains are compared on one contact list, so they match
#:   exactly (the GPU check).
#:
#: No GPU has run these cases yet: the float32 values are the simulator's,
#: whose float32 arithmetic rounds as numpy does.
TOL = {
    "float64": {"forces": 1e-10, "moments": 1e-10, "plate_forces": 1e-10, "heun_step": 1e-10,
                "heun_pinning": 0, "contacts": 0, "contacts_per_pair": 0.0, "chains": 0},
    "float32": {"forces": 2e-5, "moments": 3e-6, "plate_forces": 1e-4, "heun_step": 1e-5,
                "heun_pinning": 0, "contacts": 2, "contacts_per_pair": 1e-4, "chains": 0},
}


def contact_tolerance(precision, n_pairs):
    """Contact pairs allowed to differ in ``precision`` when the reference has ``n_pairs`` pairs."""
    tol = TOL[precision]
    return max(tol["contacts"], int(tol["contacts_per_pair"] * n_pairs))


# ---- the error measures ------------------------------------------------------------------

def rel_err(a, b):
    """max |a - b| / max |b|, with ``b`` the reference; max |a - b| where ``b`` vanishes.

    ``a`` and ``b`` must have the same shape (no broadcasting: a (N, 3) array
    against a (3,) one is a mistake, not a comparison); empty arrays give 0.
    A NaN in either gives NaN, which passes no tolerance. Returns a float.
    """
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    if a.shape != b.shape:
        raise ValueError(f"rel_err: shapes differ: {a.shape} and {b.shape}")
    if b.size == 0:
        return 0.0
    diff = float(np.abs(a - b).max())
    scale = float(np.abs(b).max())
    return diff / scale if scale > 0 else diff


def folded(d, h):
    """Differences ``d`` (..., 3) of positions [a] folded to the minimum image in x and z (side ``h`` [a])."""
    return minimum_image(d, h)


def plate_force_error(got, ref, ref_fx, pinned):
    """max over (top, bottom) of |got - ref| over sum |F_x| of the pinned particles.

    ``got``, ``ref``: (top, bottom) sums of F_x over the pinned particles;
    ``ref_fx`` (N,) the reference's F_x; ``pinned`` (N,) int8. The scale is
    the sum of the magnitudes, since the signed sum of a few forces can nearly
    cancel. Where nothing pinned carries a force, the absolute difference.
    """
    err = float(np.abs(np.asarray(got, np.float64) - np.asarray(ref, np.float64)).max())
    scale = float(np.abs(np.asarray(ref_fx, np.float64)[np.asarray(pinned) != 0]).sum())
    return err / scale if scale > 0 else err


def sorted_pairs(pairs):
    """Pairs (n, 2) int64 with i < j in each row, rows in ascending (i, j)."""
    pairs = np.sort(np.asarray(pairs, np.int64).reshape(-1, 2), axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def chains_of(pairs, pinned):
    """(c, n_chains, members, n_spanning, n_top, n_bottom) of contact ``pairs`` by :mod:`simcore.measure.metrics`."""
    from .measure.metrics import chain_labels, chain_statistics

    labels = chain_labels(pinned.shape[0], np.ascontiguousarray(pairs, np.int64))
    n_chains, members, spanning = chain_statistics(labels, pinned)
    return (int(pairs.shape[0]), int(n_chains), int(members), int(spanning), int((pinned > 0).sum()),
            int((pinned < 0).sum()))


# ---- the comparison ------------------------------------------------------------------------

def evaluate_and_step(backend_name, p, precision, pos, pinned):
    """Evaluate at (pos, pinned), then take one Heun step; everything as host numpy arrays.

    ``backend_name``: cpu or cuda; ``precision``: float32 or float64;
    ``pos`` (N, 3) [a], ``pinned`` (N,) int8 (neither is modified). Returns a
    dict: ``forces`` and ``moments`` (N, 3) float64 of the first evaluation
    [F_u, m0]; ``plate_forces`` (top, bottom) sums of F_x over the pinned
    particles [F_u] (the backend's own reduction); ``contacts`` (n, 2) pairs
    i < j in ascending order; ``chains`` (c, n_chains, members, n_spanning,
    n_pinned_top, n_pinned_bottom) (the backend's own count); ``pos_next``
    (N, 3) [a] and ``pinned_next`` (N,) after the step.
    """
    be = create(backend_name, p, np.array(pos), np.array(pinned), dtype=np.dtype(precision))
    be.begin_step()
    out = {
        "moments": np.array(be.moments(), np.float64),
        "forces": np.array(be.forces(), np.float64),
        "plate_forces": np.array(be.plate_forces(), np.float64),
        "chains": tuple(int(v) for v in be.chain_counts()),
        "contacts": sorted_pairs(be.contact_pairs()),
    }
    be.finish_step()
    x, pin = be.state()
    out["pos_next"], out["pinned_next"] = np.array(x, np.float64), np.array(pin, np.int8)
    return out


def compare(ref, got, pos, pinned, h, precision):
    """The cases of one result against its reference: [(quantity, error, tolerance, note)] in
    :data:`QUANTITIES` order.

    ``ref``, ``got``: :func:`evaluate_and_step` results on the state ``pos``
    (N, 3) [a], ``pinned`` (N,); ``h`` the box side [a]; ``precision`` the
    precision of ``got``, which picks the tolerances. A case passes when its
    error is at most its tolerance (:func:`failures`).
    """
    tol = TOL[precision]
    disp = float(np.abs(folded(ref["pos_next"] - pos, h)).max())
    step_err = float(np.abs(folded(got["pos_next"] - ref["pos_next"], h)).max())
    a, b = set(map(tuple, ref["contacts"].tolist())), set(map(tuple, got["contacts"].tolist()))
    chains_ref = chains_of(got["contacts"], pinned)
    return [
        ("forces", rel_err(got["forces"], ref["forces"]), tol["forces"], ""),
        ("moments", rel_err(got["moments"], ref["moments"]), tol["moments"], ""),
        ("plate_forces", plate_force_error(got["plate_forces"], ref["plate_forces"], ref["forces"][:, 0], pinned),
         tol["plate_forces"], f"{int((pinned > 0).sum())} top, {int((pinned < 0).sum())} bottom pinned"),
        ("heun_step", step_err / disp if disp > 0 else step_err, tol["heun_step"], f"max displacement {disp:.2e} a"),
        ("heun_pinning", int((got["pinned_next"] != ref["pinned_next"]).sum()), tol["heun_pinning"],
         f"{int((ref['pinned_next'] != 0).sum())} pinned after the step"),
        ("contacts", len(a ^ b), contact_tolerance(precision, len(a)), f"{len(a)} pairs in the reference"),
        ("chains", sum(x != y for x, y in zip(got["chains"], chains_ref)), tol["chains"],
         "device (c, chains, members, spanning, top, bottom) = " + str(got["chains"])),
    ]


def failures(cases):
    """The cases of :func:`compare` whose error is missing, NaN or above the tolerance."""
    return [c for c in cases if not (c[1] is not None and c[1] <= c[2])]


# ---- the states -------------------------------------------------------------------------

WALL_LAYER = 0.1  # [a]: particles this close to a wall are put on it and pinned
CHAIN_SPACING = 2.1  # [a]: centre distance along a chain, inside the contact distance 2.2 a
CHAIN_FRACTION = 0.5  # of the particles placed in chains


def _pin_walls(pos, h):
    """pinned (N,) int8 of the particles exactly on a wall (y = 1 or y = h - 1)."""
    pinned = np.zeros(pos.shape[0], np.int8)
    pinned[pos[:, 1] <= 1.0] = -1
    pinned[pos[:, 1] >= h - 1.0] = 1
    return pinned


def _uniform(rng, n, h):
    return np.column_stack([rng.uniform(0.0, h, n), rng.uniform(1.0, h - 1.0, n), rng.uniform(0.0, h, n)])


def random_pinned(p, seed=0):
    """A uniform random state whose wall layers (within 0.1 a of a wall) sit on the walls, pinned.

    As the first corrector step of a run would pin them, so that the plate
    forces of the very first evaluation are not empty. Returns (pos, pinned).
    """
    h = p.h / p.a
    pos = _uniform(np.random.default_rng(seed), p.N, h)
    pos[pos[:, 1] < 1.0 + WALL_LAYER, 1] = 1.0
    pos[pos[:, 1] > h - 1.0 - WALL_LAYER, 1] = h - 1.0
    pos = remove_overlaps(pos, make_consts(p, np.float64))
    return pos, _pin_walls(pos, h)


def chain_columns(h):
    """y of the particles of one chain column [a], and whether the columns span the gap.

    Spanning: wall to wall, spacing (h - 2) / k within (2.01, 2.19) a. When no
    such k exists (small boxes), columns of spacing 2.1 a hang from one wall.
    """
    k = max(1, round((h - 2.0) / CHAIN_SPACING))
    s = (h - 2.0) / k
    if 2.01 <= s <= 2.19:
        return 1.0 + s * np.arange(k + 1), True
    m = int((h - 2.0) // CHAIN_SPACING) + 1
    return 1.0 + CHAIN_SPACING * np.arange(m), False


def chained(p, seed=0, fraction=CHAIN_FRACTION):
    """Half the particles in chains along the field (y), the rest random; returns (pos, pinned).

    Chains are columns on a square grid in x-z, particles 2.01..2.19 a apart
    (in contact: contact distance 2.2 a), wall to wall where the gap allows
    (else hanging alternately from the bottom and the top wall), x and z
    jittered by up to 0.05 a. The other particles are uniform; overlaps are
    then removed, which may push a few chain particles apart. Chain ends on a
    wall are pinned.
    """
    h = p.h / p.a
    rng = np.random.default_rng(seed)
    ys, spanning = chain_columns(h)
    m = ys.size
    per_side = int(h // 2.3)  # columns at least 2.3 a apart
    n_col = min(int(fraction * p.N) // m, per_side**2)
    if n_col < 1:
        raise ValueError(f"N = {p.N}: no room for a chain of {m} particles")
    q = math.ceil(math.sqrt(n_col))
    d = h / q
    cols = np.array([(i, j) for i in range(q) for j in range(q)][:n_col], np.float64)
    chain = []
    for k, (i, j) in enumerate(cols):
        y = ys if spanning or k % 2 == 0 else (h - 1.0) - (ys - 1.0)
        x = (i + 0.5) * d + rng.uniform(-0.05, 0.05, m)
        z = (j + 0.5) * d + rng.uniform(-0.05, 0.05, m)
        chain.append(np.column_stack([x, y, z]))
    chain = np.concatenate(chain)
    pos = np.concatenate([chain, _uniform(rng, p.N - chain.shape[0], h)])
    pos = remove_overlaps(pos, make_consts(p, np.float64))
    return pos, _pin_walls(pos, h)


def lattice(p, seed=0):
    """A jittered simple-cubic state, N of the q^3 sites (q = ceil(N^(1/3))) drawn at random.

    For sizes where the push-off of the random state would take minutes: the
    same density, hence the same neighbour rows, in O(N). Site spacing
    >= (h - 2)/q (2.55 a at phi = 0.25), jitter +-j per coordinate with
    j = min(0.25, (spacing - 2)/2): no overlap. Nothing pinned.
    """
    h = p.h / p.a
    n = p.N
    q = math.ceil(n ** (1.0 / 3.0) - 1e-9)
    while q**3 < n:
        q += 1
    rng = np.random.default_rng(seed)
    site = rng.choice(q**3, size=n, replace=False)
    i, rest = np.divmod(site, q * q)
    j, k = np.divmod(rest, q)
    dx, dy = h / q, (h - 2.0) / q
    jit = max(0.0, min(0.25, 0.5 * (min(dx, dy) - 2.0) - 1e-3))
    pos = np.column_stack([(i + 0.5) * dx, 1.0 + (j + 0.5) * dy, (k + 0.5) * dx]).astype(np.float64)
    pos += rng.uniform(-jit, jit, (n, 3))
    pos[:, 0] %= h
    pos[:, 2] %= h
    return pos, np.zeros(n, np.int8)


# ---- networkx references of the topology metrics -----------------------------------------

def networkx_load_paths(n, pairs, pinned):
    """The number of load paths by networkx's max flow, the reference of
    :func:`simcore.measure.topology.reachable_max_flow`: ``n`` particles, contact ``pairs``
    (M, 2), ``pinned`` (N,) int8. Each contact is an arc both ways of capacity 1; a source
    links every top-pinned particle and every bottom-pinned one links a sink, without a
    capacity attribute, which networkx treats as unbounded."""
    import networkx as nx

    d = nx.DiGraph()
    d.add_nodes_from(range(n))
    d.add_nodes_from(["s", "t"])
    for i, j in np.asarray(pairs).reshape(-1, 2).tolist():
        d.add_edge(i, j, capacity=1)
        d.add_edge(j, i, capacity=1)
    for i in np.nonzero(pinned > 0)[0].tolist():
        d.add_edge("s", i)
    for i in np.nonzero(pinned < 0)[0].tolist():
        d.add_edge(i, "t")
    return int(nx.maximum_flow_value(d, "s", "t"))
