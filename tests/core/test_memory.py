"""colorlab keeps the memory a frame frees for the next one: no page faults per frame."""

import subprocess
import sys
import textwrap

import pytest

CHURN = textwrap.dedent("""
    import resource, sys
    import numpy as np

    def faults(n=20):
        # a frame's worth of large temporaries, allocated, touched and freed, n times
        r0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(n):
            arrs = [np.ones(size, np.uint8) for size in (3 << 20, 2 << 20, 2 << 20, 1 << 20, 5 << 19)]
            del arrs
        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - r0

    faults(2)
    before = faults()
    from colorlab import Follower
    Follower()                       # what a node, a lesson or the simulator does first
    faults(2)
    print(before, faults())
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc only")
def test_after_a_follower_is_made_freed_frames_are_reused_not_faulted_in_again():
    out = subprocess.run([sys.executable, "-c", CHURN], capture_output=True, text=True, timeout=120,
                         check=True).stdout.split()
    before, after = int(out[0]), int(out[1])
    assert before > 10_000              # glibc hands the memory back, and takes it again: 20 x 9 MB
    assert after < before / 50          # measured: 37760 -> 0


def test_keep_freed_memory_is_idempotent_and_says_whether_it_could():
    from colorlab._memory import keep_freed_memory

    first = keep_freed_memory()
    assert keep_freed_memory() is first
    assert first is sys.platform.startswith("linux")
