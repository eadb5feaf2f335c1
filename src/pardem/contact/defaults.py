"""Documented defaults of the midway-point solve, chosen from the work-precision table
in benchmarks/README.md ("Narrow phase"); a scene's [contact] table overrides the first
two. Plain constants (no Numba) so the scene parser can read them cheaply."""

NEWTON_TOLERANCE = 1e-10  # worst overlap error 1.6e-8 of the size; 1e-8 gives 7.8e-7 for ~10 % less time
NEWTON_MAX_ITERATIONS = 20  # no converging solve needed more than 17
MORPH_STEPS = 2  # cold starts: 0 steps fail on 1.1 % of pairs, 2 on none
DISTANCE_MIN_BLOCKINESS = 2.0  # iterate on G = (F + 1)^(1/n) - 1 for every pair
