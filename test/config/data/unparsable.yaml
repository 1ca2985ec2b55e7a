# A vehicle file with a stray closing bracket on line 5: not valid YAML.
vehicle:
  mass: 11.5
  inertia: [0.16, 0.16, 0.16]
  added_mass: [5.5, 12.7, 14.6, 0.12, 0.12, 0.12]]
  linear_damping: [4.03, 6.22, 5.18, 0.07, 0.07, 0.07]
