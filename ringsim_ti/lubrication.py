"""Cases -> kernel inputs of the ring faces and the liner (leading axis = case).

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
  sqrt(sigma_liner^2 + sigma_ring^2); summit density and radius the means of
  the two surfaces (Table 17 = means of Table 16); 1/E' = (1 - nu1^2)/E1 +
  (1 - nu2^2)/E2 (Table 17's 77 GPa);
- viscosity on the liner nodes from the liner temperature profile (linear
  between the given points, constant beyond) and Vogel eq. 133 (degC);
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


@dataclass
class LubeBatch:
    face_geom: np.ndarray      # (B, F, N_FACE_GEOM)
    face_state: np.ndarray     # (B, F, N_FACE_STATE)
    lube: np.ndarray           # (B, N_LUBE)
    liner_film: np.ndarray     # (B, NZ) [m], advanced in place by the kernels
    liner_film_start: np.ndarray  # (B, NZ) [m], the film the run starts from
    liner_eta: np.ndarray      # (B, NZ) [Pa s]
    liner_z: np.ndarray        # (NZ,) [m]
    par: np.ndarray            # (B*F, N_PAR)
    prof: np.ndarray           # (B*F, 2) unused profile table
    face_ring: list[int]       # ring index of each face
    face_names: list[str]
    n_nodes: int


def liner_temperature(cases: list[Case], z: np.ndarray) -> np.ndarray:
    """Liner surface temperature [K] of every case at the liner positions z [m] (B, NZ):
    linear in the case's temperature profile, constant beyond its ends."""
    return np.array([np.interp(z, c.liner.temperature_position, c.liner.temperature)
                     for c in cases])


def vogel_viscosity(t_kelvin, a, b, c):
    """Dynamic viscosity [Pa s]: eta = a exp(b / (T - c)), T in degC (eq. 133)."""
    return a * np.exp(b / (np.asarray(t_kelvin) - 273.15 - c))


def build_lube_batch(cases: list[Case]) -> LubeBatch:
    """Face and liner arrays for all cases (cases share the ring-pack layout)."""
    names = cases[0].ring_names
    n_rings = len(names)
    B = len(cases)
    c0 = cases[0]
    faces = []   # (ring index, rail: -1 top, 0 single, +1 bottom)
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
    F = len(faces)
    n_nodes = int(c0.numerics.profile_nodes)

    def col(f):
        return case_column(cases, f)

    bore = col(lambda c: c.engine.bore)
    # ring centre positions below the top ring's centre
    z_ring = np.zeros((B, n_rings))
    for k in range(1, n_rings):
        hk1 = col(lambda c: c.rings[names[k - 1]].height)
        hk = col(lambda c: c.rings[names[k]].height)
        z_ring[:, k] = z_ring[:, k - 1] + hk1 / 2 + col(lambda c: c.piston.land_height[k]) + hk / 2
    face_geom = np.zeros((B, F, rp.N_FACE_GEOM))
    par = np.zeros((B, F, rs.N_PAR))
    n_gas = n_rings - 1

    def code(kind: str, k: int) -> float:
        """Pressure source of ring k: 'up' land above, 'down' land below, 'behind'."""
        if k >= n_gas:
            return -2.0                       # oil ring: crankcase all round
        if kind == "behind":
            return float(2 * k)
        if kind == "up":
            return -1.0 if k == 0 else float(2 * k - 1)
        return -2.0 if k == n_gas - 1 else float(2 * k + 1)

    e_liner = col(lambda c: c.liner.material.youngs_modulus)
    nu_liner = col(lambda c: c.liner.material.poisson_ratio)
    s_liner = col(lambda c: c.liner.surface.sigma)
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
        face_geom[:, f, rp.FG_DRAIN] = 1.0 if ring(c0).kind == "oil_control" else 0.0
        face_geom[:, f, rp.FG_CIRCUMFERENCE] = math.pi * bore
        face_geom[:, f, rp.FG_RAIL] = rail
        s_ring = col(lambda c: ring(c).surface.sigma)
        par[:, f, rs.P_B] = b
        par[:, f, rs.P_CROWN] = col(lambda c: ring(c).crown_height)
        par[:, f, rs.P_OFFSET] = np.where(rail != 0, 0.0, -col(lambda c: ring(c).offset))
        par[:, f, rs.P_ROUGH] = 1.0
        par[:, f, rs.P_SIG1] = s_liner
        par[:, f, rs.P_SIG2] = s_ring
        par[:, f, rs.P_GAM1] = col(lambda c: c.liner.surface.peklenik)
        par[:, f, rs.P_GAM2] = col(lambda c: ring(c).surface.peklenik)
        par[:, f, rs.P_SIGS] = np.hypot(s_liner, s_ring)
        par[:, f, rs.P_DENS] = 0.5 * (col(lambda c: c.liner.surface.summit_density)
                                      + col(lambda c: ring(c).surface.summit_density))
        par[:, f, rs.P_BETA] = 0.5 * (col(lambda c: c.liner.surface.summit_radius)
                                      + col(lambda c: ring(c).surface.summit_radius))
        par[:, f, rs.P_EPRIME] = composite_modulus(
            e_liner, nu_liner, col(lambda c: ring(c).material.youngs_modulus),
            col(lambda c: ring(c).material.poisson_ratio))
        par[:, f, rs.P_MUCT] = col(lambda c: ring(c).contact_friction)
    # liner grid: from above the top ring's top edge at TDC to below the oil
    # ring's bottom edge at BDC (the longest stroke of the batch)
    dz = float(c0.numerics.liner_node_spacing)
    stroke = max(c.engine.stroke for c in cases) * 1.002
    z_top = -float(np.max(par[:, 0, rs.P_B])) - 2 * dz
    z_bottom = float(np.max(face_geom[:, -1, rp.FG_Z] + par[:, -1, rs.P_B])) + stroke + 2 * dz
    nz = int(math.ceil((z_bottom - z_top) / dz)) + 1
    z = z_top + dz * np.arange(nz)
    t_liner = liner_temperature(cases, z)
    eta = vogel_viscosity(t_liner, col(lambda c: c.oil.vogel_a)[:, None],
                          col(lambda c: c.oil.vogel_b)[:, None],
                          col(lambda c: c.oil.vogel_c)[:, None])
    supply = col(lambda c: c.liner.oil_supply)
    # start: the supply film below the oil ring's lowest edge at TDC (the nodes the
    # TDC refill restores), a clean liner above it, where only the rings bring oil.
    # A liner flooded everywhere at the start (as before) put several EA111 points
    # on long transients or on a second, period-2 state (README, cases/ea111)
    z_refill = np.max(face_geom[:, :, rp.FG_Z] + 0.5 * par[:, :, rs.P_B], axis=1)
    liner_film = np.where(z[None, :] > z_refill[:, None], supply[:, None], 0.0)
    lube = np.zeros((B, rp.N_LUBE))
    lube[:, rp.LS_Z0] = z_top
    lube[:, rp.LS_DZ] = dz
    lube[:, rp.LS_OIL_SUPPLY] = supply
    lube[:, rp.LS_H_LO] = col(lambda c: c.numerics.film_min)
    lube[:, rp.LS_H_HI] = col(lambda c: c.numerics.film_max)
    lube[:, rp.LS_NEWTON_TOL] = col(lambda c: c.numerics.newton_tolerance)
    lube[:, rp.LS_NEWTON_MAXIT] = col(lambda c: c.numerics.newton_max_iterations)
    lube[:, rp.LS_DAMPING] = col(lambda c: c.numerics.newton_damping)
    # finite-difference step in ln h: the film load carries ~1e-5 relative noise
    # from the PSOR stop and the moving free boundary; 1e-3 keeps the derivative
    # accurate to ~1 % (1e-4 made Newton wander)
    lube[:, rp.LS_DU_FD] = 1e-3
    lube[:, rp.LS_RE_TOL] = col(lambda c: c.numerics.reynolds_tolerance)
    lube[:, rp.LS_RE_MAXSW] = col(lambda c: c.numerics.reynolds_max_sweeps)
    omega = col(lambda c: c.numerics.sor_relaxation)
    # automatic SOR factor: somewhat below the Laplacian optimum 2/(1 + sin(pi/(n-1))),
    # which converges slowly once the cavitation projection is active
    lube[:, rp.LS_OMEGA] = np.where(omega > 0, omega,
                                    2.0 / (1.0 + 2.0 * math.sin(math.pi / (n_nodes - 1))))
    lube[:, rp.LS_CHECK] = 10
    lube[:, rp.LS_RHO_OIL] = col(lambda c: c.oil.density)
    lube[:, rp.LS_THROW_LAYERS] = col(lambda c: c.consumption.throw_off_layers)
    face_state = np.zeros((B, F, rp.N_FACE_STATE))
    face_state[:, :, rp.FS_H] = 2.0e-6            # start of the first cycle's Newton
    face_state[:, :, rp.FS_Z_PREV] = face_geom[:, :, rp.FG_Z]   # piston at TDC
    face_state[:, :, rp.FS_SGN] = -1.0                           # starts down-stroke
    face_names = []
    for k, rail in faces:
        face_names.append(names[k] + {-1: "_top_rail", 0: "", 1: "_bottom_rail"}[rail])
    return LubeBatch(face_geom, face_state, lube, liner_film, liner_film.copy(), eta, z,
                     par.reshape(B * F, rs.N_PAR), np.zeros((B * F, 2)),
                     [k for k, _ in faces], face_names, n_nodes)
