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
