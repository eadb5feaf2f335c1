"""`pardem check` (pardem.cli.check): its memory estimate against a run's own arrays; on K
ranks, the rank count refused as a run refuses it."""
import pytest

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


@pytest.mark.mpi(min_size=2)
def test_check_on_k_ranks_refuses_a_domain_too_narrow_for_them_as_a_run_would(tmp_path):
    import argparse

    from pardem.cli.check import check_command
    from pardem.cli.console import Console
    from pardem.errors import InputError

    scene = tmp_path / "narrow.toml"  # every rank its own tmp_path
    # a box 8 mm wide along x: two slabs of 4 mm, narrower than a grain's halo
    scene.write_text(BED.format(n=4.0).replace("[0.02, 0.02, 0.05]", "[0.008, 0.02, 0.05]")
                     .replace("[0.02, 0.02, 0.04]", "[0.008, 0.02, 0.04]").replace("40", "4"))
    args = argparse.Namespace(scene=str(scene), out=None, compile=False)
    with pytest.raises(InputError, match=r"simulation.decomposition_axis: .*takes at most 1 ranks"):
        check_command(args, Console(verbosity=0, is_root=False))
