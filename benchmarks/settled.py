"""The settled bed the one- and K-rank benchmarks start from (bench_settled.py,
bench_specialise.py, bench_scaling.py): the scene run for SETTLE steps from its
insertion, kept as /tmp/<scene>.settled<SETTLE>.restart.h5 so every script and source
tree times the same dense state (restarts are bit-identical on any rank count)."""
import pathlib

from pardem.io.checkpoint import Checkpoint, read_checkpoint, write_checkpoint
from pardem.scene import Scene
from pardem.simulation import Simulation


def settled_checkpoint(scene: Scene, scene_path: str, settle: int, comm=None) -> Checkpoint:
    """The checkpoint after `settle` steps, settled (on comm's ranks) the first time."""
    path = pathlib.Path("/tmp") / (pathlib.Path(scene_path).stem + f".settled{settle}.restart.h5")
    if not path.exists():
        sim = Simulation(scene, comm=comm)
        sim.step(settle)
        write_checkpoint(path, sim)
    return read_checkpoint(path)
