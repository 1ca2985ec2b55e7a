# Damping copied from Table 5.1 as printed, with the UUV Simulator's negative sign. Everything
# before it is valid; the loader must stop at linear_damping[0] and say why.
vehicle:
  mass: 11.5
  inertia: [0.16, 0.16, 0.16]
  added_mass: [5.5, 12.7, 14.6, 0.12, 0.12, 0.12]
  linear_damping: [-4.03, -6.22, -5.18, -0.07, -0.07, -0.07]
