"""Cases -> kernel inputs of the ring faces and the liner (leading axis = case).

Every per-case quantity is the case's own, so a case gives the same numbers
whatever shares its batch: its liner grid (origin, spacing, node count, from
its own ring travel), its film node count (``numerics.profile_nodes``; the
arrays are as wide as the batch's largest and a case never reads beyond its
own), its tolerances. Only the ring-pack layout (faces per ring) must be
common to a batch.

Derived quantities, and why:

- faces: one per ring; a three-piece oil control ring (``blade_height`` > 0)
  is two rails of that height at the ring's top and bottom, each with the
  ring's crown height and half of its load; the rail flag (-1 top, +1
  bottom) tells the cycle which rail edge faces the oil-filled expander-spacer
  between the rails (:mod:`ring_pack`, inter-rail reservoir);
- face axial positions from the land heights (ring k's centre lies
  h_(k-1)/2 + land_height[k] + h_k/2 below ring k-1's centre);
- pretension load per unit circumference F_t / r with r = D/2 (eq. 24 times
  the ring height); back load p_back h (D - 2 w)/D (eq. 27-28 per unit bore
  circumference; h the blade height for a rail, whose back is its inner edge);
- surfaces (thesis ch. 4.9.3, Table 17 conventions): composite sigma =
  sqrt(sigma_liner^2 + sigma_ring^2) for the flow factors; for Greenwood-Tripp
  the composite summit roughness sqrt(sigma_s,liner^2 + sigma_s,ring^2) where
  a surface gives ``summit_sigma`` (its own rms value otherwise, the thesis
  default); summit density and radius the means of the two surfaces (Table 17
  = means of Table 16); 1/E' = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (Table 17's
  77 GPa);
- viscosity and temperature on the liner nodes from the liner temperature
  profile (linear between the given points, constant beyond) and Vogel
  eq. 133 (degC);
- the liner grid of a case runs from two cells above its top ring's top edge
  at TDC (a cell boundary) to one lowest-face height plus two nodes below the
  lowest face's bottom edge at BDC (the puddle a face leaves at BDC lies within
  one face height), so every cell a ring can reach, pick up or lay oil on is on
  it;
- the offset parabola's vertex: the case gives it positive towards the
  chamber (thesis sign), the face axis points to the crank, so x_o = -offset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .batch import case_column
from .case import Case
from .errors import InputError
from .kernels import reynolds as rs
from .kernels.contact import composite_modulus
from .kernels import ring_pack as rp
from .thermal_geometry import liner_temperature, ring_centres


@dataclass
class LubeBatch:
    face_geom: np.ndarray      # (B, F, N_FACE_GEOM)
    face_state: np.ndarray     # (B, F, N_FACE_STATE)
    lube: np.ndarray           # (B, N_LUBE)
    liner_film: np.ndarray     # (B, NZ) [m], advanced in place by the kernels
    liner_film_start: np.ndarray  # (B, NZ) [m], the film the run starts from
    liner_eta: np.ndarray      # (B, NZ) [Pa s]
    liner_temp: np.ndarray     # (B, NZ) [K]
    liner_z: np.ndarray        # (B, NZ) [m], NaN beyond a case's own nodes
    liner_nodes: np.ndarray    # (B,) nodes of each case's liner grid
    par: np.ndarray            # (B*F, N_PAR); (B*F, N_PAR_TABLE) with the flow-factor tables
                               # once a run has started (solver.run_cycles adds them)
    prof: np.ndarray           # (B*F, 2) unused profile table
    film: np.ndarray           # (B*F, N_FILM, N) film state of every face
    face_ring: list[int]       # ring index of each face
    face_names: list[str]
    n_nodes: int               # width of the film arrays (the largest profile_nodes)



def vogel_viscosity(t_kelvin, a, b, c):
    """Dynamic viscosity [Pa s]: eta = a exp(b / (T - c)), T in degC (eq. 133)."""
    return a * np.exp(b / (np.asarray(t_kelvin) - 273.15 - c))


def _faces(cases: list[Case]) -> list[tuple[int, int]]:
    """(ring index, rail: -1 top, 0 single, +1 bottom) of every face; the layout must be
    common to the batch."""
    names = cases[0].ring_names
    c0 = cases[0]
    faces = []
    for k, rname in enumerate(names):
        if c0.rings[rname].blade_height > 0:
            faces += [(k, -1), (k, +1)]
        else:
            faces.append((k, 0))
    for c in cases[1:]:
        for k, rname in enumerate(names):
            if (c.rings[rname].blade_height > 0) != (c0.rings[rname].blade_height > 0):
                raise InputError(c.source, f"rings.{rname}.blade_height",
                                 c.rings[rname].blade_height, "all cases of one batch must "
                                 "share the rail layout of each ring",
                                 f"{'> 0' if c0.rings[rname].blade_height > 0 else '0'} as in "
                                 f"case {c0.name}")
    return faces


def _summit_sigma(surface) -> np.ndarray | float:
    return surface.summit_sigma if surface.summit_sigma > 0 else surface.sigma


def _face_arrays(cases, faces, z_ring):
    """face_geom (B, F, N_FACE_GEOM) and par (B, F, N_PAR) of the faces."""
    names = cases[0].ring_names
    B, F = len(cases), len(faces)
    n_gas = len(names) - 1

    def col(f):
        return case_column(cases, f)

    def code(kind: str, k: int) -> float:
        """Pressure source of ring k: 'up' land above, 'down' land below, 'behind'."""
        if k >= n_gas:
            return -2.0                       # oil ring: crankcase all round
        if kind == "behind":
            return float(2 * k)
        if kind == "up":
            return -1.0 if k == 0 else float(2 * k - 1)
        return -2.0 if k == n_gas - 1 else float(2 * k + 1)

    bore = col(lambda c: c.engine.bore)
    e_liner = col(lambda c: c.liner.material.youngs_modulus)
    nu_liner = col(lambda c: c.liner.material.poisson_ratio)
    s_liner = col(lambda c: c.liner.surface.sigma)
    ss_liner = col(lambda c: _summit_sigma(c.liner.surface))
    face_geom = np.zeros((B, F, rp.N_FACE_GEOM))
    par = np.zeros((B, F, rs.N_PAR))
    for f, (k, rail) in enumerate(faces):
        rname = names[k]
        ring = lambda c: c.rings[rname]  # noqa: E731
        height = col(lambda c: ring(c).height)
        blade = col(lambda c: ring(c).blade_height)
        width = col(lambda c: ring(c).width)
        share = 0.5 if rail else 1.0
        b = np.where(rail != 0, blade, height)
        face_geom[:, f, rp.FG_RING] = k
        face_geom[:, f, rp.FG_Z] = z_ring[:, k] + rail * (height - blade) / 2
        face_geom[:, f, rp.FG_TENSION] = share * col(lambda c: ring(c).tangential_force) / (bore / 2)
        # a rail's back is its own inner edge (blade height), a ring's its full height
        face_geom[:, f, rp.FG_BACK] = b * (bore - 2 * width) / bore
        face_geom[:, f, rp.FG_UP] = code("up", k)
        face_geom[:, f, rp.FG_DOWN] = code("down", k)
        face_geom[:, f, rp.FG_BEHIND] = code("behind", k)
        face_geom[:, f, rp.FG_CIRCUMFERENCE] = math.pi * bore
        face_geom[:, f, rp.FG_RAIL] = rail
        # the oil ring's upper face drains its top pool into the groove at TDC, its lower
        # face its bottom pool to the sump at BDC
        oil_ring = cases[0].rings[rname].kind == "oil_control"
        face_geom[:, f, rp.FG_DRAIN_TOP] = float(oil_ring and rail <= 0)
        face_geom[:, f, rp.FG_DRAIN_BOTTOM] = float(oil_ring and rail >= 0)
        s_ring = col(lambda c: ring(c).surface.sigma)
        par[:, f, rs.P_B] = b
        par[:, f, rs.P_CROWN] = col(lambda c: ring(c).crown_height)
        par[:, f, rs.P_OFFSET] = np.where(rail != 0, 0.0, -col(lambda c: ring(c).offset))
        par[:, f, rs.P_NODES] = col(lambda c: c.numerics.profile_nodes)
        par[:, f, rs.P_ROUGH] = 1.0
        par[:, f, rs.P_SIG1] = s_liner
        par[:, f, rs.P_SIG2] = s_ring
        par[:, f, rs.P_GAM1] = col(lambda c: c.liner.surface.peklenik)
        par[:, f, rs.P_GAM2] = col(lambda c: ring(c).surface.peklenik)
        par[:, f, rs.P_SIGS] = np.hypot(ss_liner, col(lambda c: _summit_sigma(ring(c).surface)))
        par[:, f, rs.P_DENS] = 0.5 * (col(lambda c: c.liner.surface.summit_density)
                                      + col(lambda c: ring(c).surface.summit_density))
        par[:, f, rs.P_BETA] = 0.5 * (col(lambda c: c.liner.surface.summit_radius)
                                      + col(lambda c: ring(c).surface.summit_radius))
        par[:, f, rs.P_EPRIME] = composite_modulus(
            e_liner, nu_liner, col(lambda c: ring(c).material.youngs_modulus),
            col(lambda c: ring(c).material.poisson_ratio))
        par[:, f, rs.P_MUCT] = col(lambda c: ring(c).contact_friction)
    return face_geom, par


def _liner_grids(cases, face_geom, par):
    """Per-case liner grid: (z0 (B,), dz (B,), nz (B,)) from each case's own ring travel."""
    dz = case_column(cases, lambda c: c.numerics.liner_node_spacing)
    r = case_column(cases, lambda c: c.engine.stroke / 2)
    rod = case_column(cases, lambda c: c.engine.conrod_length)
    e = case_column(cases, lambda c: c.engine.pin_offset)
    # piston travel from TDC to BDC (eq. 1; longer than the stroke with a pin offset)
    stroke = np.sqrt((rod + r) ** 2 - e ** 2) - np.sqrt((rod - r) ** 2 - e ** 2)
    b = par[:, :, rs.P_B]
    # the top ring's top edge at TDC, the upper end of all ring travel, is a cell
    # boundary: oil is picked up and laid over exact lengths, so a cell that edge cut
    # in two would keep, cycle after cycle, the share above it that no ring reaches
    z_top = -0.5 * b[:, 0] - 1.5 * dz
    edge = face_geom[:, :, rp.FG_Z] + 0.5 * b     # lower edge of every face at TDC
    lowest = np.argmax(edge, axis=1)
    z_low = edge[np.arange(len(cases)), lowest]
    z_bottom = z_low + stroke + b[np.arange(len(cases)), lowest] + 2 * dz
    nz = np.ceil((z_bottom - z_top) / dz).astype(np.int64) + 1
    return z_top, dz, nz, z_low


def _lube_settings(cases, grid) -> np.ndarray:
    """lube[c, LS_*] of every case."""
    def col(f):
        return case_column(cases, f)

    z0, dz, nz, _ = grid
    lube = np.zeros((len(cases), rp.N_LUBE))
    lube[:, rp.LS_Z0] = z0
    lube[:, rp.LS_DZ] = dz
    lube[:, rp.LS_NZ] = nz
    lube[:, rp.LS_OIL_SUPPLY] = col(lambda c: c.liner.oil_supply)
    lube[:, rp.LS_H_LO] = col(lambda c: c.numerics.film_min)
    lube[:, rp.LS_H_HI] = col(lambda c: c.numerics.film_max)
    lube[:, rp.LS_NEWTON_TOL] = col(lambda c: c.numerics.newton_tolerance)
    lube[:, rp.LS_NEWTON_MAXIT] = col(lambda c: c.numerics.newton_max_iterations)
    lube[:, rp.LS_DAMPING] = col(lambda c: c.numerics.newton_damping)
    # finite-difference step in ln h: the film load is piecewise smooth in h (its
    # full/partial sets change in steps of a node); 1e-3 keeps the derivative within
    # ~1 % and steps over single-node kinks
    lube[:, rp.LS_DU_FD] = 1e-3
    lube[:, rp.LS_MAX_PASSES] = rs.max_passes(col(lambda c: c.numerics.profile_nodes))
    lube[:, rp.LS_RHO_OIL] = col(lambda c: c.oil.density)
    lube[:, rp.LS_THROW_LAYERS] = col(lambda c: c.consumption.throw_off_layers)
    lube[:, rp.LS_SWIRL] = col(lambda c: c.consumption.swirl_ratio)
    lube[:, rp.LS_OIL_MOLAR_MASS] = col(lambda c: c.oil.volatility.molar_mass)
    lube[:, rp.LS_ANTOINE_A] = col(lambda c: c.oil.volatility.antoine_a)
    lube[:, rp.LS_ANTOINE_B] = col(lambda c: c.oil.volatility.antoine_b)
    lube[:, rp.LS_ANTOINE_C] = col(lambda c: c.oil.volatility.antoine_c)
    lube[:, rp.LS_EFFECTIVE_DENSITY] = col(lambda c: c.oil.volatility.effective_density)
    lube[:, rp.LS_VOGEL_A] = col(lambda c: c.oil.vogel_a)
    lube[:, rp.LS_VOGEL_B] = col(lambda c: c.oil.vogel_b)
    lube[:, rp.LS_VOGEL_C] = col(lambda c: c.oil.vogel_c)
    lube[:, rp.LS_T_LAND] = col(lambda c: c.piston.land_temperature[1])
    lube[:, rp.LS_LAND_CLEARANCE] = col(lambda c: (c.engine.bore - c.piston.land_diameter[1]) / 2)
    lube[:, rp.LS_GAS_MOLAR_MASS] = col(lambda c: c.gas.molar_mass)
    return lube


def build_lube_batch(cases: list[Case]) -> LubeBatch:
    """Face and liner arrays for all cases (cases share the ring-pack layout)."""
    names = cases[0].ring_names
    B = len(cases)
    faces = _faces(cases)
    F = len(faces)

    def col(f):
        return case_column(cases, f)

    z_ring = ring_centres(cases)   # ring centre positions below the top ring's centre
    face_geom, par = _face_arrays(cases, faces, z_ring)
    n_nodes = int(col(lambda c: c.numerics.profile_nodes).max())
    grid = _liner_grids(cases, face_geom, par)
    z0, dz, nz, z_low = grid
    NZ = int(nz.max())
    j = np.arange(NZ)
    own = j[None, :] < nz[:, None]
    z = np.where(own, z0[:, None] + dz[:, None] * j[None, :], np.nan)
    t_liner = liner_temperature(cases, np.nan_to_num(z, nan=0.0))
    eta = vogel_viscosity(t_liner, col(lambda c: c.oil.vogel_a)[:, None],
                          col(lambda c: c.oil.vogel_b)[:, None],
                          col(lambda c: c.oil.vogel_c)[:, None])
    supply = col(lambda c: c.liner.oil_supply)
    # start: the supply film below the oil ring's lowest edge at TDC (the nodes the
    # TDC reset restores), a clean liner above it, where only the rings bring oil.
    # A liner flooded everywhere at the start put several EA111 points on long
    # transients or on a second, period-2 state (docs/limitations.md, cases/ea111/README.md)
    liner_film = np.where(own & (z > z_low[:, None]), supply[:, None], 0.0)
    face_state = np.zeros((B, F, rp.N_FACE_STATE))
    face_state[:, :, rp.FS_H] = 2.0e-6            # start of the first cycle's Newton
    face_state[:, :, rp.FS_H_PREV] = 2.0e-6
    face_state[:, :, rp.FS_H_PREV2] = 2.0e-6
    face_state[:, :, rp.FS_Z_PREV] = face_geom[:, :, rp.FG_Z]   # piston at TDC
    face_state[:, :, rp.FS_SGN] = -1.0                           # starts down-stroke
    film = np.zeros((B * F, rs.N_FILM, n_nodes))
    film[:, rs.FILM_FULL] = 1.0                   # the first solve starts from a full film
    face_names = []
    for k, rail in faces:
        face_names.append(names[k] + {-1: "_top_rail", 0: "", 1: "_bottom_rail"}[rail])
    return LubeBatch(face_geom, face_state, _lube_settings(cases, grid), liner_film,
                     liner_film.copy(), eta, t_liner, z, nz, par.reshape(B * F, rs.N_PAR),
                     np.zeros((B * F, 2)), film, [k for k, _ in faces], face_names, n_nodes)
