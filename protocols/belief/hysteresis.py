"""The counter rule that turns a per-step verdict into a one-hot-or-zero internal belief.

Each step names a candidate class w and says whether the step *qualifies* w (count_w += 1, every
other count reset to 0), *fails* it (count_w -= 1, floored at 0) or neither (counts kept). Class k is
believed while count_k >= hyst. A qualifying step resets every other count, so at most one count is
non-zero and the belief is one-hot or zero; a class turns on only after ``hyst`` qualifying steps.
"""

from __future__ import annotations


class HysteresisCounter:
    """Per-class counters with on-threshold ``hyst`` (an integer >= 1)."""

    def __init__(self, n_classes: int, hyst: int = 5):
        if int(hyst) != hyst or hyst < 1:
            raise ValueError("hyst must be an integer >= 1 (0 would believe every class at once)")
        self.n_classes = int(n_classes)
        self.hyst = int(hyst)
        self.counts = [0] * self.n_classes

    def step(self, w: int, qualifies: bool, fails: bool) -> tuple[bool, ...]:
        """Apply one step's verdict on candidate ``w`` and return the belief."""
        if qualifies:
            for k in range(self.n_classes):
                self.counts[k] = self.counts[k] + 1 if k == w else 0
        elif fails:
            self.counts[w] = max(0, self.counts[w] - 1)
        return self.belief()

    def belief(self) -> tuple[bool, ...]:
        return tuple(c >= self.hyst for c in self.counts)
