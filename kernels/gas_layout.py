"""Column layout of the gas-flow kernel's input arrays (kernels/gasflow.py).

Plain integers, no Taichi: ringsim_ti.batch fills the arrays (and ``ringsim check``
validates a case) without importing Taichi and the kernel modules.
"""

# columns of ring_gas[c, k, :]
RG_GAP_AREA = 0            # m^2, orifice area of the ring gap (eq. 11)
RG_FLANK_LENGTH = 1        # m, radial length of the groove flank path
RG_SIDE_CLEARANCE = 2      # m, total axial clearance in the groove
RG_RESIDUAL = 3            # m, flank gap left when seated
RG_CIRCUMFERENCE = 4       # m, mean circumference of the flank path
RG_SIDE_AREA = 5           # m^2, axial face area of the ring
RG_MASS = 6                # kg, ring mass
RG_GROOVE_T = 7            # K, groove temperature
RG_FRICTION_AXIAL = 8      # N, liner friction on the ring (positive downwards)
N_RING_COLUMNS = 9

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
