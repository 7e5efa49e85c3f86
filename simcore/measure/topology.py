"""Topology of the contact graph: branch points, loops, load paths, chain sizes.

The contact graph has the particles as vertices and the contact pairs (the
pairs closer than ``contact`` a that c counts) as edges. Per sample
(:mod:`simcore.measure.metrics` records them with every sample):

* ``n_branch_points`` = #{i : deg(i) >= 3}, deg(i) the contacts of particle i;
* ``cycle_rank`` = E - V + C over the chains: E = c contacts, V particles in
  chains, C chains (components of >= 2 particles); the number of independent
  loops, 0 when every chain is a tree (isolated particles add 1 to V and to
  C and cancel, so this is also E - N + number of components);
* ``n_load_paths``: the largest number of edge-disjoint contact paths from a
  top-pinned to a bottom-pinned particle, the maximum flow from a source
  joined to every top-pinned particle to a sink joined to every
  bottom-pinned one, with capacity 1 per contact (in either direction) and
  unbounded capacity on the source and sink links (a pinned particle may
  start or end several paths, one per contact); by Menger's theorem the max
  flow equals the number of edge-disjoint paths, and it is also the fewest
  contacts whose removal disconnects the plates;
* ``largest_chain``: particles in the largest chain (0 without chains).

Per snapshot, the chain size distribution on fixed logarithmic bins
(:data:`SIZE_BINS` bins, bin k holding components of 2^k <= size < 2^(k+1)
particles, so bin 0 counts the particles in no chain; the same bins for
every N, so runs of different N aggregate on one ``chain_size`` axis).

Cost: the degrees and the components are O(N + c); the max flow is
Dinic's algorithm on the contacts that can carry a path (dead ends peeled
off, runs of two-contact particles contracted to one contact), a
breadth-first search of O(N + c) per phase, one phase per distinct length
of the shortest augmenting paths, all compiled with numba
(``bench/topology_cost.py`` times it against networkx and against the
unreduced search).
"""

import numpy as np

from ..jit import cpu_func

SIZE_BINS = 25  # bins [2^k, 2^(k+1)), k = 0..24: components up to 33,554,431 particles


@cpu_func
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:  # path compression
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@cpu_func
def chain_labels(n, pairs):
    """Component label per particle from contact pairs (n_pairs, 2).

    Labels are the smallest particle index of each component, so they do
    not depend on the order of ``pairs``.
    """
    parent = np.arange(n)
    for q in range(pairs.shape[0]):
        ri = _find(parent, pairs[q, 0])
        rj = _find(parent, pairs[q, 1])
        if ri != rj:
            if ri < rj:
                parent[rj] = ri
            else:
                parent[ri] = rj
    labels = np.empty(n, np.int64)
    for i in range(n):
        labels[i] = _find(parent, i)
    return labels


def component_sizes(n, pairs):
    """Particles per connected component (isolated particles included), (n_components,) int64."""
    labels = chain_labels(n, pairs)
    sizes = np.bincount(labels, minlength=n)
    return sizes[sizes > 0]


def size_bin_lower():
    """Smallest component size of each bin, (SIZE_BINS,) int64: 1, 2, 4, ..., 2^24."""
    return 2 ** np.arange(SIZE_BINS, dtype=np.int64)


@cpu_func
def _degrees(n, pairs):
    deg = np.zeros(n, np.int64)
    for q in range(pairs.shape[0]):
        deg[pairs[q, 0]] += 1
        deg[pairs[q, 1]] += 1
    return deg


@cpu_func
def branch_points(n, pairs):
    """Particles with 3 or more contacts: #{i : deg(i) >= 3}; ``pairs`` (c, 2) int64."""
    deg = _degrees(n, pairs)
    count = 0
    for i in range(n):
        if deg[i] >= 3:
            count += 1
    return count


@cpu_func
def _adjacency(n, pairs):
    """Contacts per particle in compressed rows: (start (n + 1,), nbr (2c,)) int64.

    Particle i's contacts are ``nbr[start[i]:start[i + 1]]``, in the order of ``pairs``.
    """
    start = np.zeros(n + 1, np.int64)
    for q in range(pairs.shape[0]):
        start[pairs[q, 0] + 1] += 1
        start[pairs[q, 1] + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    nbr = np.empty(2 * pairs.shape[0], np.int64)
    for q in range(pairs.shape[0]):
        i, j = pairs[q, 0], pairs[q, 1]
        nbr[fill[i]] = j
        fill[i] += 1
        nbr[fill[j]] = i
        fill[j] += 1
    return start, nbr


@cpu_func
def _carrying_contacts(n, pairs, pinned):
    """The contact graph reduced to what can carry a load path, as contact pairs (k, 2) int64.

    Two reductions that leave the number of edge-disjoint plate-to-plate
    paths unchanged:

    * an unpinned particle with at most one contact lies on no path (a
      path enters and leaves it by two different contacts); removing it may
      leave its neighbour with one, so they are peeled off repeatedly (what
      is left is the 2-core plus the pinned particles);
    * an unpinned particle with exactly two contacts passes a path straight
      through: every maximal run of them between two other particles u, v
      is a series of capacity-1 contacts, which carries what one contact
      u-v carries. Each run becomes one pair (u, v) (parallel runs stay
      parallel pairs); a run from u back to u carries nothing and is dropped.

    In a chain-forming fluid most particles of a chain have two contacts, so
    the graph the max flow searches shrinks severalfold (at N = 10^6 in the
    random initial state: 918,000 reachable particles to 440,000).
    """
    start, nbr = _adjacency(n, pairs)
    deg = np.empty(n, np.int64)
    alive = np.ones(n, np.bool_)
    stack = np.empty(n, np.int64)
    top = 0
    for v in range(n):
        deg[v] = start[v + 1] - start[v]
        if deg[v] <= 1 and pinned[v] == 0:
            alive[v] = False
            stack[top] = v
            top += 1
    while top > 0:
        top -= 1
        v = stack[top]
        for e in range(start[v], start[v + 1]):
            w = nbr[e]
            if alive[w]:
                deg[w] -= 1
                if deg[w] <= 1 and pinned[w] == 0:
                    alive[w] = False
                    stack[top] = w
                    top += 1
    out = np.empty((pairs.shape[0], 2), np.int64)
    k = 0
    for u in range(n):
        if not alive[u] or (deg[u] == 2 and pinned[u] == 0):
            continue  # runs start only at the particles that stay
        for e in range(start[u], start[u + 1]):
            prev = u
            v = nbr[e]
            if not alive[v]:
                continue
            while deg[v] == 2 and pinned[v] == 0:  # walk the run to its far end
                nxt = prev
                for f in range(start[v], start[v + 1]):
                    w = nbr[f]
                    if alive[w] and w != prev:
                        nxt = w
                        break
                prev = v
                v = nxt
            if u < v:  # each run is walked from both ends: keep it once
                out[k, 0] = u
                out[k, 1] = v
                k += 1
    return out[:k]


@cpu_func
def _reachable_order(n, pairs, pinned):
    """The particles reachable over contacts from a top-pinned one, in breadth-first order.

    Returns (order (m,) int64: the reached particles, new (n,) int64: each
    particle's place in ``order`` or -1). Only these can carry a path to the
    bottom plate; numbered in this order, the max-flow searches visit memory
    almost in sequence instead of at random (the particles' own numbering
    follows the initial state, not space).
    """
    start, nbr = _adjacency(n, pairs)
    new = np.full(n, -1, np.int64)
    order = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        if pinned[i] > 0:
            new[i] = m
            order[m] = i
            m += 1
    lo = 0
    while lo < m:
        v = order[lo]
        lo += 1
        for e in range(start[v], start[v + 1]):
            w = nbr[e]
            if new[w] < 0:
                new[w] = m
                order[m] = w
                m += 1
    return order[:m], new


@cpu_func
def load_paths(n, pairs, pinned):
    """Edge-disjoint contact paths from the top- to the bottom-pinned particles (max flow).

    ``pairs`` (c, 2) int64 contact pairs; ``pinned`` (n,) int8 (+1 top, -1
    bottom). The flow network holds the contacts that can carry a path
    (:func:`_carrying_contacts`: dead ends peeled off, runs of two-contact
    particles contracted) among the particles reachable from the top plate
    (:func:`reachable_max_flow`). Each contact is one undirected edge of
    capacity 1: arcs i->j and j->i of capacity 1, each the other's residual;
    source s links to every top-pinned particle and every bottom-pinned one
    links to the sink t, with capacity c + 1 (more than any cut). Dinic's
    algorithm (:func:`_max_flow`).
    """
    return reachable_max_flow(n, _carrying_contacts(n, pairs, pinned), pinned)


@cpu_func
def reachable_max_flow(n, pairs, pinned):
    """:func:`_max_flow` on the particles reachable from the top plate and their contacts ``pairs``.

    The particles are renumbered in :func:`_reachable_order`'s order; no
    other particle lies on a path. :func:`load_paths` calls it on the
    carrying contacts; on all contacts it gives the same number.
    """
    order, new = _reachable_order(n, pairs, pinned)
    reached = 0
    for q in range(pairs.shape[0]):
        if new[pairs[q, 0]] >= 0:
            reached += 1
    sub = np.empty((reached, 2), np.int64)  # both ends are reached when one is
    k = 0
    for q in range(pairs.shape[0]):
        if new[pairs[q, 0]] >= 0:
            sub[k, 0] = new[pairs[q, 0]]
            sub[k, 1] = new[pairs[q, 1]]
            k += 1
    sub_pinned = np.empty(order.shape[0], np.int8)
    for v in range(order.shape[0]):
        sub_pinned[v] = pinned[order[v]]
    return _max_flow(order.shape[0], sub, sub_pinned)


@cpu_func
def _max_flow(n, pairs, pinned):
    """Dinic's max flow of :func:`load_paths` on ``n`` particles and their contacts ``pairs``.

    Each phase: a breadth-first search from the sink t backwards over the
    arcs with residual capacity gives every node its residual distance to t
    (stopping at the source's distance); then a blocking flow of
    depth-first paths from s along arcs that lower that distance by one,
    with a current-arc pointer per node and dead ends closed for the rest of
    the phase. Searching from t (rather than levels from s) confines the
    depth-first part to the nodes on shortest paths. Every source-sink path
    crosses at least one contact, so each path adds exactly 1. Arrays are
    32-bit (half the memory traffic of the searches), so the network may
    hold fewer than 2^31 arcs. Node and arc indices are unsigned (uint32):
    numba then need not allow for negative indices, which wrap around
    (1.2-1.35x on the searches); residual capacities and distances stay
    signed (int32).
    """
    c = pairs.shape[0]
    s = n
    t = n + 1
    n_top = 0
    n_bottom = 0
    for i in range(n):
        if pinned[i] > 0:
            n_top += 1
        elif pinned[i] < 0:
            n_bottom += 1
    if n_top == 0 or n_bottom == 0 or c == 0:
        return 0
    n_arcs = 2 * c + 2 * (n_top + n_bottom)
    if n_arcs >= 2**31 - 1:
        raise ValueError("the contact graph has too many contacts for the int32 max flow")
    tail = np.empty(n_arcs, np.uint32)
    head = np.empty(n_arcs, np.uint32)
    cap = np.empty(n_arcs, np.int32)
    big = c + 1
    k = 0
    for q in range(c):  # arc 2q+0: i->j, 2q+1: j->i; each the reverse of the other (k ^ 1)
        i, j = pairs[q, 0], pairs[q, 1]
        tail[k], head[k], cap[k] = i, j, 1
        tail[k + 1], head[k + 1], cap[k + 1] = j, i, 1
        k += 2
    for i in range(n):
        if pinned[i] > 0:
            tail[k], head[k], cap[k] = s, i, big
            tail[k + 1], head[k + 1], cap[k + 1] = i, s, 0
            k += 2
        elif pinned[i] < 0:
            tail[k], head[k], cap[k] = i, t, big
            tail[k + 1], head[k + 1], cap[k + 1] = t, i, 0
            k += 2
    # arcs in compressed rows by tail
    n_nodes = n + 2
    start = np.zeros(n_nodes + 1, np.uint32)
    for a in range(n_arcs):
        start[tail[a] + 1] += 1
    for v in range(n_nodes):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    slot = np.empty(n_arcs, np.uint32)  # each arc's place in the rows
    for a in range(n_arcs):
        slot[a] = fill[tail[a]]
        fill[tail[a]] += 1
    # the arcs' heads, tails, capacities, reverse arcs and the reverse arcs'
    # capacities in row order (no indirection in the searches)
    to = np.empty(n_arcs, np.uint32)
    frm = np.empty(n_arcs, np.uint32)
    res = np.empty(n_arcs, np.int32)
    rev = np.empty(n_arcs, np.uint32)
    for a in range(n_arcs):
        e = slot[a]
        to[e] = head[a]
        frm[e] = tail[a]
        res[e] = cap[a]
        rev[e] = slot[a ^ 1]
    rres = np.empty(n_arcs, np.int32)  # rres[e] = res[rev[e]], kept in step
    for e in range(n_arcs):
        rres[e] = res[rev[e]]
    dist = np.empty(n_nodes, np.int32)
    queue = np.empty(n_nodes, np.uint32)
    current = np.empty(n_nodes, np.uint32)  # the next arc to try out of each node in this phase
    path = np.empty(n_nodes, np.uint32)  # arcs of the path being searched
    dead = n_nodes + 2  # the distance of a closed dead end: no arc leads down to it
    flow = 0
    while True:
        # residual distances to t, breadth-first over the arcs u->w with residual capacity
        dist[:] = -1
        dist[t] = 0
        queue[0] = t
        lo, hi = 0, 1
        while lo < hi:
            w = queue[lo]
            lo += 1
            if dist[s] >= 0 and dist[w] >= dist[s]:
                break  # no shortest path passes a node this far from t
            for e in range(start[w], start[w + 1]):
                u = to[e]
                if dist[u] < 0 and rres[e] > 0:  # the arc u->w is rev[e]
                    dist[u] = dist[w] + 1
                    queue[hi] = u
                    hi += 1
        if dist[s] < 0:
            return flow
        # blocking flow: depth-first from s, one unit per path, each arc one step closer to t
        for v in range(n_nodes):
            current[v] = start[v]
        while True:
            v = s
            depth = 0
            while v != t:
                advanced = False
                while current[v] < start[v + 1]:
                    e = current[v]
                    w = to[e]
                    if res[e] > 0 and dist[w] == dist[v] - 1:
                        path[depth] = e
                        depth += 1
                        v = w
                        advanced = True
                        break
                    current[v] += 1
                if not advanced:
                    if v == s:
                        break
                    dist[v] = dead  # a dead end for the rest of the phase
                    depth -= 1
                    v = frm[path[depth]]
                    current[v] += 1
            if v != t:
                break
            for k in range(depth):
                e = path[k]
                r = rev[e]
                res[e] -= 1
                rres[r] -= 1
                res[r] += 1
                rres[e] += 1
            flow += 1


def topology(n, pairs, pinned):
    """(n_branch_points, largest_chain, n_load_paths) of the contact graph.

    ``n`` particles, ``pairs`` (c, 2) int contact pairs, ``pinned`` (n,) int8.
    ``cycle_rank`` needs no graph work: c - members + n_chains, from the
    chain counts (:func:`simcore.measure.metrics.assemble`).
    """
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    pinned = np.ascontiguousarray(pinned, dtype=np.int8)
    sizes = component_sizes(n, pairs)
    largest = int(sizes.max()) if sizes.size and sizes.max() >= 2 else 0
    return int(branch_points(n, pairs)), largest, int(load_paths(n, pairs, pinned))


def size_histogram(n, pairs):
    """Chain size distribution on the bins of :func:`size_bin_lower`.

    Returns (components (SIZE_BINS,) int64: components with 2^k <= size <
    2^(k+1), particles (SIZE_BINS,) int64: the particles in them). Bin 0 is
    the particles in no chain; ``particles`` sums to n.
    """
    sizes = component_sizes(n, np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2))
    k = np.floor(np.log2(sizes)).astype(np.int64)
    if k.size and k.max() >= SIZE_BINS:
        raise ValueError(f"a component of {sizes.max()} particles exceeds the {SIZE_BINS} size bins")
    components = np.bincount(k, minlength=SIZE_BINS).astype(np.int64)
    particles = np.bincount(k, weights=sizes, minlength=SIZE_BINS).astype(np.int64)
    return components, particles
