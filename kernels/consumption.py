"""Lubricating oil consumption: evaporation, blow-back entrainment, throw-off
[thesis ch. 4.11, eq. 71-105; property data ch. 6.6, eq. 122-132, Tables 18-22].

What it models (per case and crank step, SI units throughout)
    * Evaporation from the oil film on the free liner surface above the top
      ring [eq. 71-99]: convective mass transfer of oil vapour into the
      charge, mdot = A_free k_c p_vap / (R_vap T) with A_free = pi D s_free
      [eq. 77-78]; k_c = Sh D_AB / L from the laminar flat-plate correlation
      Sh = 0.664 Re^(1/2) Sc^(1/3) [eq. 82-83, 86]; Re = L v / nu with
      L = pi D [eq. 84, 128] and v the vector sum of the swirl velocity
      R_s pi D n / 60 and the piston velocity [eq. 85, 129-130]; D_AB from
      kinetic gas theory (Fuller) or the modified Stokes-Einstein relation
      [eq. 123-124] (module notes item 3); charge = air with
      Sutherland viscosity [eq. 126, Table 20], ideal-gas density [eq. 127]
      and c_p of Table 22; oil-vapour pressure from Antoine's equation
      [eq. 89/131] with R_vap = R_u / M_oil [eq. 88/122]; oil-surface
      temperature from the film heat balance [eq. 90-98] with the laminar
      Nusselt correlation [eq. 92-93] and Pr = eta c_p / lambda [eq. 96/132].
    * Blow-back entrainment [eq. 105]: oil carried into the chamber by the
      reverse gas flow through the top ring, from the film on the top/second
      land.
    * Throw-off [eq. 100-104]: the oil accumulated at the top ring's leading
      edge, split into n layers with a linear (Couette) velocity profile; a
      layer whose inertia force (piston deceleration on the upstroke) exceeds
      the viscous force between it and its neighbour leaves at its own
      velocity [eq. 102], capped by the accumulated volume [eq. 103]. The
      ring pack integrates eq. 102 over each crank step
      (:func:`throw_off_volume_step`: the sliding speed falls to zero within
      the last step before TDC) with the layers spanning the gap at the
      leading edge: the Couette profile needs the liner and the ring face as
      its walls, so only the oil under the converging edge is exposed (thesis
      ch. 6.6.3); oil piled up beyond the edge stays in the pool.

Assumptions
    * The charge is air (molar mass 28.96 g/mol, Table 19) for every property
      of the evaporation model, as in the thesis; its properties are taken at
      the charge temperature T_gas (eq. 126-127 as printed).
    * The oil vapour partial pressure far from the film is zero [eq. 75].
    * The boundary layer is laminar at the film (thesis ch. 4.11.1) although
      Re = pi D v / nu reaches ~2e6 on the EA111 full-load traces, above the
      ~5e5 transition of the flat-plate correlation.
    * Thermal conductivity of the charge (needed in eq. 92 and 132, not given
      in the thesis): Sutherland's law for air with lambda_0 = 0.0241 W/(m K)
      at T_0 = 273 K and S = 194 K (F. M. White, Viscous Fluid Flow, 3rd ed.,
      Table 1-3, the same source family as Table 20's viscosity constants).
    * Physical constants are exact SI values (k_B = 1.380649e-23 J/K,
      N_A = 6.02214076e23 1/mol; Table 19 rounds them to 1.38e-23 and
      6.02e23, a 5e-4 relative difference in D_AB) and R_u = 8.3144598
      J/(mol K) as in ringsim_ti.constants.

Thesis errors found and what this module does instead
    1. eq. 98 (oil-surface temperature) has both signs wrong:
       T_oil = (lambda/h T_cyl - alpha T_gas)/(lambda/h - alpha) puts the film
       surface *below* the liner temperature when the gas is hotter, and is
       singular at alpha = lambda/h. The balance of eq. 90-91,
       lambda/h (T_oil - T_cyl) = alpha (T_gas - T_oil), gives
       T_oil = (lambda/h T_cyl + alpha T_gas)/(lambda/h + alpha), used here in
       the form T_cyl + (T_gas - T_cyl) alpha h / (lambda + alpha h).
    2. eq. 97 (thermal conductivity of hydrocarbon liquids) as printed,
       418.4e-4 (333 - 0.19 T[degC]), gives 13 W/(m K) at 100 degC, 100 times
       an oil's ~0.13 W/(m K) (handbook engine oil: 0.137 at 373 K). Read
       in units of 1e-6 cal/(s cm K), 1 cal/(s cm K) = 418.4 W/(m K), the
       correlation gives the right magnitude, so the factor is 418.4e-6 =
       4.184e-4 W/(m K) (used here: 0.131 W/(m K) at 100 degC); the printed
       1e-4 is a factor 100 off (inferred from the magnitude; the original
       source was not available).
    3. eq. 87/123 (Stokes-Einstein) divides by the *kinematic* viscosity
       nu_gas; k_B T / (nu r) has units kg/(m s), not m^2/s. The relation is
       D = k_B T / (6 pi eta r) with the dynamic viscosity eta (used here).
       Note the relation is a liquid-phase law: for a gas it gives ~3e-8
       m^2/s, independent of pressure, where kinetic gas theory gives ~1e-5
       m^2/s at 1 bar falling as 1/p. DIFFUSION_KINETIC (the default of the
       case files) uses the Fuller-Schettler-Giddings correlation instead, the
       oil taken as the n-alkane of its molar mass; DIFFUSION_STOKES_EINSTEIN
       keeps eq. 123 (with the dynamic viscosity) for comparison with the
       thesis. The kinetic value raises the EA111 evaporation ~30x (at 20-50
       bar in the cylinder D is ~1e-6 m^2/s).
    4. eq. 99 / eq. 89 evaluate the vapour pressure at T_vapor, the mean of
       oil-surface and charge temperature. The mean is the boundary-layer
       *film* temperature of the cited source [25], used there for fluid
       properties; the interface vapour pressure is the saturation pressure
       at the liquid surface (phase equilibrium at T_oil, thesis ch. 6.6.1 f
       says as much). With T_gas of 1000-2000 K the mean lies far above the
       boiling point (and above n-pentacosane's critical point) and Antoine
       gives tens of bar of "vapour" pressure (147 bar at T_vapor = 977 K),
       i.e. kg/h of evaporation (about 4 kg/h for the EA111 at full load).
       Default INTERFACE_SURFACE: p_vap = p_sat(T_oil), c = p_vap/(R T_oil).
       INTERFACE_THESIS reproduces eq. 77/89/99 as printed (T_vapor in both).
    5. eq. 105 (blow-back) multiplies the gas *mass* flow by
       3 eta_gas h_oil^2 / (eta_oil h_gas^2), which is the *volume*-flux ratio
       of the two-layer flow (Poiseuille gas flow over an oil film driven by
       the interfacial shear tau = G h_gas / 2: q_oil = tau h_oil^2/(2 eta_oil),
       q_gas = G h_gas^3/(12 eta_gas)). The oil mass flow needs the density
       ratio rho_oil/rho_gas as well (~100-1000); used here. Passing
       rho_oil = rho_gas reproduces eq. 105 as printed.
    6. eq. 122: 8.314/350.18 = 0.023742 J/(g K), printed as 23.75e-3
       (rounding); with R_u = 8.3144598 J/(mol K) it is 23.743 J/(kg K).
    7. Cross references: "equation 79" in 6.6.1 means 77; "equations 74 and
       81" before eq. 80 mean 76 and 79; Re is "stated in equation 86" but
       is 84; the velocity superposition "equation 87" is 85; "equation 97
       into 96" before eq. 96 means 95 into 94. Table 19 gives the molar
       masses in g/mol; eq. 123 needs kg/mol for a radius in metres.
    8. eq. 126 (Sutherland) puts (T_0 + S)/(T + S) under the square root as
       well; Sutherland's law is eta_0 (T/T_0)^(3/2) (T_0 + S)/(T + S) (the
       printed form gives 2.44e-5 Pa s for air at 100 degC, 12 % above the
       handbook 2.17e-5). The law is used here.
    9. Not an error, a caution: Table 21's Antoine constants put the normal
       boiling point of n-pentacosane at 664.0 K, 11 K below the handbook
       675.1 K (NIST WebBook), so they are an extrapolation there; around
       liner temperatures (400-500 K) they are the thesis data.

Conventions
    Piston velocity and acceleration as in kinematics.py: positive towards the
    crankshaft (v < 0 on the upstroke; a > 0 decelerates an upstroke).
    Signed gas flows as in gasflow.py's traces: mdot_blowback > 0 is gas from
    the top land into the chamber.
"""
import taichi as ti

from . import polynomial_exp as pe

# --- physical constants -------------------------------------------------------
R_UNIVERSAL = 8.3144598        # J/(mol K), as ringsim_ti.constants (eq. 114)
K_BOLTZMANN = 1.380649e-23     # J/K (Table 19: 1.38e-23)
N_AVOGADRO = 6.02214076e23     # 1/mol (Table 19: 6.02e23)
LN10 = 2.302585092994046

# --- the charge: air ----------------------------------------------------------
M_AIR = 0.02896                # kg/mol, Table 19 (solvent)
ETA0_AIR = 1.716e-5            # Pa s, Table 20
T0_AIR = 273.0                 # K, Table 20
S_ETA_AIR = 111.0              # K, Table 20
LAMBDA0_AIR = 0.0241           # W/(m K), White, Viscous Fluid Flow, Table 1-3
S_LAMBDA_AIR = 194.0           # K, same
CP_AIR = 1121.0                # J/(kg K), Table 22
FLAT_PLATE = 0.664             # laminar flat plate, mean over L (eq. 83, 93)
SWIRL_RATIO_THESIS = 2.0       # eq. 130 (a default for callers; passed as argument)

# interface-temperature model of the evaporation (compile-time switch)
INTERFACE_SURFACE = 0          # p_sat and concentration at the oil-surface temperature
INTERFACE_THESIS = 1           # eq. 77/89/99 as printed: both at (T_oil + T_gas)/2

# diffusion-coefficient model of the evaporation (compile-time switch, module notes item 3)
DIFFUSION_STOKES_EINSTEIN = 0  # eq. 123-124 (thesis; a liquid-phase law)
DIFFUSION_KINETIC = 1          # Fuller-Schettler-Giddings gas-phase correlation

# atomic and molecular diffusion volumes of the Fuller correlation [1]
# (Fuller, Schettler, Giddings 1966/1969; Poling, Prausnitz, O'Connell, The
# Properties of Gases and Liquids, 5th ed., Table 11-1)
FULLER_V_CARBON = 15.9
FULLER_V_HYDROGEN = 2.31
FULLER_V_AIR = 19.7
M_CH2 = 0.014027               # kg/mol, one CH2 group of an n-alkane
M_H2 = 0.002016                # kg/mol, the two end hydrogens of CnH(2n+2)

# columns of case scalars for evaporation_batch / properties_batch
CS_SPEED_RPM = 0               # rpm
CS_BORE = 1                    # m
CS_SWIRL_RATIO = 2             # 1
CS_MOLAR_MASS = 3              # kg/mol (oil)
CS_ANTOINE_A = 4               # 1, log10(p/bar) = A - B/(T/K + C)
CS_ANTOINE_B = 5               # K
CS_ANTOINE_C = 6               # K
CS_EFFECTIVE_DENSITY = 7       # kg/m^3 (eq. 123)
N_CASE_COLUMNS = 8

# columns of per-step inputs of evaporation_batch: steps[c, j, :]
EI_P_GAS = 0                   # Pa, cylinder pressure
EI_T_GAS = 1                   # K, charge temperature
EI_T_LINER = 2                 # K, liner temperature under the film
EI_H_FILM = 3                  # m, oil film on the free liner surface
EI_LENGTH = 4                  # m, exposed (free, oil-wetted) liner length s_free
EI_V_PISTON = 5                # m/s, piston velocity
N_EVAP_INPUTS = 6

# columns of the evaporation state (evaporation_state, evaporation_batch out)
EV_MDOT = 0                    # kg/s, evaporated mass flow (eq. 77)
EV_FLUX = 1                    # kg/(m^2 s), per unit free area
EV_T_OIL = 2                   # K, oil-surface temperature (eq. 98, corrected)
EV_T_VAPOR = 3                 # K, (T_oil + T_gas)/2 (eq. 99)
EV_P_VAPOR = 4                 # Pa, interface vapour pressure
EV_K_C = 5                     # m/s, mass transfer coefficient (eq. 82)
EV_D_AB = 6                    # m^2/s, diffusion coefficient (eq. 123)
EV_RE = 7                      # 1 (eq. 84)
EV_SC = 8                      # 1 (eq. 86)
EV_SH = 9                      # 1 (eq. 83)
EV_PR = 10                     # 1 (eq. 132)
EV_ALPHA = 11                  # W/(m^2 K), gas-side heat transfer (eq. 92-93)
EV_LAMBDA_OIL = 12             # W/(m K), oil conductivity (eq. 97, corrected)
EV_NU_GAS = 13                 # m^2/s, charge kinematic viscosity (eq. 125)
EV_V_CHARGE = 14               # m/s, charge velocity (eq. 85)
N_EVAP_OUT = 15

# columns of properties_batch out[c, j, :] (at T = t[c, j], p = p[c, j])
PR_P_VAPOR = 0                 # Pa, Antoine (eq. 131)
PR_R_VAPOR = 1                 # J/(kg K), eq. 122
PR_ETA_AIR = 2                 # Pa s, eq. 126
PR_LAMBDA_AIR = 3              # W/(m K), Sutherland-type (White)
PR_RHO_AIR = 4                 # kg/m^3, eq. 127
PR_NU_AIR = 5                  # m^2/s, eq. 125
PR_PR_AIR = 6                  # 1, eq. 132
PR_LAMBDA_OIL = 7              # W/(m K), eq. 97 (corrected)
PR_D_AB = 8                    # m^2/s, eq. 123 with T_oil = T and eta = eta_air(T)
PR_V_CHARGE = 9                # m/s, eq. 85/129 with v_piston = p[c, j] read as m/s
N_PROPERTY_OUT = 10

# columns of per-step inputs of evaporation_liner_batch: steps[c, j, :]
EL_P_GAS = 0                   # Pa, cylinder pressure
EL_T_GAS = 1                   # K, charge temperature
EL_H_FILM = 2                  # m, mean oil film on the free liner surface
EL_Z_FREE = 3                  # m, lower end of the free liner surface (top ring's top edge)
EL_V_PISTON = 4                # m/s, piston velocity
N_EVAP_LINER_INPUTS = 5

# columns of per-step inputs of blowback_batch: steps[c, j, :]
BI_MDOT = 0                    # kg/s, signed, > 0 from the top land into the chamber
BI_ETA_GAS = 1                 # Pa s, gas in the land
BI_ETA_OIL = 2                 # Pa s, oil on the land
BI_H_OIL = 3                   # m, mean oil film height on the land
BI_H_GAS = 4                   # m, gas layer height above it
BI_RHO_GAS = 5                 # kg/m^3, gas in the land
BI_RHO_OIL = 6                 # kg/m^3
N_BLOWBACK_INPUTS = 7

# columns of per-step inputs of throw_off_batch: steps[c, j, :]
TI_V_ACC = 0                   # m^3, accumulated oil at the top ring's leading edge
TI_H_POOL = 1                  # m, radial height of the accumulated oil
TI_ACCEL = 2                   # m/s^2, piston acceleration (positive towards the crank)
TI_V_PISTON = 3                # m/s, piston velocity (positive towards the crank)
TI_ETA_OIL = 4                 # Pa s
TI_RHO_OIL = 5                 # kg/m^3
TI_BORE = 6                    # m
TI_DT = 7                      # s, time step the cap of eq. 103 refers to
TI_V_END = 8                   # m/s, piston velocity at the step end (throw_off_step_batch)
N_THROWOFF_INPUTS = 9

EvapState = ti.types.vector(N_EVAP_OUT, ti.f64)


# --- properties ---------------------------------------------------------------
@ti.func
def antoine_vapour_pressure(t: ti.f64, antoine_a: ti.f64, antoine_b: ti.f64,
                            antoine_c: ti.f64) -> ti.f64:
    """Saturation vapour pressure [Pa] at t [K] (eq. 89/131, Table 21):
    log10(p / bar) = A - B / (t + C). Underflows to exactly 0 for A << 0."""
    return 1.0e5 * ti.exp(LN10 * (antoine_a - antoine_b / (t + antoine_c)))


@ti.func
def specific_gas_constant(molar_mass: ti.f64) -> ti.f64:
    """R_u / M [J/(kg K)] for a molar mass [kg/mol] (eq. 88/122)."""
    return R_UNIVERSAL / molar_mass


@ti.func
def sutherland(t: ti.f64, value_0: ti.f64, t_0: ti.f64, s: ti.f64) -> ti.f64:
    """Sutherland law value_0 (t/t_0)^(3/2) (t_0 + s)/(t + s) (eq. 126 with the square
    root over (t/t_0)^3 only, see module notes item 9); t, t_0, s in K."""
    r = t / t_0
    return value_0 * r * ti.sqrt(r) * (t_0 + s) / (t + s)


@ti.func
def air_viscosity(t: ti.f64) -> ti.f64:
    """Dynamic viscosity of the charge (air) [Pa s] at t [K] (eq. 126, Table 20)."""
    return sutherland(t, ETA0_AIR, T0_AIR, S_ETA_AIR)


@ti.func
def air_conductivity(t: ti.f64) -> ti.f64:
    """Thermal conductivity of the charge (air) [W/(m K)] at t [K]: Sutherland-type law,
    0.0241 W/(m K) at 273 K, S = 194 K (White, Viscous Fluid Flow, Table 1-3)."""
    return sutherland(t, LAMBDA0_AIR, T0_AIR, S_LAMBDA_AIR)


@ti.func
def ideal_gas_density(p: ti.f64, t: ti.f64, molar_mass: ti.f64) -> ti.f64:
    """rho = p M / (R_u T) [kg/m^3]; p [Pa], t [K], molar_mass [kg/mol] (eq. 127)."""
    return p * molar_mass / (R_UNIVERSAL * t)


@ti.func
def kinematic_viscosity(eta: ti.f64, rho: ti.f64) -> ti.f64:
    """nu = eta / rho [m^2/s] (eq. 125)."""
    return eta / rho


@ti.func
def diffusion_size_factor(alpha: ti.f64) -> ti.f64:
    """Bracket 3 alpha / 2 + 1 / (1 + alpha) of eq. 123 [1]; 2 at alpha = 1."""
    return 1.5 * alpha + 1.0 / (1.0 + alpha)


@ti.func
def oil_vapour_diffusivity(t_oil: ti.f64, eta_gas: ti.f64, molar_mass_oil: ti.f64,
                           effective_density: ti.f64, molar_mass_gas: ti.f64) -> ti.f64:
    """Diffusion coefficient of oil vapour in the charge D_AB [m^2/s] (eq. 123-124).

    D = k_B T_oil (3 alpha/2 + 1/(1 + alpha)) / (6 pi eta_gas r),
    r = (3 M_oil / (4 pi rho_eff N_A))^(1/3), alpha = (M_gas / M_oil)^(1/3).
    t_oil [K], eta_gas the *dynamic* viscosity [Pa s] (eq. 123 prints the
    kinematic one: dimensionally wrong, see module notes), molar masses
    [kg/mol], effective_density [kg/m^3]."""
    alpha = ti.pow(molar_mass_gas / molar_mass_oil, 1.0 / 3.0)
    radius = ti.pow(3.0 * molar_mass_oil / (4.0 * ti.math.pi * effective_density * N_AVOGADRO),
                    1.0 / 3.0)
    return K_BOLTZMANN * t_oil * diffusion_size_factor(alpha) / (
        6.0 * ti.math.pi * eta_gas * radius)


@ti.func
def alkane_diffusion_volume(molar_mass: ti.f64) -> ti.f64:
    """Fuller diffusion volume [1] of the n-alkane CnH(2n+2) of the given molar mass
    [kg/mol] (n = (M - M_H2) / M_CH2, not rounded): 15.9 n + 2.31 (2 n + 2)."""
    n = (molar_mass - M_H2) / M_CH2
    return FULLER_V_CARBON * n + FULLER_V_HYDROGEN * (2.0 * n + 2.0)


@ti.func
def fuller_diffusivity(t: ti.f64, p: ti.f64, molar_mass_a: ti.f64, molar_mass_b: ti.f64,
                       volume_a: ti.f64, volume_b: ti.f64) -> ti.f64:
    """Binary gas diffusion coefficient [m^2/s] of the Fuller-Schettler-Giddings
    correlation (Poling et al., eq. 11-4.4):
    D = 1.43e-7 T^1.75 / (p/bar M_AB^(1/2) (V_A^(1/3) + V_B^(1/3))^2),
    M_AB = 2 / (1/M_A + 1/M_B) in g/mol; t [K], p [Pa], molar masses [kg/mol],
    diffusion volumes [1]. Kinetic-theory behaviour: D ~ T^1.75 / p."""
    m_ab = 2.0e3 / (1.0 / molar_mass_a + 1.0 / molar_mass_b)   # g/mol
    sv = ti.pow(volume_a, 1.0 / 3.0) + ti.pow(volume_b, 1.0 / 3.0)
    return 1.43e-7 * ti.pow(t, 1.75) / (p * 1.0e-5 * ti.sqrt(m_ab) * sv * sv)


@ti.func
def schmidt_number(nu: ti.f64, d_ab: ti.f64) -> ti.f64:
    """Sc = nu / D_AB [1] (eq. 86)."""
    return nu / d_ab


@ti.func
def prandtl_number(eta: ti.f64, cp: ti.f64, conductivity: ti.f64) -> ti.f64:
    """Pr = eta c_p / lambda [1] (eq. 96/132); eta [Pa s], cp [J/(kg K)], lambda [W/(m K)]."""
    return eta * cp / conductivity


@ti.func
def charge_velocity(v_piston: ti.f64, speed_rpm: ti.f64, bore: ti.f64,
                    swirl_ratio: ti.f64) -> ti.f64:
    """Charge speed over the film [m/s]: sqrt(v_swirl^2 + v_piston^2) (eq. 85) with
    v_swirl = R_s pi D n / 60 (eq. 129; R_s = 2 in eq. 130); n [rpm], D [m]."""
    v_swirl = swirl_ratio * ti.math.pi * bore * speed_rpm / 60.0
    return ti.sqrt(v_swirl * v_swirl + v_piston * v_piston)


@ti.func
def reynolds_number(velocity: ti.f64, length: ti.f64, nu: ti.f64) -> ti.f64:
    """Re = L v / nu [1] (eq. 84); the thesis' L is pi D (eq. 128)."""
    return length * velocity / nu


@ti.func
def sherwood_number(re: ti.f64, sc: ti.f64) -> ti.f64:
    """Mean Sherwood number of a laminar flat plate, 0.664 Re^(1/2) Sc^(1/3) (eq. 83)."""
    return FLAT_PLATE * ti.sqrt(re) * ti.pow(sc, 1.0 / 3.0)


@ti.func
def mass_transfer_coefficient(re: ti.f64, sc: ti.f64, d_ab: ti.f64, length: ti.f64) -> ti.f64:
    """k_c = Sh D_AB / L [m/s] (eq. 82-83)."""
    return sherwood_number(re, sc) * d_ab / length


@ti.func
def heat_transfer_coefficient(re: ti.f64, pr: ti.f64, conductivity: ti.f64,
                              length: ti.f64) -> ti.f64:
    """alpha = Nu lambda / L [W/(m^2 K)] with Nu = 0.664 Re^(1/2) Pr^(1/3) (eq. 92-93);
    lambda is the charge's conductivity [W/(m K)]."""
    return FLAT_PLATE * ti.sqrt(re) * ti.pow(pr, 1.0 / 3.0) * conductivity / length


@ti.func
def oil_conductivity(t: ti.f64) -> ti.f64:
    """Thermal conductivity of the oil [W/(m K)] at t [K]: 4.184e-4 (333 - 0.19 T[degC])
    (eq. 97 with its factor corrected from 418.4e-4 to 418.4e-6, see module notes)."""
    return 4.184e-4 * (333.0 - 0.19 * (t - 273.15))


@ti.func
def oil_surface_temperature(t_liner: ti.f64, t_gas: ti.f64, h_film: ti.f64,
                            conductivity_oil: ti.f64, alpha: ti.f64) -> ti.f64:
    """Oil-surface temperature [K] from the film heat balance (eq. 90-98, signs corrected):
    lambda/h (T_oil - T_liner) = alpha (T_gas - T_oil), written as
    T_liner + (T_gas - T_liner) alpha h / (lambda + alpha h); h_film [m] <= 0 gives T_liner."""
    h = ti.max(h_film, 0.0)
    return t_liner + (t_gas - t_liner) * alpha * h / (conductivity_oil + alpha * h)


# --- evaporation ----------------------------------------------------------------
@ti.func
def evaporation_state(p_gas: ti.f64, t_gas: ti.f64, t_liner: ti.f64, h_film: ti.f64,
                      exposed_length: ti.f64, v_piston: ti.f64, speed_rpm: ti.f64,
                      bore: ti.f64, swirl_ratio: ti.f64, molar_mass: ti.f64,
                      antoine_a: ti.f64, antoine_b: ti.f64, antoine_c: ti.f64,
                      effective_density: ti.f64, interface: ti.template(),
                      diffusion: ti.template()) -> EvapState:
    """Evaporation from the free liner surface and its intermediates (columns EV_*).

    Inputs: p_gas [Pa] and t_gas [K] of the charge; t_liner [K] under the film;
    h_film [m] on the free surface; exposed_length s_free [m]; v_piston [m/s];
    speed_rpm [rpm]; bore [m]; swirl_ratio [1]; oil volatility: molar_mass
    [kg/mol], Antoine A [1], B [K], C [K], effective_density [kg/m^3];
    interface: INTERFACE_SURFACE or INTERFACE_THESIS (see module notes, item 4);
    diffusion: DIFFUSION_STOKES_EINSTEIN or DIFFUSION_KINETIC (item 3).
    The mass flow is exactly 0 for h_film <= 0, exposed_length <= 0 or a zero
    vapour pressure."""
    length = ti.math.pi * bore                                   # eq. 128
    eta = air_viscosity(t_gas)                                   # eq. 126
    rho = ideal_gas_density(p_gas, t_gas, M_AIR)                 # eq. 127
    nu = kinematic_viscosity(eta, rho)                           # eq. 125
    lam_gas = air_conductivity(t_gas)
    pr = prandtl_number(eta, CP_AIR, lam_gas)                    # eq. 132
    v = charge_velocity(v_piston, speed_rpm, bore, swirl_ratio)  # eq. 85, 129
    re = reynolds_number(v, length, nu)                          # eq. 84
    alpha = heat_transfer_coefficient(re, pr, lam_gas, length)   # eq. 92-93
    lam_oil = oil_conductivity(t_liner)                          # eq. 97
    t_oil = oil_surface_temperature(t_liner, t_gas, h_film, lam_oil, alpha)  # eq. 98
    t_vapor = 0.5 * (t_oil + t_gas)                              # eq. 99
    d_ab = 0.0
    if ti.static(diffusion == DIFFUSION_KINETIC):
        d_ab = fuller_diffusivity(t_gas, p_gas, molar_mass, M_AIR,
                                  alkane_diffusion_volume(molar_mass), FULLER_V_AIR)
    else:
        d_ab = oil_vapour_diffusivity(t_oil, eta, molar_mass, effective_density, M_AIR)  # eq. 123
    sc = schmidt_number(nu, d_ab)                                # eq. 86
    sh = sherwood_number(re, sc)                                 # eq. 83
    k_c = sh * d_ab / length                                     # eq. 82
    t_interface = t_oil
    if ti.static(interface == INTERFACE_THESIS):
        t_interface = t_vapor
    p_vap = antoine_vapour_pressure(t_interface, antoine_a, antoine_b, antoine_c)  # eq. 131
    flux = 0.0
    if h_film > 0.0:
        flux = k_c * p_vap / (specific_gas_constant(molar_mass) * t_interface)  # eq. 76
    mdot = 0.0
    if exposed_length > 0.0:
        mdot = length * exposed_length * flux                    # eq. 77-78
    out = EvapState(0.0)
    out[EV_MDOT] = mdot
    out[EV_FLUX] = flux
    out[EV_T_OIL] = t_oil
    out[EV_T_VAPOR] = t_vapor
    out[EV_P_VAPOR] = p_vap
    out[EV_K_C] = k_c
    out[EV_D_AB] = d_ab
    out[EV_RE] = re
    out[EV_SC] = sc
    out[EV_SH] = sh
    out[EV_PR] = pr
    out[EV_ALPHA] = alpha
    out[EV_LAMBDA_OIL] = lam_oil
    out[EV_NU_GAS] = nu
    out[EV_V_CHARGE] = v
    return out


@ti.func
def evaporation_flux(p_gas: ti.f64, t_gas: ti.f64, t_liner: ti.f64, h_film: ti.f64,
                     v_piston: ti.f64, speed_rpm: ti.f64, bore: ti.f64, swirl_ratio: ti.f64,
                     molar_mass: ti.f64, antoine_a: ti.f64, antoine_b: ti.f64,
                     antoine_c: ti.f64, effective_density: ti.f64,
                     interface: ti.template(), diffusion: ti.template()) -> ti.f64:
    """Evaporated mass per unit free liner area [kg/(m^2 s)] at one liner point
    (eq. 76-77 without A_free); inputs as evaporation_state. For a liner
    temperature or film that varies along the exposed length, sum
    flux * pi D dx over the liner nodes (the flux is strongly nonlinear in T)."""
    s = evaporation_state(p_gas, t_gas, t_liner, h_film, 1.0, v_piston, speed_rpm, bore,
                          swirl_ratio, molar_mass, antoine_a, antoine_b, antoine_c,
                          effective_density, interface, diffusion)
    return s[EV_FLUX]


@ti.func
def evaporation_gas_side(p_gas: ti.f64, t_gas: ti.f64, v_piston: ti.f64, speed_rpm: ti.f64,
                         bore: ti.f64, swirl_ratio: ti.f64, molar_mass: ti.f64,
                         diffusion: ti.template()) -> ti.math.vec4:
    """The node-independent part of :func:`evaporation_state` for one crank step:
    Vector(alpha [W/(m^2 K)], k_c [m/s] (kinetic diffusion; 0 otherwise), eta_gas [Pa s],
    nu_gas [m^2/s]). Inputs as evaporation_state."""
    length = ti.math.pi * bore
    eta = air_viscosity(t_gas)
    rho = ideal_gas_density(p_gas, t_gas, M_AIR)
    nu = kinematic_viscosity(eta, rho)
    lam_gas = air_conductivity(t_gas)
    pr = prandtl_number(eta, CP_AIR, lam_gas)
    v = charge_velocity(v_piston, speed_rpm, bore, swirl_ratio)
    re = reynolds_number(v, length, nu)
    alpha = heat_transfer_coefficient(re, pr, lam_gas, length)
    k_c = 0.0
    if ti.static(diffusion == DIFFUSION_KINETIC):
        d_ab = fuller_diffusivity(t_gas, p_gas, molar_mass, M_AIR,
                                  alkane_diffusion_volume(molar_mass), FULLER_V_AIR)
        k_c = mass_transfer_coefficient(re, schmidt_number(nu, d_ab), d_ab, length)
    return ti.math.vec4(alpha, k_c, eta, nu)


@ti.func
def evaporation_node_flux(gas: ti.math.vec4, p_gas: ti.f64, t_gas: ti.f64, t_liner: ti.f64,
                          h_film: ti.f64, v_piston: ti.f64, speed_rpm: ti.f64, bore: ti.f64,
                          swirl_ratio: ti.f64, molar_mass: ti.f64, antoine_a: ti.f64,
                          antoine_b: ti.f64, antoine_c: ti.f64, effective_density: ti.f64,
                          interface: ti.template(), diffusion: ti.template()) -> ti.f64:
    """Evaporated mass per unit free liner area [kg/(m^2 s)] at one liner node from the
    step's :func:`evaporation_gas_side` ``gas``: the same value as
    :func:`evaporation_flux` with the gas-side work done once per step."""
    length = ti.math.pi * bore
    t_oil = oil_surface_temperature(t_liner, t_gas, h_film, oil_conductivity(t_liner), gas[0])
    k_c = gas[1]
    if ti.static(diffusion != DIFFUSION_KINETIC):
        d_ab = oil_vapour_diffusivity(t_oil, gas[2], molar_mass, effective_density, M_AIR)
        re = reynolds_number(charge_velocity(v_piston, speed_rpm, bore, swirl_ratio), length,
                             gas[3])
        k_c = mass_transfer_coefficient(re, schmidt_number(gas[3], d_ab), d_ab, length)
    t_interface = t_oil
    if ti.static(interface == INTERFACE_THESIS):
        t_interface = 0.5 * (t_oil + t_gas)
    flux = 0.0
    if h_film > 0.0:
        p_vap = antoine_vapour_pressure(t_interface, antoine_a, antoine_b, antoine_c)
        flux = k_c * p_vap / (specific_gas_constant(molar_mass) * t_interface)
    return flux


@ti.func
def kinetic_evaporation_scale(gas: ti.math.vec4, molar_mass: ti.f64, dt: ti.f64,
                              rho_oil: ti.f64) -> ti.f64:
    """k_c p_ref dt / (rho_oil R) [m K] of a crank step dt [s] (DIFFUSION_KINETIC: k_c =
    gas[1] is the same at every node): :func:`kinetic_evaporated_thickness` times it."""
    return gas[1] * 1.0e5 * dt / (rho_oil * specific_gas_constant(molar_mass))


@ti.func
def kinetic_evaporated_thickness(scale: ti.f64, alpha: ti.f64, t_gas: ti.f64,
                                 t_liner: ti.f64, h_film: ti.f64, antoine_a: ti.f64,
                                 antoine_b: ti.f64, antoine_c: ti.f64,
                                 interface: ti.template()) -> ti.f64:
    """Oil-film thickness [m] one liner node loses in a crank step, not capped at its film:
    :func:`evaporation_node_flux` (DIFFUSION_KINETIC) times dt / rho_oil, written with two
    divisions instead of six, p_sat / (R T) = p_ref 10^(A - B / (T + C)) / (R T) with
    1/T and B/(T + C) from the one reciprocal of T (T + C), and exp as straight-line
    arithmetic (:mod:`polynomial_exp`), so that the ring pack's node loop runs in SIMD
    lanes (equal to it within a few ulp, tested). scale: :func:`kinetic_evaporation_scale`;
    alpha: the gas-side heat transfer coefficient [W/(m^2 K)] (gas[0])."""
    h = ti.max(h_film, 0.0)
    ah = alpha * h
    t_i = t_liner + (t_gas - t_liner) * ah / (oil_conductivity(t_liner) + ah)
    if ti.static(interface == INTERFACE_THESIS):
        t_i = 0.5 * (t_i + t_gas)
    tc = t_i + antoine_c
    q = 1.0 / (t_i * tc)
    return scale * tc * q * pe.exp_poly(LN10 * (antoine_a - antoine_b * t_i * q))


@ti.kernel
def evaporation_split_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3),
                            scalars: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            interface: ti.template(), diffusion: ti.template()):
    """:func:`evaporation_node_flux` after :func:`evaporation_gas_side` for the inputs of
    :func:`evaporation_batch` (EI_* columns): flux [kg/(m^2 s)] into out[c, j]."""
    for c, j in ti.ndrange(steps.shape[0], steps.shape[1]):
        gas = evaporation_gas_side(steps[c, j, EI_P_GAS], steps[c, j, EI_T_GAS],
                                   steps[c, j, EI_V_PISTON], scalars[c, CS_SPEED_RPM],
                                   scalars[c, CS_BORE], scalars[c, CS_SWIRL_RATIO],
                                   scalars[c, CS_MOLAR_MASS], diffusion)
        out[c, j] = evaporation_node_flux(
            gas, steps[c, j, EI_P_GAS], steps[c, j, EI_T_GAS], steps[c, j, EI_T_LINER],
            steps[c, j, EI_H_FILM], steps[c, j, EI_V_PISTON], scalars[c, CS_SPEED_RPM],
            scalars[c, CS_BORE], scalars[c, CS_SWIRL_RATIO], scalars[c, CS_MOLAR_MASS],
            scalars[c, CS_ANTOINE_A], scalars[c, CS_ANTOINE_B], scalars[c, CS_ANTOINE_C],
            scalars[c, CS_EFFECTIVE_DENSITY], interface, diffusion)


@ti.kernel
def kinetic_thickness_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3),
                            scalars: ti.types.ndarray(dtype=ti.f64, ndim=2), dt: ti.f64,
                            rho_oil: ti.f64, out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            interface: ti.template()):
    """:func:`kinetic_evaporated_thickness` [m] over a step dt [s] for the inputs of
    :func:`evaporation_batch` (EI_* columns, DIFFUSION_KINETIC) into out[c, j]."""
    for c, j in ti.ndrange(steps.shape[0], steps.shape[1]):
        gas = evaporation_gas_side(steps[c, j, EI_P_GAS], steps[c, j, EI_T_GAS],
                                   steps[c, j, EI_V_PISTON], scalars[c, CS_SPEED_RPM],
                                   scalars[c, CS_BORE], scalars[c, CS_SWIRL_RATIO],
                                   scalars[c, CS_MOLAR_MASS], DIFFUSION_KINETIC)
        scale = kinetic_evaporation_scale(gas, scalars[c, CS_MOLAR_MASS], dt, rho_oil)
        out[c, j] = 0.0
        if steps[c, j, EI_H_FILM] > 0.0:
            out[c, j] = kinetic_evaporated_thickness(
                scale, gas[0], steps[c, j, EI_T_GAS], steps[c, j, EI_T_LINER],
                steps[c, j, EI_H_FILM], scalars[c, CS_ANTOINE_A], scalars[c, CS_ANTOINE_B],
                scalars[c, CS_ANTOINE_C], interface)


# --- blow-back entrainment ----------------------------------------------------------
@ti.func
def blowback_volume_ratio(eta_gas: ti.f64, eta_oil: ti.f64, h_oil: ti.f64,
                          h_gas: ti.f64) -> ti.f64:
    """3 eta_gas h_oil^2 / (eta_oil h_gas^2) [1] (eq. 105): the ratio of oil to gas
    volume flux of shear-driven oil film under Poiseuille gas flow; h_oil <= 0 gives 0."""
    h = ti.max(h_oil, 0.0)
    return 3.0 * eta_gas * h * h / (eta_oil * h_gas * h_gas)


@ti.func
def blowback_oil_mass_flow(mdot_blowback: ti.f64, eta_gas: ti.f64, eta_oil: ti.f64,
                           h_oil: ti.f64, h_gas: ti.f64, rho_gas: ti.f64,
                           rho_oil: ti.f64) -> ti.f64:
    """Oil mass flow entrained into the chamber by reverse gas flow [kg/s] (eq. 105
    with the density ratio, module notes item 5):
    max(mdot_blowback, 0) (rho_oil / rho_gas) 3 eta_gas h_oil^2 / (eta_oil h_gas^2).

    mdot_blowback [kg/s] signed, > 0 from the top land into the chamber (gasflow's
    mdot_blowback trace); eta_gas, eta_oil [Pa s] of the land gas and the oil;
    h_oil [m] mean film height on the land between rings 1 and 2 (thesis 6.6.2:
    ~1 um), h_gas [m] the gas layer above it (land clearance minus films);
    rho_gas, rho_oil [kg/m^3]. Exactly 0 without reverse gas flow."""
    m_back = ti.max(mdot_blowback, 0.0)
    return m_back * (rho_oil / rho_gas) * blowback_volume_ratio(eta_gas, eta_oil, h_oil, h_gas)


# --- throw-off ----------------------------------------------------------------------
@ti.func
def throw_off_mass_flow(v_acc: ti.f64, h_pool: ti.f64, accel: ti.f64, v_piston: ti.f64,
                        eta_oil: ti.f64, rho_oil: ti.f64, bore: ti.f64, dt: ti.f64,
                        n_layers: ti.i32) -> ti.f64:
    """Oil thrown off the top ring's leading edge into the chamber [kg/s] (eq. 100-103).

    The accumulated volume v_acc [m^3] (eq. 104, pi D times the integral of the
    leading-edge accumulation over the upstroke) of radial height h_pool [m] is
    split into n_layers layers of dh = h_pool / n; no slip at liner (0) and
    ring (|v_piston|) with a linear profile in between, so layer i (centre
    xi_i = (i + 1/2)/n from the liner) moves at U_i = xi_i |v| and decelerates
    at a_i = xi_i a. Per unit footprint (the axial integral of eq. 100-101
    is over the same pool width for both and cancels):
        inertia  rho a_i dh             (eq. 100)
        viscous  eta (U_{i+1} - U_i)/dh = eta |v| / h_pool   (eq. 101)
    A layer whose inertia exceeds the viscous force leaves at u_i = U_i with
    pi D rho dh u_i (eq. 102). Inertia acts towards the chamber only while an
    upstroke decelerates (v_piston < 0 and accel > 0 in the kinematics
    convention, thesis 6.6.3); otherwise the result is 0. The sum is capped
    so that mdot dt / rho <= v_acc (eq. 103); dt [s] is the step the caller
    removes mdot dt / rho from its accumulated volume over.
    Inputs: accel [m/s^2], v_piston [m/s], eta_oil [Pa s], rho_oil [kg/m^3],
    bore [m]."""
    total = 0.0
    if v_acc > 0.0 and h_pool > 0.0 and accel > 0.0 and v_piston < 0.0:
        u = -v_piston
        dh = h_pool / n_layers
        f_visc = eta_oil * u / h_pool
        for i in range(n_layers):
            xi = (i + 0.5) / n_layers
            if rho_oil * accel * xi * dh > f_visc:
                total = total + ti.math.pi * bore * rho_oil * dh * u * xi
        total = ti.min(total, rho_oil * v_acc / dt)
    return total



@ti.func
def throw_off_volume_step(v_acc: ti.f64, h_pool: ti.f64, accel: ti.f64, v_start: ti.f64,
                          v_end: ti.f64, eta_oil: ti.f64, rho_oil: ti.f64, bore: ti.f64,
                          dt: ti.f64, n_layers: ti.i32) -> ti.f64:
    """Oil volume [m^3] thrown off over one crank step: eq. 102 integrated in time.

    Layer i (centre xi_i from the liner, as in :func:`throw_off_mass_flow`) leaves
    while its inertia exceeds the viscous force, rho a xi_i dh > eta u / h_pool,
    i.e. while the sliding speed u = |v| is below u_i = rho a xi_i dh h_pool / eta.
    Near TDC u falls to zero within the last step (1 deg at 5000 rpm is 0.5 m/s), so
    taking eq. 102 at the step-start speed for the whole step overstates the loss
    several-fold and ties it to the crank step. Here u falls linearly from
    u0 = |v_start| to u1 = |v_end| over dt (the piston decelerating; u1 = 0 where
    the upstroke ends within the step), and each layer loses
        pi D dh xi_i * integral of u dt over the part of the step with u < u_i
    = pi D dh xi_i (min(u0, u_i)^2 - min(u1, u_i)^2) dt / (2 (u0 - u1)) for u0 > u1,
    and pi D dh xi_i u0 dt at constant u0 < u_i. The sum is capped by the
    accumulated volume v_acc (eq. 103). Zero unless an upstroke decelerates
    (v_start < 0, accel > 0). Inputs as :func:`throw_off_mass_flow`, v_end [m/s]
    the piston velocity at the step end."""
    total = 0.0
    if v_acc > 0.0 and h_pool > 0.0 and accel > 0.0 and v_start < 0.0:
        u0 = -v_start
        u1 = ti.max(-v_end, 0.0)
        dh = h_pool / n_layers
        for i in range(n_layers):
            xi = (i + 0.5) / n_layers
            u_crit = rho_oil * accel * xi * dh * h_pool / eta_oil
            distance = 0.0      # integral of u dt while the layer leaves [m]
            if u0 > u1:
                ua = ti.min(u0, u_crit)
                ub = ti.min(u1, u_crit)
                distance = (ua * ua - ub * ub) * dt / (2.0 * (u0 - u1))
            elif u0 < u_crit:
                distance = u0 * dt
            total = total + ti.math.pi * bore * dh * xi * distance
        total = ti.min(total, v_acc)
    return total

# --- batch entry points (leading axis = case) -------------------------------------
@ti.kernel
def properties_batch(t: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     p: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     scalars: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     out: ti.types.ndarray(dtype=ti.f64, ndim=3)):
    """Property functions at T = t[c, j] [K], p = p[c, j] [Pa] with the case's oil
    (scalars[c, CS_*]); out[c, j, PR_*]. PR_V_CHARGE reads p[c, j] as the piston
    velocity [m/s]. For tests and diagnostics."""
    for c in range(t.shape[0]):
        for j in range(t.shape[1]):
            tt = t[c, j]
            pp = p[c, j]
            m = scalars[c, CS_MOLAR_MASS]
            eta = air_viscosity(tt)
            lam = air_conductivity(tt)
            rho = ideal_gas_density(pp, tt, M_AIR)
            out[c, j, PR_P_VAPOR] = antoine_vapour_pressure(
                tt, scalars[c, CS_ANTOINE_A], scalars[c, CS_ANTOINE_B], scalars[c, CS_ANTOINE_C])
            out[c, j, PR_R_VAPOR] = specific_gas_constant(m)
            out[c, j, PR_ETA_AIR] = eta
            out[c, j, PR_LAMBDA_AIR] = lam
            out[c, j, PR_RHO_AIR] = rho
            out[c, j, PR_NU_AIR] = kinematic_viscosity(eta, rho)
            out[c, j, PR_PR_AIR] = prandtl_number(eta, CP_AIR, lam)
            out[c, j, PR_LAMBDA_OIL] = oil_conductivity(tt)
            out[c, j, PR_D_AB] = oil_vapour_diffusivity(
                tt, eta, m, scalars[c, CS_EFFECTIVE_DENSITY], M_AIR)
            out[c, j, PR_V_CHARGE] = charge_velocity(pp, scalars[c, CS_SPEED_RPM],
                                                     scalars[c, CS_BORE],
                                                     scalars[c, CS_SWIRL_RATIO])


@ti.kernel
def diffusivity_batch(t_oil: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      eta_gas: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      molar_mass_oil: ti.types.ndarray(dtype=ti.f64, ndim=1),
                      effective_density: ti.types.ndarray(dtype=ti.f64, ndim=1),
                      molar_mass_gas: ti.types.ndarray(dtype=ti.f64, ndim=1),
                      out: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """out[c, j] = D_AB [m^2/s] (eq. 123-124) at t_oil[c, j] [K], eta_gas[c, j] [Pa s]."""
    for c in range(t_oil.shape[0]):
        for j in range(t_oil.shape[1]):
            out[c, j] = oil_vapour_diffusivity(t_oil[c, j], eta_gas[c, j], molar_mass_oil[c],
                                               effective_density[c], molar_mass_gas[c])


@ti.kernel
def evaporation_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3),
                      scalars: ti.types.ndarray(dtype=ti.f64, ndim=2),
                      out: ti.types.ndarray(dtype=ti.f64, ndim=3),
                      interface: ti.template(), diffusion: ti.template()):
    """Evaporation for every case c and step j: inputs steps[c, j, EI_*], case data
    scalars[c, CS_*]; writes out[c, j, EV_*] (EV_MDOT in kg/s)."""
    for c in range(steps.shape[0]):
        for j in range(steps.shape[1]):
            s = evaporation_state(steps[c, j, EI_P_GAS], steps[c, j, EI_T_GAS],
                                  steps[c, j, EI_T_LINER], steps[c, j, EI_H_FILM],
                                  steps[c, j, EI_LENGTH], steps[c, j, EI_V_PISTON],
                                  scalars[c, CS_SPEED_RPM], scalars[c, CS_BORE],
                                  scalars[c, CS_SWIRL_RATIO], scalars[c, CS_MOLAR_MASS],
                                  scalars[c, CS_ANTOINE_A], scalars[c, CS_ANTOINE_B],
                                  scalars[c, CS_ANTOINE_C], scalars[c, CS_EFFECTIVE_DENSITY],
                                  interface, diffusion)
            for k in ti.static(range(N_EVAP_OUT)):
                out[c, j, k] = s[k]


@ti.kernel
def blowback_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3),
                   out: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """out[c, j] = entrained oil mass flow [kg/s] (eq. 105) from steps[c, j, BI_*]."""
    for c in range(steps.shape[0]):
        for j in range(steps.shape[1]):
            out[c, j] = blowback_oil_mass_flow(
                steps[c, j, BI_MDOT], steps[c, j, BI_ETA_GAS], steps[c, j, BI_ETA_OIL],
                steps[c, j, BI_H_OIL], steps[c, j, BI_H_GAS], steps[c, j, BI_RHO_GAS],
                steps[c, j, BI_RHO_OIL])


@ti.kernel
def throw_off_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3), n_layers: ti.i32,
                    out: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """out[c, j] = throw-off mass flow [kg/s] (eq. 100-103) from steps[c, j, TI_*]."""
    for c in range(steps.shape[0]):
        for j in range(steps.shape[1]):
            out[c, j] = throw_off_mass_flow(
                steps[c, j, TI_V_ACC], steps[c, j, TI_H_POOL], steps[c, j, TI_ACCEL],
                steps[c, j, TI_V_PISTON], steps[c, j, TI_ETA_OIL], steps[c, j, TI_RHO_OIL],
                steps[c, j, TI_BORE], steps[c, j, TI_DT], n_layers)



@ti.kernel
def throw_off_step_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3), n_layers: ti.i32,
                         out: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    """out[c, j] = oil volume thrown off over a step [m^3] (:func:`throw_off_volume_step`)
    from steps[c, j, TI_*] with the step-end piston velocity in TI_V_END."""
    for c in range(steps.shape[0]):
        for j in range(steps.shape[1]):
            out[c, j] = throw_off_volume_step(
                steps[c, j, TI_V_ACC], steps[c, j, TI_H_POOL], steps[c, j, TI_ACCEL],
                steps[c, j, TI_V_PISTON], steps[c, j, TI_V_END], steps[c, j, TI_ETA_OIL],
                steps[c, j, TI_RHO_OIL], steps[c, j, TI_BORE], steps[c, j, TI_DT], n_layers)

@ti.kernel
def evaporation_liner_batch(steps: ti.types.ndarray(dtype=ti.f64, ndim=3),
                            t_liner: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            liner_grid: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            z_free_top: ti.types.ndarray(dtype=ti.f64, ndim=1),
                            scalars: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                            interface: ti.template(), diffusion: ti.template()):
    """Evaporated mass flow [kg/s] from the free liner surface of every case c at step j.

    The free surface runs from z_free_top[c] (the top ring's top edge at TDC) to
    steps[c, j, EL_Z_FREE]; the flux (evaporation_flux, strongly nonlinear in
    the temperature) is summed over the liner nodes z_k = liner_grid[c, 0] +
    k liner_grid[c, 1] at their own temperature t_liner[c, k] [K], each node
    weighted by pi D times the length of its cell [z_k - dz/2, z_k + dz/2]
    that lies on the free surface (eq. 77-78 node by node). Exactly 0 with no
    film, no free surface or zero vapour pressure."""
    for c, j in ti.ndrange(steps.shape[0], steps.shape[1]):
        z0 = liner_grid[c, 0]
        dz = liner_grid[c, 1]
        z_a = z_free_top[c]
        z_b = steps[c, j, EL_Z_FREE]
        h = steps[c, j, EL_H_FILM]
        total = 0.0
        if z_b > z_a and h > 0.0:
            for k in range(t_liner.shape[1]):
                lo = z0 + (k - 0.5) * dz
                w = ti.min(lo + dz, z_b) - ti.max(lo, z_a)
                if w > 0.0:
                    total = total + w * evaporation_flux(
                        steps[c, j, EL_P_GAS], steps[c, j, EL_T_GAS], t_liner[c, k], h,
                        steps[c, j, EL_V_PISTON], scalars[c, CS_SPEED_RPM], scalars[c, CS_BORE],
                        scalars[c, CS_SWIRL_RATIO], scalars[c, CS_MOLAR_MASS],
                        scalars[c, CS_ANTOINE_A], scalars[c, CS_ANTOINE_B],
                        scalars[c, CS_ANTOINE_C], scalars[c, CS_EFFECTIVE_DENSITY],
                        interface, diffusion)
        out[c, j] = ti.math.pi * scalars[c, CS_BORE] * total
