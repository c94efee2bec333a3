"""The tally the validation scripts share: each check prints ok/FAIL with
what it compared, and the script's exit status says whether any failed."""

from __future__ import annotations


class Checks:
    def __init__(self) -> None:
        self.passed = 0
        self.failed = 0

    def __call__(self, ok: bool, what: str) -> None:
        print(("ok   " if ok else "FAIL ") + what)
        self.passed += bool(ok)
        self.failed += not ok

    def summary(self) -> int:
        """Prints the counts; the exit status (1 if any check failed)."""
        print(f"{self.passed} passed, {self.failed} failed")
        return 1 if self.failed else 0


def steady_groups(case: dict) -> dict:
    """The 24 outputs of the 120 Hz case in four groups, each with the
    complex amplitudes `isolator case --json` gives for them."""
    import numpy as np

    raw = {
        "source": (["source.vx", "source.vy", "source.vz", "source.wx", "source.wy", "source.wz"], case["source_velocity"]),
        "limb": ([f"limb[{i}].f" for i in range(1, 7)], case["axial_force"]),
        "joint.v": ([f"joint[{i}].v" for i in range(1, 7)], case["joint_velocity"]),
        "joint.F": ([f"joint[{i}].F" for i in range(1, 7)], case["joint_force"]),
    }
    return {g: (cols, np.array([complex(re, im) for re, im in amps])) for g, (cols, amps) in raw.items()}


def steady_error(res, groups: dict, f0: float) -> float:
    """max over the outputs of |y(t) − Re(X e^{jωt})| / (the group's largest |X|)."""
    import math

    import numpy as np

    rot = np.exp(1j * 2 * math.pi * f0 * res["time"])
    worst = 0.0
    for cols, x in groups.values():
        scale = np.max(np.abs(x))
        for name, a in zip(cols, x):
            worst = max(worst, float(np.max(np.abs(res[name] - np.real(a * rot))) / scale))
    return worst
