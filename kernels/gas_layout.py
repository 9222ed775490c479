"""Column layout of the gas-flow kernel's input arrays (kernels/gasflow.py).

Plain integers, no Taichi: ringsim_ti.batch fills the arrays (and ``ringsim check``
validates a case) without importing Taichi and the kernel modules.
"""

# columns of ring_gas[c, k, :]
RG_GAP_AREA = 0            # m^2, orifice area of the ring gap (eq. 11)
RG_FLANK_LENGTH = 1        # m, radial length of the groove flank path
RG_SIDE_CLEARANCE = 2      # m, total axial clearance in the groove
RG_RESIDUAL = 3            # m, flanks' finish, added to the gap the ring's position leaves
RG_CIRCUMFERENCE = 4       # m, mean circumference of the flank path
RG_SIDE_AREA = 5           # m^2, axial face area of the ring
RG_MASS = 6                # kg, ring mass
RG_GROOVE_T = 7            # K, groove temperature
RG_FRICTION_AXIAL = 8      # N, liner friction on the ring from the films (positive downwards)
RG_FLANK_SIGMA = 9         # m, composite summit roughness of ring side and groove flank
RG_FLANK_CONTACT = 10      # N, A K E' of the flanks' Greenwood-Tripp contact (ring_axial)
RG_FLANK_DAMPING = 11      # 1, damping ratio zeta of the flank contact
RG_FRICTION_COEFF = 12     # 1, liner friction coefficient of the gas-flow-only model (0: none)
RG_TENSION_LOAD = 13       # N, radial load of the ring's pretension on the liner, 2 pi F_t
RG_FACE_AREA = 14          # m^2, running-face area pi bore height (radial gas loads)
RG_FLANK_VISCOSITY = 15    # Pa s, gas viscosity at RG_GROOVE_T (the kernel sets it per cycle)
N_RING_COLUMNS = 16

# rows of the integrated state past the n_vol pressures: per gas ring k, row
# n_vol + N_RING_STATE k + ST_*
ST_LIFT = 0                # m, ring lift above the groove's lower flank
ST_VELOCITY = 1            # m/s, axial ring velocity (+ towards the chamber)
ST_MASS_GAP = 2            # kg since the cycle start through the ring gap (+ down)
ST_MASS_FLANK = 3          # kg since the cycle start through the lower flank (+ down)
N_RING_STATE = 4


def n_state(n_vol: int, n_gas: int) -> int:
    """Rows of the gas flow's integrated state: pressures, then the rings' rows."""
    return n_vol + N_RING_STATE * n_gas

# columns of volumes[c, i, :]
VOL_VOLUME = 0             # m^3
VOL_TEMPERATURE = 1        # K
N_VOLUME_COLUMNS = 2

# columns of scalars[c, :]
CS_OMEGA = 0               # rad/s
CS_CRANK_RADIUS = 1        # m
CS_CONROD = 2              # m
CS_PIN_OFFSET = 3          # m
CS_P_CRANKCASE = 4         # Pa
CS_T_TOP_LAND = 5          # K, gas in the top-land crevice
CS_T_BOTTOM_LAND = 6       # K, gas in the land below the last sealing ring
CS_R_GAS = 7               # J/(kg K), specific gas constant
CS_KAPPA = 8               # 1
N_SCALAR_COLUMNS = 9
