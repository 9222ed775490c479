"""Taichi kernels of ringsim-ti, one physics mechanism per module.

Installed as ``ringsim_ti.kernels``. Kernels are pure numerics on arrays whose
leading axis is the case; no file I/O, no printing, no case-file knowledge.

| module        | responsible for                                                     |
|---------------|---------------------------------------------------------------------|
| kinematics    | piston position, velocity, acceleration over crank angle (eq. 1)    |
| gasflow       | labyrinth gas flow: ring-gap orifices, groove flanks, RK4 (eq. 4-19)|
| flow_factors  | Patir-Cheng pressure/shear flow factors, shear stress factors, mean gap |
| flow_tables   | per-face tables of those factors in H = h/sigma and their interpolation |
| contact       | Greenwood-Tripp asperity contact with exact F_2, F_5/2 (eq. 45-50)  |
| reynolds      | mass-conserving ring-face film: average Reynolds + JFO cavitation   |
| equilibrium   | radial equilibrium of a ring face: damped Newton with bisection     |
| oil_transport | the liner's oil film per case: pick-up, deposit, reset, sinks       |
| consumption   | oil consumption: evaporation, blow-back entrainment, throw-off      |
| ring_pack     | one crank step of the coupled pack, its oil balance, the cycle      |
"""
