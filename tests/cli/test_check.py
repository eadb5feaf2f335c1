"""`pardem check`'s memory estimate (pardem.cli.check) against a run's own arrays."""
from pardem.bodies import STATE_ARRAYS
from pardem.cli.check import BYTES_PER_BODY, BYTES_PER_CONTACT
from pardem.scene import parse_scene
from pardem.simulation import Simulation

from test_stepping import BED


def test_the_memory_estimate_counts_a_run_s_arrays_per_body_and_per_candidate_pair():
    sim = Simulation(parse_scene(BED.format(n=4.0)))
    sim.step(3000)  # the grains on the floor: candidate pairs with history rows
    b = sim.bodies
    body_bytes = (sum(getattr(b, name).nbytes for name in STATE_ARRAYS)
                  + b.angular_velocity.nbytes + sim._body_rot.nbytes)
    assert body_bytes == len(b) * BYTES_PER_BODY
    history = sim.pair_history
    assert len(sim.pairs) == len(history) > 0
    pair_bytes = (sim.pairs.nbytes + history.keys.nbytes + history.floats.nbytes
                  + history.ints.nbytes)
    assert pair_bytes == len(sim.pairs) * BYTES_PER_CONTACT
