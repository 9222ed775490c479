"""Oil transport along the liner between the rings [thesis ch. 4.10, 6.5, eq. 55-70].

What it models
    The oil film on the liner as a state along the bore axis, per case:
    ``liner_film[c, j]`` [m] at nodes z_j = z0 + j dz, z measured downwards
    from the top ring's centre at TDC. Each ring face picks up the film its
    leading edge sweeps (the oil supply of eq. 55-56), passes what enters its
    wetted region (eq. 57) and leaves its outflow (eq. 65-66) on the nodes its
    trailing edge uncovers; the difference at the leading edge accumulates in
    a pool ahead of the face (eq. 59-60), which in turn floods the inlet of
    the next steps (eq. 61, :func:`reynolds.wetted_inlet`). So every ring meets
    the film that the ring before it left there [ch. 6.5].

Assumptions
    * Film volumes per unit circumference; axisymmetric.
    * The deposited film is the face's outflow spread over the uncovered
      length. It is capped by the gap at film separation (a film cannot leave
      thicker than the gap it leaves); the excess, like the trailing edge's
      accumulation of eq. 64-70, goes to the pool on the trailing side.
    * A pool is carried with the ring ahead of its leading edge; when the
      ring reverses, that pool stays behind on the liner as a puddle over one
      face height behind the new trailing edge (and the next ring, or the
      same ring on its return, meets it there).
    * Oil supply [ch. 6.5]: at every TDC the liner below the oil control ring
      is refilled to the case's supply film, so the oil ring meets a constant
      supply on the down-stroke (:func:`refill_below`). The rail edge of a
      three-piece oil ring that faces the oil-filled space between the rails
      meets the same supply film (:func:`refill` on the swept nodes, called
      by :mod:`ring_pack`).
    * The oil control ring's scraped oil drains back to the sump through the
      ring's drain holes: its pools are emptied each crank step.
"""
import taichi as ti


@ti.func
def node_range(z0: ti.f64, dz: ti.f64, n: ti.i32, z_a: ti.f64, z_b: ti.f64) -> ti.math.ivec2:
    """Nodes j with z_a < z_j <= z_b as [j_first, j_last + 1) (clipped to the grid)."""
    j0 = ti.cast(ti.floor((z_a - z0) / dz), ti.i32) + 1
    j1 = ti.cast(ti.floor((z_b - z0) / dz), ti.i32) + 1
    return ti.math.ivec2(ti.max(ti.min(j0, n), 0), ti.max(ti.min(j1, n), 0))


@ti.func
def film_at(c: ti.i32, z: ti.f64, z0: ti.f64, dz: ti.f64, liner: ti.template()) -> ti.f64:
    """Linear interpolation of liner[c, :] at position z [m] (clamped at the ends)."""
    n = liner.shape[1]
    x = ti.min(ti.max((z - z0) / dz, 0.0), n - 1.0)
    i = ti.min(ti.cast(ti.floor(x), ti.i32), n - 2)
    t = x - i
    return (1.0 - t) * liner[c, i] + t * liner[c, i + 1]


@ti.func
def mean_film(c: ti.i32, z_a: ti.f64, z_b: ti.f64, z0: ti.f64, dz: ti.f64,
              liner_film: ti.template()) -> ti.f64:
    """Mean film [m] of the nodes in (z_a, z_b]; 0 when the range holds no node."""
    r = node_range(z0, dz, liner_film.shape[1], z_a, z_b)
    total = 0.0
    for j in range(r[0], r[1]):
        total = total + liner_film[c, j]
    mean = 0.0
    if r[1] > r[0]:
        mean = total / (r[1] - r[0])
    return mean


@ti.func
def pick_up(c: ti.i32, z_a: ti.f64, z_b: ti.f64, z0: ti.f64, dz: ti.f64,
            liner_film: ti.template()) -> ti.f64:
    """Remove the film of the nodes in (z_a, z_b] and return its volume [m^2]."""
    r = node_range(z0, dz, liner_film.shape[1], z_a, z_b)
    vol = 0.0
    for j in range(r[0], r[1]):
        vol = vol + liner_film[c, j] * dz
        liner_film[c, j] = 0.0
    return vol


@ti.func
def deposit(c: ti.i32, z_a: ti.f64, z_b: ti.f64, volume: ti.f64, h_cap: ti.f64, z0: ti.f64,
            dz: ti.f64, liner_film: ti.template()) -> ti.f64:
    """Spread ``volume`` [m^2] evenly on the nodes in (z_a, z_b], at most h_cap [m] thick.

    Adds to what is there; returns the volume that did not fit (or found no node).
    """
    r = node_range(z0, dz, liner_film.shape[1], z_a, z_b)
    count = r[1] - r[0]
    rest = volume
    if count > 0 and volume > 0.0:
        h = ti.min(volume / (count * dz), h_cap)
        for j in range(r[0], r[1]):
            liner_film[c, j] = liner_film[c, j] + h
        rest = volume - h * count * dz
    return rest


@ti.func
def refill(c: ti.i32, z_a: ti.f64, z_b: ti.f64, h_supply: ti.f64, z0: ti.f64, dz: ti.f64,
           liner_film: ti.template()) -> ti.f64:
    """Raise the film of the nodes in (z_a, z_b] to at least h_supply [m]; returns the
    volume added [m^2]."""
    r = node_range(z0, dz, liner_film.shape[1], z_a, z_b)
    added = 0.0
    for j in range(r[0], r[1]):
        if liner_film[c, j] < h_supply:
            added = added + (h_supply - liner_film[c, j]) * dz
            liner_film[c, j] = h_supply
    return added


@ti.func
def refill_below(c: ti.i32, z_from: ti.f64, h_supply: ti.f64, z0: ti.f64, dz: ti.f64,
                 liner_film: ti.template()) -> ti.f64:
    """Raise the film below z_from to at least h_supply [m]; returns the volume added [m^2]."""
    return refill(c, z_from, z0 + liner_film.shape[1] * dz, h_supply, z0, dz, liner_film)
