"""What :mod:`.fastcore` still asks of the former lane loop closure: whether a robot takes
the batch-last frames of ``solve_batch(lanes=True)``. The compiled kernel
(:mod:`pkm_ked.kinematics.kernel`) handles every robot that compiles."""

__all__ = ["supported"]

#: switch for tests and comparisons: False sends every robot down the generic stacked core
ENABLED = True


def supported(spec) -> bool:
    return ENABLED
