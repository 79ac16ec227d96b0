# Copyright 2026 crawler_ros maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Is a recording complete? The stamps the gait schedules against the stamps received.

The gait generator stamps setpoint k of an epoch `start + c period + offset_j` in integer
ns (crawler_ros.core.schedule) and describes each epoch on /crawler/gait; the simulator
answers every setpoint with odometry and joint states of the same stamp. So the stamps a
stream must hold are known exactly. `Timeline` holds the epochs, `StreamTrack` follows one
stream in order (the recorder feeds it live, `check` from a bag) and counts what is
missing, with the stamps of the first gap. No rclpy: bags are checked offline.
"""

import bisect
from dataclasses import dataclass
from pathlib import Path
import struct
from typing import Iterable, Optional, TextIO, Union

from crawler_ros.core.contract import ContractError, GaitDescription

# The stamped streams of a crawler, and their topics in the default namespace.
STAMPED_LEAVES = ('setpoints', 'joint_states', 'odom')
GAIT_TOPIC = '/crawler/gait'
STAMPED_TOPICS = tuple(f'/crawler/{leaf}' for leaf in STAMPED_LEAVES)
# Stamps held while no gait is known yet (the recorder may get setpoints before it).
PENDING_LIMIT = 200_000


def header_stamp_ns(data: bytes) -> int:
    """Return the header stamp of a CDR message that starts with a std_msgs/Header."""
    order = '<' if data[1] == 1 else '>'
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    return sec * 1_000_000_000 + nanosec


@dataclass
class _Segment:
    """One epoch: the schedule from `start` until the next epoch starts (or the end)."""

    start: int
    period: int
    offsets: tuple
    run: str
    stop: Optional[int] = None  # exclusive; None: open
    seen: int = -1  # the largest stamp observed in it (bounds a killed run's tail)

    def count_le(self, t: int) -> int:
        """Count this segment's stamps <= t (ignoring `stop`)."""
        if t < self.start:
            return 0
        cycle, rest = divmod(t - self.start, self.period)
        return cycle * len(self.offsets) + bisect.bisect_right(self.offsets, rest)

    def stamp(self, index: int) -> int:
        """Return the stamp [ns] of this segment's sample number `index` (from 0)."""
        cycle, sample = divmod(index, len(self.offsets))
        return self.start + cycle * self.period + self.offsets[sample]

    def on_schedule(self, t: int) -> bool:
        """Whether `t` [ns] is one of this segment's scheduled stamps."""
        if t < self.start or (self.stop is not None and t >= self.stop):
            return False
        rest = (t - self.start) % self.period
        position = bisect.bisect_left(self.offsets, rest)
        return position < len(self.offsets) and self.offsets[position] == rest


class Timeline:
    """The epochs of a recording, from its /crawler/gait descriptions."""

    def __init__(self):
        self.segments = []
        self.end_ns = None  # the last setpoint's stamp, if the gait has a cycle count

    def __bool__(self) -> bool:
        return bool(self.segments)

    def add_gait(self, description: GaitDescription) -> None:
        """Add an epoch (or replace the one with the same start) from a gait description."""
        schedule = description.schedule
        segment = _Segment(description.start_ns, schedule.period_ns, schedule.offsets_ns,
                           description.run)
        # what the run announced before from this epoch's first setpoint on is replaced
        begin = description.begin_ns
        self.segments = [s for s in self.segments if s.start != segment.start and not (
            s.run == segment.run and s.start >= begin)]
        self.segments.append(segment)
        lead = description.transition
        if lead is not None:
            # the transition: one pass of its stamps, up to the epoch's start
            self.segments.append(_Segment(lead.start_ns, lead.schedule.period_ns,
                                          lead.schedule.offsets_ns, description.run))
        self.segments.sort(key=lambda s: s.start)
        for before, after in zip(self.segments, self.segments[1:]):
            before.stop = after.start
        self.segments[-1].stop = None
        if self.segments[-1] is segment:
            self.end_ns = description.end_ns()

    def add_gait_json(self, text: str) -> bool:
        """Add an epoch from the JSON text of /crawler/gait; False if it is not one."""
        try:
            self.add_gait(GaitDescription.from_json(text))
        except ContractError:
            return False
        return True

    def _segment_of(self, t: int) -> Optional[_Segment]:
        starts = [s.start for s in self.segments]
        position = bisect.bisect_right(starts, t) - 1
        return self.segments[position] if position >= 0 else None

    def _stop(self, number: int) -> Optional[int]:
        """Exclusive end of segment `number`: a run cut off ends after its last stamp seen."""
        segment = self.segments[number]
        if segment.stop is None:
            return None if self.end_ns is None else self.end_ns + 1
        following = self.segments[number + 1]
        if following.run != segment.run:
            return min(segment.stop, segment.seen + 1)
        return segment.stop

    def observe(self, t: int) -> None:
        """Note a stamp seen on any stream (what a cut-off run published at least)."""
        segment = self._segment_of(t)
        if segment is not None and t > segment.seen and segment.on_schedule(t):
            segment.seen = t

    def on_schedule(self, t: int) -> bool:
        """Tell whether `t` is a stamp the gait schedules."""
        segment = self._segment_of(t)
        return segment is not None and segment.on_schedule(t) and (
            self.end_ns is None or segment is not self.segments[-1] or t <= self.end_ns)

    def between(self, low: Optional[int], high: int) -> tuple:
        """
        Return (count, first, last) of the scheduled stamps strictly between low and high.

        `low` None: from the start of the first epoch. first/last are None if count is 0.
        """
        count, first, last = 0, None, None
        for number, segment in enumerate(self.segments):
            stop = self._stop(number)
            upper = high - 1 if stop is None else min(high - 1, stop - 1)
            lower = segment.start - 1 if low is None else max(low, segment.start - 1)
            if upper <= lower:
                continue
            begin, end = segment.count_le(lower), segment.count_le(upper)
            if end > begin:
                count += end - begin
                first = segment.stamp(begin) if first is None else first
                last = segment.stamp(end - 1)
        return count, first, last


@dataclass
class Gap:
    """Scheduled stamps missing from a stream: how many, the first and the last [ns]."""

    count: int
    first_ns: int
    last_ns: int

    def text(self) -> str:
        """Describe the gap: its count, first and last stamp in s and ns."""
        return (f'{self.count} from {self.first_ns / 1e9:.9f} s to {self.last_ns / 1e9:.9f} s'
                f' (stamps {self.first_ns}..{self.last_ns} ns)')


class StreamTrack:
    """Follows one stamped stream in order against a Timeline."""

    def __init__(self, name: str, timeline: Timeline):
        self.name, self.timeline = name, timeline
        self.received = 0
        self.repeated = 0
        self.unexpected = 0
        self.missing = 0
        self.first_gap = None
        self.last = None
        self.pending = []

    def feed(self, stamp: int) -> None:
        """Take the next stamp of the stream."""
        if not self.timeline:
            if len(self.pending) < PENDING_LIMIT:
                self.pending.append(stamp)
            else:
                self.unexpected += 1
            return
        if self.pending:
            pending, self.pending = sorted(self.pending), []
            for held in pending:
                self._take(held)
        self._take(stamp)

    def _take(self, stamp: int) -> None:
        if self.last is not None and stamp <= self.last:
            self.repeated += 1
            return
        if not self.timeline.on_schedule(stamp):
            self.unexpected += 1
            return
        self.timeline.observe(stamp)
        self._gap(stamp)
        self.last = stamp
        self.received += 1

    def _gap(self, high: int) -> int:
        count, first, last = self.timeline.between(self.last, high)
        if count:
            self.missing += count
            if self.first_gap is None:
                self.first_gap = Gap(count, first, last)
        return count

    def finish(self, end_ns: Optional[int]) -> None:
        """Count the stamps missing after the last one received, up to `end_ns` (incl.)."""
        self.feed_pending()
        if end_ns is not None and self.timeline and (self.last is None or end_ns > self.last):
            self._gap(end_ns + 1)

    def feed_pending(self) -> None:
        """Take the stamps held while no gait was known, in order, once one is."""
        if self.pending and self.timeline:
            pending, self.pending = sorted(self.pending), []
            for held in pending:
                self._take(held)

    def expected(self) -> int:
        """Return the count of scheduled stamps so far: received plus missing."""
        return self.received + self.missing

    def line(self) -> str:
        """One line: complete, or the count missing and the first gap."""
        text = f'{self.name}: {self.received} of {self.expected()}'
        if self.missing:
            text += f', {self.missing} missing; first gap: {self.first_gap.text()}'
        else:
            text += ', complete'
        if self.unexpected:
            text += f'; {self.unexpected} not on the schedule'
        return text

    def to_dict(self) -> dict:
        """Return this stream's counts and first gap [ns] as a JSON object."""
        gap = self.first_gap
        return {'received': self.received, 'expected': self.expected(),
                'missing': self.missing, 'repeated': self.repeated,
                'unexpected': self.unexpected,
                'first_gap': None if gap is None else {
                    'count': gap.count, 'first_ns': gap.first_ns, 'last_ns': gap.last_ns}}


@dataclass
class Completeness:
    """The verdict on a recording's stamped streams."""

    streams: dict
    end_ns: Optional[int]
    gait: bool
    gait_topic: str = GAIT_TOPIC

    @property
    def complete(self) -> Optional[bool]:
        """Every scheduled sample there: True, False; None without a schedule (unknown)."""
        if not self.gait:
            return None
        return all(not t.missing and not t.unexpected for t in self.streams.values())

    def complete_text(self) -> str:
        """Return `complete` as the recorder says it: 'true', 'false' or 'unknown'."""
        return {True: 'true', False: 'false', None: 'unknown'}[self.complete]

    @property
    def missing(self) -> int:
        """Count the scheduled stamps missing over every stream."""
        return sum(t.missing for t in self.streams.values())

    def lines(self) -> list:
        """One line per stream that is short (all of them with `everything`)."""
        if not self.gait:
            return [f'no {self.gait_topic} description: the expected stamps are unknown']
        return [t.line() for t in self.streams.values() if t.missing or t.unexpected]

    def to_dict(self) -> dict:
        """Return the verdict and every stream's counts as a JSON object."""
        return {'complete': self.complete, 'missing': self.missing, 'end_ns': self.end_ns,
                'gait': self.gait,
                'streams': {name: t.to_dict() for name, t in self.streams.items()}}


def tracks(timeline: Timeline, topics: Iterable[str] = STAMPED_TOPICS) -> dict:
    """Return one StreamTrack per topic, all on `timeline`, by topic name."""
    return {name: StreamTrack(name, timeline) for name in topics}


def conclude(timeline: Timeline, streams: dict, through_end: bool,
             gait_topic: str = GAIT_TOPIC) -> Completeness:
    """
    Finish every track and return the verdict.

    `gait_topic`: where the gait descriptions were (named when there was none).

    Each stream must reach the gait's last setpoint if `through_end` (a finished run),
    else the latest stamp any stream reached (a stream short of the others is short).
    """
    for track in streams.values():
        track.feed_pending()
    lasts = [t.last for t in streams.values() if t.last is not None]
    end = timeline.end_ns if through_end and timeline.end_ns is not None else (
        max(lasts) if lasts else None)
    for track in streams.values():
        # a stream with no message at all was not published (no simulator), unless the run
        # is known to have finished
        if through_end or track.received:
            track.finish(end)
    return Completeness(streams, end, bool(timeline), gait_topic)


def check(path: Union[str, Path], through_end: bool = False) -> Completeness:
    """Check the stamped streams of a bag against its gait descriptions (BagError if unread)."""
    from crawler_ros.bag.names import CrawlerTopics
    from crawler_ros.bag.reader import read_raw, summary
    info = summary(path)
    present = {t.name for t in info.topics}
    timeline = Timeline()
    # the streams of the bag's own namespace (default /crawler)
    topics = CrawlerTopics.of(info)
    stamped = [topics[leaf] for leaf in STAMPED_LEAVES]
    twin = [topics[f'twin/{leaf}'] for leaf in STAMPED_LEAVES[1:]]
    if any(t in present for t in twin):  # a robot in the loop: the simulator is its twin
        stamped = stamped[:1] + twin
    gait = topics.gait
    streams = tracks(timeline, [t for t in stamped if t in present])
    if gait in present:
        for _, _, _, data in read_raw(path, [gait]):
            timeline.add_gait_json(cdr_string(data))
    stamps = {name: [] for name in streams}
    if streams:
        for topic, _, _, data in read_raw(path, list(streams)):
            stamps[topic].append(header_stamp_ns(data))
    for values in stamps.values():
        values.sort()
        for stamp in values:
            timeline.observe(stamp)  # first: a cut-off run's tail is bounded by every stream
    for name, track in streams.items():
        for stamp in stamps[name]:
            track.feed(stamp)
    return conclude(timeline, streams, through_end, gait)


def cdr_string(data: bytes) -> str:
    """Return the text of a CDR std_msgs/String."""
    order = '<' if data[1] == 1 else '>'
    (length,) = struct.unpack_from(order + 'I', data, 4)
    return data[8:8 + max(length - 1, 0)].decode('utf-8', errors='replace')


def check_run(bag: Union[str, Path], finished: bool, out: TextIO) -> bool:
    """
    `crawler run`'s check of its bag: one line per short stream on `out`; True if complete.

    A bag without a schedule (no gait) is not complete: its expected stamps are unknown.

    `finished`: every cycle was reported, so each stream must reach the gait's last stamp.
    """
    from crawler_ros.bag.errors import BagError
    try:
        result = check(bag, through_end=finished)
    except BagError as error:
        print(f'crawler run: bag check: {error}', file=out)
        return False
    for line in result.lines():
        print(f'crawler run: bag incomplete: {line}', file=out)
    return bool(result.complete)
