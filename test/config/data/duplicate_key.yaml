# The same key twice: YAML parsers keep one silently, the config loader must not.
vehicle:
  mass: 11.5
  inertia: [0.16, 0.16, 0.16]
  mass: 15.0
