"""Measurements: plate stresses, connectivity, chains and spanning chains.

Definitions (docs/MODEL.md, "Measurements"), at step n from x_n and the
forces of the first Heun evaluation:

* tau      = -(1/h^2) sum_{i pinned top} F_i,x      [Pa]
* tau_bot  = +(1/h^2) sum_{i pinned bottom} F_i,x   [Pa]
* sigma_yx = -(1/V) sum_i y_i F_i,x, V = h^2 (h - 2a)  [Pa]: the bulk shear
  stress of the particles, the Irving-Kirkwood virial (see below)
* sigma_n  = +(1/h^2) sum_{i pinned top} F_i,y      [Pa]: the normal stress on
  the top plate, positive when the particles push it outward (+y)
* c        = number of pairs with r_ij < contact a;  c0 = N (1 - 2a/h)
* chains   = connected components of >= 2 particles; L = mean particles per
  chain (0 when there is none); L0 = h / (2a)
* spanning = chains holding a top- and a bottom-pinned particle
* the topology of the contact graph (:mod:`simcore.measure.topology`): branch points
  (>= 3 contacts), cycle rank c - members + n_chains, load paths (max flow
  from the top- to the bottom-pinned particles, unit capacity per contact)
  and the largest chain's share of the particles

The graph work is a union-find over the contact pairs, O(N + c), and a
max flow (Dinic), compiled.

The virial. F_i is the pair force on particle i (dipole and contact terms,
pinned particles included, the carrier's drag not). The pair virial
-(1/V) sum_{i<j} y_ij F_ij,x equals -(1/V) sum_i y_i F_i,x because the pair
forces are antisymmetric (F_ji = -F_ij) and y is not periodic (y_ij = y_i -
y_j is the plain difference, no image); the minimum image in x and z does
not enter. The sum is over forces already computed, O(N), and is not
symmetrised: the dipole force is not central, and sigma_xy differs from
sigma_yx. V = h^2 (h - 2a) is the volume between the centres of the two
pinned layers (y = a and y = h - a). Method of planes: the x-force carried
across the plane y = y0 per area is sigma(y0) = -(1/h^2) sum_{i: y_i > y0}
F_i,x (the pairs with both partners above the plane cancel); just below
the top layer it is tau, and its mean over y0 in [a, h - a] is sigma_yx
(each particle contributes over y0 < y_i, a length y_i - a, and sum_i F_i,x
= 0). When the free particles carry no pair force, sigma_yx = tau.
:func:`gap_profile` records sigma(y0) and the x-velocity across the gap.
"""

from dataclasses import dataclass

import numpy as np

from ..jit import cpu_func
from .topology import branch_points, chain_labels, load_paths, size_histogram


@dataclass(frozen=True)
class Metric:
    """One sampled quantity, declared once: its name, units, type, what it needs and meaning.

    needs: "forces" (the force sums of the evaluation), "chains" (the contact
    counts and chains, on the device for CUDA) or "topology" (the contact
    graph on the host: recorded only with ``topology: on``).
    """

    name: str
    units: str
    kind: str  # "int" or "float"
    needs: str
    long_name: str


_METRICS = (
    Metric("stress", "Pa", "float", "forces", "shear stress on the top plate, -sum F_x(top pinned) / h^2"),
    Metric("stress_bottom", "Pa", "float", "forces",
           "shear stress on the bottom plate, +sum F_x(bottom pinned) / h^2"),
    Metric("stress_bulk", "Pa", "float", "forces",
           "bulk shear stress sigma_yx of the particles, the Irving-Kirkwood virial -sum_i y_i F_i,x / "
           "(h^2 (h - 2a)) of the pair forces (pinned particles included, drag excluded; the carrier's "
           "eta * shear_rate not included)"),
    Metric("stress_normal", "Pa", "float", "forces",
           "normal stress on the top plate, +sum F_y(top pinned) / h^2: positive when the particles push "
           "the top plate outward (+y), negative when they pull it toward the bottom plate"),
    Metric("c", "1", "int", "chains", "connectivity: pairs closer than contact*a"),
    Metric("c_over_c0", "1", "float", "chains", "connectivity over c0 = N (1 - 2a/h)"),
    Metric("L", "1", "float", "chains", "mean particles per chain, chains of >= 2 particles (0 without chains)"),
    Metric("L_over_L0", "1", "float", "chains", "mean chain length over L0 = h / (2a), chains of >= 2 particles"),
    Metric("L_all", "1", "float", "chains",
           "mean particles per connected component, isolated particles counted as components of 1"),
    Metric("L_all_over_L0", "1", "float", "chains",
           "mean connected-component size over L0 = h / (2a), isolated particles included"),
    Metric("n_chains", "1", "int", "chains", "connected components of >= 2 particles"),
    Metric("n_spanning", "1", "int", "chains", "chains touching both plates"),
    Metric("n_pinned_top", "1", "int", "chains", "particles pinned to the top plate"),
    Metric("n_pinned_bottom", "1", "int", "chains", "particles pinned to the bottom plate"),
    Metric("cycle_rank", "1", "int", "chains",
           "independent loops of the contact graph: contacts - particles in chains + chains"),
    Metric("n_branch_points", "1", "int", "topology", "particles with 3 or more contacts"),
    Metric("n_load_paths", "1", "int", "topology",
           "edge-disjoint contact paths from top- to bottom-pinned particles (unit-capacity max flow)"),
    Metric("largest_chain_fraction", "1", "float", "topology", "particles in the largest chain over N"),
    Metric("chain_size_weighted", "1", "float", "topology",
           "particle-weighted mean chain size sum s^2 / sum s over the chains of >= 2 particles: the size of "
           "the chain a particle in a chain belongs to, on average"),
)
METRIC_INFO = {m.name: m for m in _METRICS}  # the metric registry: name -> Metric
METRICS = tuple(METRIC_INFO)  # every metric a run can record, in file order


def recorded(p) -> tuple:
    """The metrics run ``p`` records: all, or all but the topology ones with ``topology: off``."""
    return tuple(m.name for m in _METRICS if m.needs != "topology" or p.topology == "on")


@cpu_func
def chain_statistics(labels, pinned):
    """(n_chains, particles in chains, n_spanning) from component labels."""
    n = labels.shape[0]
    size = np.zeros(n, np.int64)
    top = np.zeros(n, np.bool_)
    bottom = np.zeros(n, np.bool_)
    for i in range(n):
        r = labels[i]
        size[r] += 1
        if pinned[i] > 0:
            top[r] = True
        elif pinned[i] < 0:
            bottom[r] = True
    n_chains = 0
    members = 0
    spanning = 0
    for r in range(n):
        if size[r] >= 2:
            n_chains += 1
            members += size[r]
            if top[r] and bottom[r]:
                spanning += 1
    return n_chains, members, spanning


@cpu_func
def component_summary(labels):
    """(largest component size, sum of the squared sizes of the components of >= 2) from labels."""
    n = labels.shape[0]
    size = np.zeros(n, np.int64)
    for i in range(n):
        size[labels[i]] += 1
    largest = 0
    sum_sq = 0
    for r in range(n):
        s = size[r]
        if s >= 2:
            sum_sq += s * s
            if s > largest:
                largest = s
    return largest, sum_sq


def contact_graph(pairs, pinned):
    """The chain counts and the topology of one sample's contact graph, from one union-find.

    ``pairs`` (c, 2) contact pairs, ``pinned`` (N,) int8. Returns (counts:
    (c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom), topo:
    (n_branch_points, largest, n_load_paths, sum of squared chain sizes)).
    """
    pinned = np.ascontiguousarray(pinned, dtype=np.int8)
    n = pinned.shape[0]
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    labels = chain_labels(n, pairs)
    n_chains, members, spanning = chain_statistics(labels, pinned)
    largest, sum_sq = component_summary(labels)
    counts = (int(pairs.shape[0]), int(n_chains), int(members), int(spanning),
              int((pinned > 0).sum()), int((pinned < 0).sum()))
    topo = (int(branch_points(n, pairs)), int(largest), int(load_paths(n, pairs, pinned)), int(sum_sq))
    return counts, topo


def host_chain_counts(pairs, pinned):
    """(c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom) on the host.

    ``pairs`` (c, 2) contact pairs; ``pinned`` (N,) int8. The compiled
    union-find of :func:`chain_labels` and :func:`chain_statistics`.
    """
    pinned = np.asarray(pinned)
    labels = chain_labels(pinned.shape[0], np.ascontiguousarray(pairs, dtype=np.int64))
    n_chains, members, spanning = chain_statistics(labels, pinned)
    return (int(pairs.shape[0]), int(n_chains), int(members), int(spanning),
            int((pinned > 0).sum()), int((pinned < 0).sum()))


def gap_volume(p):
    """V = h^2 (h - 2a) [m^3]: the volume between the centres of the pinned layers."""
    return p.h**2 * (p.h - 2.0 * p.a)


def force_sums(forces, positions, pinned):
    """(sum F_x over top-pinned, sum F_x over bottom-pinned, sum F_y over top-pinned,
    sum_i y_i F_i,x over every particle), in float64 in the given order.

    ``forces`` (N, 3), ``positions`` (N, 3) in consistent units (kernel units
    [F_u], [a] or SI [N], [m]); ``pinned`` (N,) int8. The last sum is in
    force x length.
    """
    f = np.asarray(forces, np.float64)
    y = np.asarray(positions, np.float64)[:, 1]
    pinned = np.asarray(pinned)
    top, bottom = pinned > 0, pinned < 0
    return (float(np.sum(f[top, 0])), float(np.sum(f[bottom, 0])), float(np.sum(f[top, 1])),
            float(np.sum(y * f[:, 0])))


def assemble(p, sums_si, counts, topo=None):
    """The measurement dict of one sample, from its reductions (the one place it is built).

    ``sums_si``: :func:`force_sums` in SI, (sum F_x over top-pinned [N], over
    bottom-pinned [N], sum F_y over top-pinned [N], sum_i y_i F_i,x [N m]);
    ``counts``: (c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom);
    ``topo``: (n_branch_points, largest chain, n_load_paths, sum of squared chain
    sizes) of :func:`contact_graph`, or None when the run records no topology.
    Keys: :func:`recorded`'s; values Python scalars in SI.
    """
    top, bottom, top_y, virial = sums_si
    c, n_chains, members, spanning, n_top, n_bottom = counts
    L = members / n_chains if n_chains else 0.0
    components = n_chains + (p.N - members)  # isolated particles are components of one
    L_all = p.N / components
    h = p.h
    out = {
        "stress": -float(top) / h**2,
        "stress_bottom": float(bottom) / h**2,
        "stress_bulk": -float(virial) / gap_volume(p),
        "stress_normal": float(top_y) / h**2,
        "c": int(c),
        "c_over_c0": c / p.c0,
        "L": L,
        "L_over_L0": L / p.L0,
        "L_all": L_all,
        "L_all_over_L0": L_all / p.L0,
        "n_chains": int(n_chains),
        "n_spanning": int(spanning),
        "n_pinned_top": int(n_top),
        "n_pinned_bottom": int(n_bottom),
        "cycle_rank": int(c) - int(members) + int(n_chains),  # E - V + C over the chains
    }
    if topo is not None:
        n_branch, largest, n_paths, sum_sq = topo
        out.update(n_branch_points=int(n_branch), n_load_paths=int(n_paths), largest_chain_fraction=largest / p.N,
                   chain_size_weighted=sum_sq / members if members else 0.0)
    return out


def sums_to_si(p, sums):
    """:func:`force_sums` in kernel units ([F_u], [F_u a]) -> SI ([N], [N m])."""
    from ..model.units import Scales

    s = Scales(p)
    top, bottom, top_y, virial = sums
    return top * s.force, bottom * s.force, top_y * s.force, virial * s.force * s.length


def sample(p, backend, contacts=None):
    """The measurement sample of the backend's current step (after begin_step()).

    The force sums come from the backend (on the device for CUDA). With
    ``topology: on`` the contact pairs are fetched once and one union-find on
    the host gives the chain counts and the topology (:func:`contact_graph`);
    with ``topology: off`` the backend counts the chains (on the device for
    CUDA) and no pair leaves it. ``contacts``: a function that returns this
    step's contact pairs (default ``backend.contact_pairs``; the runner passes
    one that fetches them once per step for the sample and the frame).
    """
    sums = sums_to_si(p, backend.stress_sums())
    if p.topology == "on":
        counts, topo = contact_graph((contacts or backend.contact_pairs)(), backend.state()[1])
        return assemble(p, sums, counts, topo)
    return assemble(p, sums, backend.chain_counts())


def frame_sizes(p, backend, contacts=None):
    """The chain size distribution of the backend's current step: (components, particles) per
    size bin (:func:`simcore.measure.topology.size_histogram`), from the step's contact pairs
    (``contacts``, as for :func:`sample`)."""
    return size_histogram(p.N, (contacts or backend.contact_pairs)())


def metrics(p, forces_si, positions_si, pinned, pairs):
    """All measurement values of one sample from host arrays, as a dict of Python scalars.

    ``forces_si`` (N, 3) [N]: pair force on each particle; ``positions_si``
    (N, 3) [m]; ``pinned`` (N,) int8; ``pairs`` (n_pairs, 2) contact pairs i < j.
    """
    counts, topo = contact_graph(pairs, pinned)
    return assemble(p, force_sums(forces_si, positions_si, np.asarray(pinned)), counts,
                    topo if p.topology == "on" else None)


PROFILE_BINS = 20  # equal bins across [a, h - a], the same for every N


def gap_edges(p, bins=PROFILE_BINS):
    """(lower, upper) edges (bins,) [m] of the profile's bins: ``bins`` equal bins across
    [a, h - a], the range of the particle centres."""
    a, h = p.a, p.h
    width = (h - 2.0 * a) / bins
    lower = a + width * np.arange(bins)
    upper = np.append(lower[1:], h - a)
    return lower, upper


def plane_stress(p, positions_si, forces_si, y0):
    """sigma(y0) = -(1/h^2) sum_{i: y_i > y0} F_i,x [Pa]: the x-force per area that the
    particles above the plane y = y0 [m] feel from those below (method of planes).
    ``positions_si`` (N, 3) [m], ``forces_si`` (N, 3) [N]; ``y0`` scalar or array [m]."""
    y = np.asarray(positions_si, np.float64)[:, 1]
    fx = np.asarray(forces_si, np.float64)[:, 0]
    y0 = np.asarray(y0, np.float64)
    above = y[None, :] > y0.reshape(-1, 1)
    return (-(above * fx[None, :]).sum(axis=1) / p.h**2).reshape(y0.shape)


def gap_profile(p, positions_si, forces_si, pinned, bins=PROFILE_BINS):
    """The profile across the gap of one sample, on ``bins`` equal bins across [a, h - a].

    ``positions_si`` (N, 3) [m], ``forces_si`` (N, 3) [N] (the pair forces of the
    sample's evaluation), ``pinned`` (N,) int8. Returns a dict of (bins,) arrays:

    * ``lower``, ``upper``, ``centre`` [m]: the bin edges and centres (a particle
      at y = a or h - a is in the first or last bin);
    * ``particles``: particles whose centre lies in the bin;
    * ``velocity_x`` [m/s]: their mean x-velocity of the overdamped model
      (Eq. 18: gamma y + F_x / C_d free, 0 bottom-pinned, gamma h top-pinned;
      NaN for an empty bin);
    * ``stress`` [Pa]: the mean of :func:`plane_stress` over the planes y0 in the
      bin, -(1/(h^2 w)) sum_i F_i,x clip(y_i - lower, 0, w) for bin width w.
      The mean over the bins is exactly the bulk stress sigma_yx (module
      docstring): each particle contributes over the width y_i - a.
    """
    pos = np.asarray(positions_si, np.float64)
    f = np.asarray(forces_si, np.float64)
    pinned = np.asarray(pinned)
    lower, upper = gap_edges(p, bins)
    width = upper - lower
    y = pos[:, 1]
    k = np.clip(np.floor((y - p.a) / width[0]).astype(np.int64), 0, bins - 1)
    vx = np.where(pinned == 0, p.shear_rate * y + f[:, 0] / p.C_d,
                  np.where(pinned > 0, p.shear_rate * p.h, 0.0))
    count = np.bincount(k, minlength=bins)
    vsum = np.bincount(k, weights=vx, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        velocity = np.where(count > 0, vsum / count, np.nan)
    stress = np.array([-np.dot(np.clip(y - lo, 0.0, w), f[:, 0]) for lo, w in zip(lower, width)])
    stress /= p.h**2 * width
    return {"lower": lower, "upper": upper, "centre": 0.5 * (lower + upper), "particles": count,
            "velocity_x": velocity, "stress": stress}


def contact_pairs(positions, h, r):
    """Pairs i < j with |r_i - r_j| < r, periodic (minimum image) in x and z.

    ``positions``: (N, 3) float [m], y in [0, h] between the walls; ``h`` [m]
    the box side; ``r`` [m] the contact distance (``contact * a``), r < h / 2.
    Returns (n_pairs, 2) int64, sorted. A k-d tree (scipy) over the box,
    periodic in x and z; y's period is 4 h, so no pair meets across the walls.
    """
    from scipy.spatial import cKDTree

    from ..model.geometry import minimum_image

    pos = np.array(positions, np.float64, copy=True)
    for k in (0, 2):
        pos[:, k] = np.mod(pos[:, k], h)
        pos[pos[:, k] >= h, k] = 0.0  # np.mod rounds a tiny negative up to h
    tree = cKDTree(pos, boxsize=(h, 4.0 * h, h))
    pairs = tree.query_pairs(r, output_type="ndarray").astype(np.int64)
    if len(pairs):
        d = minimum_image(pos[pairs[:, 0]] - pos[pairs[:, 1]], h)
        pairs = pairs[np.einsum("ij,ij->i", d, d) < r * r]  # query_pairs keeps r_ij == r
        pairs = np.sort(pairs, axis=1)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    return pairs.reshape(-1, 2)
