"""Is the microphone's audio worth listening to? Muted (digital zeros), clipping, lost, restored.

The listener asks this about every block. While the input is garbage it hears silence instead, so
nothing is decoded from it, and the reader is told once, by ear, what is wrong and when it is
right again. The notices use no command word (the microphone hears the app's own voice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAMPLE_RATE = 16000
FULL_SCALE = 32700  # an int16 sample at least this loud is taken as clipped


@dataclass(frozen=True)
class Notice:
    state: str  # "muted", "clipping", "lost", "rate" or "ok"
    spoken: str


MUTED = Notice("muted", "Microphone silent.")
CLIPPING = Notice("clipping", "Microphone overloaded.")
LOST = Notice("lost", "Microphone lost.")
RATE_CHANGED = Notice("rate", "Microphone rate changed.")
RESTORED = Notice("ok", "Microphone restored.")


class InputHealth:
    """Follows the state of the input from its blocks; :meth:`push` says when it changes.

    Args:
        muted_after_s: this much of exact zeros (a muted or dead channel) is "muted";
        clipped_fraction: a block with at least this share of full-scale samples is clipped;
        clipping_after_s: this much of consecutive clipped blocks is "clipping" (longer than
            the clipped stretch of a loud real word: 0.22 s at most in the shared recordings);
        good_after_s: this much of good audio after either is "ok" again.
    """

    def __init__(
        self,
        muted_after_s: float = 1.0,
        clipped_fraction: float = 0.05,
        clipping_after_s: float = 0.4,
        good_after_s: float = 0.3,
    ) -> None:
        self.muted_after = int(muted_after_s * SAMPLE_RATE)
        self.clipped_fraction = clipped_fraction
        self.clipping_after = int(clipping_after_s * SAMPLE_RATE)
        self.good_after = int(good_after_s * SAMPLE_RATE)
        self.state = "ok"
        self._zeros = 0  # samples of consecutive zero blocks
        self._clipped = 0  # samples of consecutive clipped blocks
        self._good = 0  # samples of consecutive good blocks
        self.notices: list[Notice] = []  # every change, in order

    @property
    def usable(self) -> bool:
        return self.state == "ok"

    def push(self, block: np.ndarray) -> Notice | None:
        """One block of 16 kHz int16 samples; returns a notice when the state changes."""
        n = len(block)
        if n == 0:
            return None
        magnitude = np.abs(block.astype(np.int32))
        zero = not magnitude.any()
        clipped = float(np.count_nonzero(magnitude >= FULL_SCALE)) >= self.clipped_fraction * n
        self._zeros = self._zeros + n if zero else 0
        self._clipped = self._clipped + n if clipped else 0
        self._good = 0 if (zero or clipped) else self._good + n
        if self.state == "ok":
            if self._zeros >= self.muted_after:
                return self._change(MUTED)
            if self._clipped >= self.clipping_after:
                return self._change(CLIPPING)
            return None
        if self._good >= self.good_after:
            return self._change(RESTORED)
        if self.state == "muted" and self._clipped >= self.clipping_after:
            return self._change(CLIPPING)
        return None

    def garbage(self, _block: np.ndarray) -> bool:
        """Whether this block must not be listened to: the input is muted, clipping or lost.

        A few clipped blocks inside a word are not garbage: the shared one-speaker recordings
        clip in up to 11 blocks of 20 ms each and decode right; only a lasting overload is.
        """
        return not self.usable

    def lost(self) -> Notice | None:
        """The device failed (unplugged): "lost", once."""
        if self.state == "lost":
            return None
        self._good = 0
        return self._change(LOST)

    def rate_changed(self) -> Notice | None:
        """The device's sample rate changed under the stream (it is reopened): said once."""
        if self.state == "rate":
            return None
        self._good = 0
        return self._change(RATE_CHANGED)

    def _change(self, notice: Notice) -> Notice:
        self.state = notice.state
        self.notices.append(notice)
        return notice
