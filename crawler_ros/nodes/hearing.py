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
Whether the recorder hears its live peers: deafness noticed within a bound, healed, said.

Every crawler node sends a heartbeat (`<ns>/<node>/_alive`, liveness.py) every 0.5 s, and
DDS reports whether each heartbeat writer's liveliness is asserted (discovery's traffic,
not the data's). The recorder reads every heartbeat in its namespace, and tells `heard()`
of every message it takes from a topic it does not publish itself. Once some peer is live
and nothing (no heartbeat, no message) has come for DEAF_AFTER s, the recorder is deaf: it
recreates its readers (`heal`). Anything heard within HEAL_WAIT s of that heals it; else
it tries once more, and after HEALS tries it is an ERROR for as long as it stays deaf.
(A recorder busy with a backlog takes its data before the heartbeats queued behind it:
the data counts, or a busy recorder would be judged deaf.)

The bound, on the recorder's own clock: deafness is noticed at most DEAF_AFTER + CHECK
(3.5 s) after the last thing heard (or after the first peer became live, if nothing was
ever heard); a heal is judged at most HEAL_WAIT + CHECK (5.5 s) after it; an ERROR comes
at most DEAF_AFTER + CHECK + HEALS (HEAL_WAIT + CHECK) (14.5 s) after the last thing heard.
A check that comes late (the recorder itself stopped or starved) measures no silence: the
readers may hold what came meanwhile.
"""

from dataclasses import dataclass
import functools
import time
from typing import Callable, Iterable, Optional

from crawler_ros.nodes.liveness import ALIVE_QOS
from crawler_ros.nodes.timers import steady_timer
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import Empty

DEAF_AFTER = 3.0  # [s] six heartbeats (every 0.5 s) missed from every live peer
CHECK = 0.5       # [s] between checks
HEAL_WAIT = 5.0   # [s] after the readers were recreated, for a heartbeat
HEALS = 2         # readers recreated this often before deafness is an ERROR
STALLED = 3 * CHECK  # a check this late: the recorder did not run, silence is unmeasured
ALIVE_SUFFIX = '/_alive'

OK, HEALING, HEALED, NOT_HEALED = 'ok', 'healing', 'healed', 'not healed'


@dataclass
class _Peer:
    """One peer's heartbeat reader and what DDS said of its writer."""

    reader: object
    live: int = 0     # its writers whose liveliness is asserted
    matched: int = 0  # its writers matched to the reader


class Hearing:
    """The heartbeats of a node's namespace; `heal()` when none comes from live peers."""

    def __init__(self, node: Node, heal: Callable[[], None],
                 muted: Callable[[], bool] = lambda: False,
                 changed: Callable[[], None] = lambda: None,
                 clock: Callable[[], float] = time.monotonic):
        """
        Watch the heartbeats found by `discover`, every CHECK s.

        Args:
            node: the recorder (its namespace, its timers).
            heal: recreates the node's readers (the heartbeat readers are remade here).
            muted: True while a heartbeat must be dropped (the deaf fault of the tests).
            changed: called when the state changes (the node says it at once).
            clock: monotonic seconds (tests inject one).
        """
        self.node, self.heal, self.muted, self.clock = node, heal, muted, clock
        self.changed = changed
        self.own = node.get_fully_qualified_name() + ALIVE_SUFFIX
        self.prefix = node.get_namespace().rstrip('/') + '/'
        self.peers = {}
        now = clock()
        self.last_heard = self.quiet_from = self.last_check = now
        self.state = OK
        self.deaf_since = None
        self.heal_at = None
        self.tries = 0         # heals in the present deaf spell
        self.heals = 0         # readers recreated, in all
        self.healed = 0        # deaf spells ended by a heal
        self.deaf_seconds = 0.0  # the longest spell so far [s]
        self.timer = steady_timer(node, CHECK, self.check)

    # -- the readers -------------------------------------------------------------------

    def discover(self, topics: Iterable[str]) -> None:
        """Read every heartbeat of the namespace (but our own) among `topics` (names)."""
        for topic in topics:
            if (topic.endswith(ALIVE_SUFFIX) and topic.startswith(self.prefix)
                    and topic != self.own and topic not in self.peers):
                self.peers[topic] = _Peer(self._reader(topic))

    def _reader(self, topic: str):
        return self.node.create_subscription(
            Empty, topic, functools.partial(self._on_heartbeat, topic), ALIVE_QOS,
            event_callbacks=SubscriptionEventCallbacks(
                liveliness=functools.partial(self._on_liveliness, topic),
                matched=functools.partial(self._on_matched, topic)))

    def renew(self) -> None:
        """Recreate every heartbeat reader (part of a heal), its peer's liveliness kept."""
        for topic, peer in self.peers.items():
            self.node.destroy_subscription(peer.reader)
            # the writers stay live until DDS says otherwise to the new reader
            self.peers[topic] = _Peer(self._reader(topic), peer.live, peer.matched)

    def _on_liveliness(self, topic: str, event) -> None:
        peer = self.peers.get(topic)
        if peer is not None:
            peer.live = event.alive_count

    def _on_matched(self, topic: str, event) -> None:
        peer = self.peers.get(topic)
        if peer is not None:
            peer.matched = event.current_count

    def _on_heartbeat(self, topic: str, msg) -> None:
        if not self.muted():
            self.heard()

    def heard(self) -> None:
        """Take note that something came from a peer (a heartbeat, or a message)."""
        self.last_heard = self.clock()
        if self.state in (HEALING, NOT_HEALED):
            self.healed += 1
            self.state = HEALED
            self.node.get_logger().warning(
                f'healed: hearing again {self.last_heard - self.deaf_since:.1f} s after '
                f'the last thing heard, once the readers were recreated ({self.tries} time(s))')
            self.changed()

    # -- the judgement ----------------------------------------------------------------

    def live(self) -> int:
        """Count the peers whose heartbeat is matched and its liveliness asserted."""
        # matched too: a liveliness event taken after the writer left (a stopping peer
        # withdraws it) must not make the peer live again
        return sum(1 for p in self.peers.values() if p.live and p.matched)

    def silent_for(self, now: Optional[float] = None) -> float:
        """Return how long nothing came while some peer was live [s]."""
        now = self.clock() if now is None else now
        return max(0.0, now - max(self.last_heard, self.quiet_from))

    def check(self) -> None:
        """Notice deafness, heal it, and judge the heal (every CHECK s)."""
        now = self.clock()
        if now - self.last_check > STALLED or not self.live():
            # the recorder itself did not run (its readers may hold what came), or there
            # is no one to hear: no silence is measured
            self.quiet_from = now
        self.last_check = now
        silent = self.silent_for(now)
        if self.state in (OK, HEALED):
            if silent >= DEAF_AFTER:
                self.deaf_since = now - silent
                self.tries = 0
                self._heal(now, silent)
        else:
            self.deaf_seconds = max(self.deaf_seconds, silent)
            if not silent:
                self.state = OK  # no peer live any more: nothing to judge
            elif now - self.heal_at >= HEAL_WAIT:
                if self.tries < HEALS:
                    self._heal(now, silent)
                elif self.state != NOT_HEALED:
                    self.state = NOT_HEALED
                    self.node.get_logger().error(self.text(now))
                    self.changed()

    def _heal(self, now: float, silent: float) -> None:
        self.deaf_seconds = max(self.deaf_seconds, silent)
        self.tries += 1
        self.heals += 1
        self.heal_at = now
        self.state = HEALING
        self.node.get_logger().warning(
            f'deaf: nothing from {self.live()} live peer(s) for {silent:.1f} s; '
            f'recreating the readers ({self.tries} of {HEALS})')
        self.renew()
        self.heal()
        self.changed()

    # -- what it says -----------------------------------------------------------------

    def text(self, now: Optional[float] = None) -> str:
        """Return '' while hearing (and never deaf), else what happened, in one phrase."""
        silent = self.silent_for(now)
        if self.state == HEALING:
            return (f'deaf: nothing from {self.live()} live peer(s) for {silent:.1f} s; '
                    f'readers recreated ({self.tries} of {HEALS})')
        if self.state == NOT_HEALED:
            return (f'deaf: nothing from {self.live()} live peer(s) for {silent:.1f} s; '
                    f'readers recreated {self.tries} times without effect')
        if self.healed:
            return f'healed {self.healed} time(s) by recreating the readers'
        return ''

    def values(self) -> dict:
        """Return the keys of the recorder's /diagnostics (docs/interfaces.md)."""
        return {'hearing': self.state, 'peers_live': self.live(),
                'silent_for': round(self.silent_for(), 3), 'heals': self.heals,
                'healed': self.healed}

    def verdict(self) -> str:
        """Return how the recording heard: 'ok', 'healed' or 'deaf' (metadata, exit log)."""
        if self.state in (HEALING, NOT_HEALED):
            return 'deaf'
        return 'healed' if self.healed else 'ok'
