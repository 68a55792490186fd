"""The finger drives the reading: frames → the follower → the presenter → the outputs.

A :class:`FollowReadingBackend` is the presenter backend (session log, limits, comfort
questions, the glove's intensity and emergency stop, calibration) with the fingertip follower in
front of it: a frame thread reads the source, the follower turns each frame into words and cues,
each word goes to the presenter at once with its cells from the page's braille in context
(looked up by ``word_id``), each cue to the presenter's earcons and the glove. The tracking
state the screens show comes from the follower's events and the camera's quality gate.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable
from typing import Any

from app.braille import BrailleTranslator
from app.demo import DemoWord
from app.presenter import events as pe
from app.reading.backend import EventKind, Tracking
from app.reading.page import FollowPage, PageUnreadable
from app.reading.presenter_backend import PresenterReadingBackend
from drivers.errors import DriverError
from vision.follow import Follower, FollowEvent, FollowKind, FollowSettings, WordReader

log = logging.getLogger(__name__)

FRAME_TIMEOUT_S = 2.0
#: Not located for this long from the start: the camera is not over the page (or cannot see).
NOT_FOUND_AFTER_S = 1.0

#: The quality gate's verdict behind a loss of tracking, in the reader's words.
VERDICT_TRACKING = {
    "dark": Tracking.CAMERA_DARK,
    "overexposed": Tracking.CAMERA_BRIGHT,
    "blank": Tracking.NO_PAGE,
    "blurred": Tracking.CAMERA_BLURRED,
    "unexpected": Tracking.NO_CAMERA,
}
#: Follower cues and the state they put reading in; ``True``: the change is spoken.
CUE_TRACKING: dict[FollowKind, tuple[Tracking, bool]] = {
    FollowKind.DRIFT_ABOVE: (Tracking.DRIFT_ABOVE, True),
    FollowKind.DRIFT_BELOW: (Tracking.DRIFT_BELOW, True),
    FollowKind.RECOVERED: (Tracking.FOUND, True),
    # Heard as the line-end earcon, and felt as the blank glove: not said in words too.
    FollowKind.LINE_END: (Tracking.LINE_END, False),
    FollowKind.ON_LINE: (Tracking.FOLLOWING, False),
    FollowKind.NEXT_LINE: (Tracking.FOLLOWING, False),
    FollowKind.LINE_JUMP: (Tracking.FOLLOWING, False),
}

#: A finger wobbles about its line all the time: drifting is said at most once in this long
#: (the screen still shows every change), so the reader hears words, not a running commentary.
DRIFT_SPOKEN_EVERY_S = 10.0
_DRIFTS = (Tracking.DRIFT_ABOVE, Tracking.DRIFT_BELOW)

PageOpener = Callable[[], FollowPage]


class FollowReadingBackend(PresenterReadingBackend):
    """The presenter backend fed by the fingertip follower instead of page pacing.

    Args:
        open_page: opens the frame source and reads its page (blocks; called in :meth:`load`).
        word_reader: re-reads unsure words from the close view (None: never).
        Everything else as :class:`PresenterReadingBackend`.
    """

    def __init__(
        self,
        open_page: PageOpener,
        *args: Any,
        word_reader: WordReader | None = None,
        follow_settings: FollowSettings | None = None,
        **kwargs: Any,
    ) -> None:
        self._open_page = open_page
        self._page_src: FollowPage | None = None
        self._word_reader = word_reader
        self._follow_settings = follow_settings or FollowSettings()
        self._stream_ids: list[int] = []  # presenter stream index -> page word index
        self._index_of: dict[int, int] = {}  # word_id -> page word index
        self._following = threading.Event()  # frames are read and presented
        self._source_over = False  # the video or the simulated reading ended: restart on start
        self._frames: threading.Thread | None = None
        #: (word as presented, monotonic time its frame arrived): what the benchmarks time
        self.word_frames: collections.deque[tuple[str, float]] = collections.deque(maxlen=4096)
        super().__init__(lambda: [], *args, **kwargs)
        self._drift_said_at = -DRIFT_SPOKEN_EVERY_S

    # -- loading the page -------------------------------------------------------------------

    def load(self) -> None:
        try:
            page = self._open_page()
        except PageUnreadable as exc:
            self._unreadable(str(exc))
            return
        except Exception as exc:  # OCR missing, a crash in the child: said, the app stays up
            log.exception("opening the page failed")
            self._unreadable(f"the page could not be read: {exc}")
            return
        with self._lock:
            old, self._page_src = self._page_src, None
        if old is not None and old.source is not page.source:
            old.source.close()  # a page loaded again: the old source is done with
        model = page.model
        words = [
            DemoWord(model.words[w].text, page.braille.cells(w), model.line_of_word[w])
            for w in model.reading_order
        ]
        with self._lock:
            self._page_src = page
            self._words = words
            self._index_of = {w: i for i, w in enumerate(model.reading_order)}
            self._given = False
            playing = self._state.playing and self._state.stimulation_on
        self._change(
            EventKind.LOADED,
            tracking=Tracking.FOLLOWING if playing else Tracking.READY,
            loaded=True,
            word_count=len(words),
            **(self._word_fields(0) if words else {}),
        )

    def _unreadable(self, sentence: str) -> None:
        """Bad input: one sentence, the glove blank, nothing presented (so nothing logged)."""
        self._following.clear()
        self._braille.clear()
        self._change(
            EventKind.ERROR,
            sentence,
            tracking=Tracking.FAILED,
            playing=False,
            loaded=True,
            message=sentence,
        )

    # -- running ----------------------------------------------------------------------------

    def run(self, stop: threading.Event) -> None:
        frames = threading.Thread(target=self._frame_loop, args=(stop,), name="follow-frames")
        frames.daemon = True
        self._frames = frames
        frames.start()
        try:
            super().run(stop)
        finally:
            self._following.clear()
            frames.join(FRAME_TIMEOUT_S + 1.0)
            page, self._page_src = self._page_src, None
            if page is not None:
                page.source.close()

    def _go(self) -> None:
        """Reading starts (or resumes): the frames are followed and presented from now."""
        if self._page_src is None:
            return
        self._presenter.resume()
        self._following.set()

    def pause(self) -> None:
        self._following.clear()
        super().pause()

    def emergency_stop(self, source: str = "tui") -> None:
        self._following.clear()
        super().emergency_stop(source)

    def _limit_reached(self) -> None:
        self._following.clear()
        super()._limit_reached()

    def _frame_loop(self, stop: threading.Event) -> None:
        follower: Follower | None = None
        anchor: float | None = None  # monotonic time of media time 0 (paced sources)
        verdicts: collections.Counter[str] = collections.Counter()
        unseen_since: float | None = None
        told_unseen = False
        while not stop.is_set() and not self._closed.is_set():
            page = self._page_src
            st = self.state()
            if page is None or not self._following.is_set() or not st.playing:
                anchor = None  # a pause stops the simulated finger too; it goes on from there
                self._following.wait(0.05)
                continue
            if follower is None or self._source_over:
                if self._source_over:
                    page.source.close()  # read again from the start
                    self._source_over = False
                page.source.open()
                follower = Follower(page.model, self._follow_settings, self._word_reader)
                verdicts.clear()
                unseen_since, told_unseen = None, False
            try:
                frame = page.source.read(FRAME_TIMEOUT_S)
            except DriverError as exc:  # opens but gives nothing, or stopped delivering
                self._no_frames(f"the camera gives no pictures ({exc}). Press P to try again")
                follower = None
                continue
            if frame is None:
                self._source_ended(page)
                follower = None
                continue
            if page.paced:
                now = time.monotonic()
                if anchor is None:
                    anchor = now - frame.t_s
                wait = anchor + frame.t_s - now
                if wait > 0 and stop.wait(wait):
                    return
            arrived = time.monotonic()
            dropped = sum(follower.stats.dropped.values())
            before = dict(follower.stats.dropped)
            events = follower.process(frame.image, frame.t_s, frame.index)
            if follower.frame_location is None:
                if sum(follower.stats.dropped.values()) > dropped:
                    for key, n in follower.stats.dropped.items():
                        if n > before.get(key, 0):
                            verdicts[key] += 1
                else:
                    verdicts["unlocated"] += 1
                if unseen_since is None:
                    unseen_since = frame.t_s
            else:
                verdicts.clear()
                unseen_since, told_unseen = None, True
            for event in events:
                self._on_follow(event, arrived, verdicts)
            if (
                not told_unseen
                and unseen_since is not None
                and follower.last_location is None
                and frame.t_s - unseen_since >= NOT_FOUND_AFTER_S
            ):
                told_unseen = True  # never found yet: say why, once
                self._lost(verdicts, never_found=True)

    def _no_frames(self, sentence: str) -> None:
        self._following.clear()
        self._braille.clear()
        self._presenter.pause()
        self._change(
            EventKind.ERROR,
            sentence,
            playing=False,
            tracking=Tracking.NO_CAMERA,
            message=sentence,
        )

    def _source_ended(self, page: FollowPage) -> None:
        self._following.clear()
        self._source_over = page.restartable
        self._braille.clear()
        self._change(EventKind.END, playing=False, tracking=Tracking.END)

    # -- the follower's events --------------------------------------------------------------

    def _on_follow(
        self, event: FollowEvent, arrived: float, verdicts: collections.Counter[str]
    ) -> None:
        if event.kind is FollowKind.WORD:
            self._present_followed(event, arrived)
            return
        if event.kind is FollowKind.LOST:
            self._presenter.cue("lost")
            self._lost(verdicts, never_found=False)
            return
        self._presenter.cue(event.kind.value)
        tracking, spoken = CUE_TRACKING.get(event.kind, (Tracking.FOLLOWING, False))
        if tracking is not self.state().tracking:
            if spoken and tracking in _DRIFTS:
                if arrived - self._drift_said_at < DRIFT_SPOKEN_EVERY_S:
                    spoken = False
                else:
                    self._drift_said_at = arrived
            self._change(EventKind.TRACKING if spoken else EventKind.STATUS, tracking=tracking)

    def _lost(self, verdicts: collections.Counter[str], never_found: bool) -> None:
        """Tracking lost (or never found): the glove blank, and the likely reason said once."""
        self._braille.clear()
        reason = ""
        seen = {k: n for k, n in verdicts.items() if k != "unlocated"}
        if seen and sum(seen.values()) * 2 >= sum(verdicts.values()):
            reason = max(seen, key=lambda k: seen[k])
        if reason:
            tracking = VERDICT_TRACKING.get(reason, Tracking.LOST)
        else:
            tracking = Tracking.NO_PAGE if never_found else Tracking.LOST
        if tracking is not self.state().tracking:
            self._change(EventKind.TRACKING, tracking=tracking)

    def _present_followed(self, event: FollowEvent, arrived: float) -> None:
        wid = event.word_id
        page = self._page_src
        if wid is None or page is None or wid not in self._index_of:
            return
        index = self._index_of[wid]
        text = event.text or self._words[index].text
        if text == self._words[index].text:
            cells = self._words[index].cells  # the page's braille, in context
        else:  # re-read up close to a different text: only that word's own braille exists
            cells = (
                BrailleTranslator(self._presenter.translator.grade, self._presenter.translator.code)
                .translate(text)
                .cells
            )
        with self._lock:
            self._stream_ids.append(index)
        self.word_frames.append((text, arrived))
        line = event.line if event.line is not None else self._words[index].line
        self._presenter.word_entered(text, line, cells)
        if self.state().tracking is not Tracking.FOLLOWING:
            self._change(EventKind.STATUS, tracking=Tracking.FOLLOWING)

    def _on_presenter(self, event: pe.PresenterEvent) -> None:
        if isinstance(event, pe.WordPresented):
            with self._lock:
                index = (
                    self._stream_ids[event.index] if event.index < len(self._stream_ids) else None
                )
            if index is None:
                return
            self._given = True
            self._change(
                EventKind.WORD,
                event.text,
                word_index=index,
                word=event.text,
                line=event.line,
                cells=tuple(event.cells),
            )
            return
        if isinstance(event, pe.TrackingLost):
            return  # the frame loop said why (and the presenter gave the lost earcon)
        super()._on_presenter(event)

    # -- commands: the keys step through the page's words too --------------------------------

    def _present_page_word(self, index: int) -> None:
        """Present the page's word ``index`` once (the finger goes on from wherever it is)."""
        word = self._words[index]
        with self._lock:
            self._stream_ids.append(index)
        self._presenter.word_entered(word.text, word.line, word.cells)

    def next(self) -> None:
        st = self.state()
        if st.word_index + 1 >= st.word_count:
            self._change(EventKind.LIMIT, "last word")
            return
        self._navigate(lambda: self._present_page_word(st.word_index + 1))

    def previous(self) -> None:
        st = self.state()
        if st.word_index == 0:
            self._change(EventKind.LIMIT, "first word")
            return
        self._navigate(lambda: self._present_page_word(st.word_index - 1))

    def next_line(self) -> None:
        st = self.state()
        with self._lock:
            later = [i for i in range(st.word_index + 1, len(self._words))
                     if self._words[i].line != st.line]  # fmt: skip
        if not later:
            self._change(EventKind.LIMIT, "last line")
            return
        self._navigate(lambda: self._present_page_word(later[0]))

    def repeat(self) -> None:
        if not self._given:
            self._change(EventKind.LIMIT, "no word yet: put the finger on the page")
            return
        super().repeat()

    def spell(self) -> None:
        if not self._given:
            self._change(EventKind.LIMIT, "no word yet: put the finger on the page")
            return
        super().spell()

    def close(self) -> None:
        self._following.clear()
        super().close()
        frames = self._frames
        if frames is not None:
            frames.join(FRAME_TIMEOUT_S + 1.0)
        reader_close = getattr(self._word_reader, "close", None)
        if reader_close is not None:
            reader_close()
