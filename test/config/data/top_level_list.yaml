# The vehicle parameters given as a list instead of a map.
- mass: 11.5
- inertia: [0.16, 0.16, 0.16]
