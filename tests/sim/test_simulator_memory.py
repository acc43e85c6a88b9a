"""Building and closing simulators does not leak the world mesh (pybullet keeps
references to the lists it is given; the simulator releases them)."""

import gc
import tracemalloc

from navtuner_cli.config import load_spec
from navtuner_cli.sim.simulator import Simulator
from navtuner_cli.worlds.build import world_from_spec


def test_building_simulators_does_not_leak_the_mesh_lists():
    specs = [load_spec(["world=maze", "obstacles.fraction=1.0", f"seed={s}"]) for s in range(8)]
    worlds = [world_from_spec(sp) for sp in specs]
    Simulator(worlds[0], specs[0].robot, specs[0].sensor).close()  # first-use allocations
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.take_snapshot()
        for sp, w in zip(specs[1:], worlds[1:], strict=True):
            Simulator(w, sp.robot, sp.sensor).close()
        gc.collect()
        after = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
    grown = sum(st.size_diff for st in after.compare_to(before, "filename"))
    # Leaking the mesh lists cost about 0.9 MB per maze world (7 here: about 6 MB).
    assert grown < 0.5e6, f"{grown / 1e6:.2f} MB kept by 7 simulator builds"
