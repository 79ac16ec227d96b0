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
The recorder node: records its crawler's namespace into a crash-safe rosbag2 bag (rosbags).

What it records: every topic under its own namespace, /clock when it uses sim time, and
what `recorder.topics` names (topics, namespaces ending in /, or * for every topic). The
graph is polled every 0.5 s and each new such topic with a publisher is subscribed raw (the
CDR bytes go to the bag untouched), with a QoS chosen from what its publishers offer, as
ros2cli's `choose_qos` does; the offered QoS is stored in the bag's metadata. Messages are
stamped with their receive time: the ROS clock of the node when `use_sim_time` is set (a
message that arrives before the first /clock is stamped 0, sim time not having begun), else
the system time at which DDS received the message (the executor's latency does not leak
into the stamps). The bag is one file, or one per `recorder.max_bag_size` bytes or
`recorder.max_bag_duration` seconds, made safe about once a second (see
`crawler_ros.bag.writer`), so a kill loses about the last second; SIGINT and SIGTERM close
it properly.

The stamped crawler streams are followed against the gait's schedule as they are written
(`crawler_ros.bag.completeness`): every sample missing from the bag is counted on
/diagnostics and reported at exit, with the stamps of the first gap. Without a schedule
(no gait heard) completeness is unknown, and said so: never complete.

The recorder reads its peers' heartbeats (`crawler_ros.nodes.hearing`): when live peers
send nothing it hears, it recreates its readers, and says so on /diagnostics (WARN while
deaf, ERROR if that does not heal it).

Faults for the tests (a dropped message, a stalling disk) come from nodes/faults.py, and
only when CRAWLER_FAULTS=1 says so.
"""

from dataclasses import dataclass
import functools
from pathlib import Path
import sys
import time
from typing import Iterable, List, Optional

from crawler_ros.bag import BagError, BagWriter
from crawler_ros.bag import completeness
from crawler_ros.bag import ros as bag_ros
from crawler_ros.nodes import hearing
from crawler_ros.nodes.diagnostics import ERROR, Health, OK, WARN
from crawler_ros.nodes.drain import drain
from crawler_ros.nodes.faults import recorder_faults
from crawler_ros.nodes.liveness import heartbeat
from crawler_ros.nodes.parameters import ParameterMixin
from crawler_ros.nodes.qos import (CLOCK_QOS, LATCHED_QOS, PROGRESS_QOS, SETPOINT_QOS,
                                   STATE_QOS)
from crawler_ros.nodes.spin import GracefulNode, spin_node, SpinSettings
from crawler_ros.nodes.timers import steady_timer
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.topic_endpoint_info import TopicEndpointInfo
from std_msgs.msg import Header

DISCOVERY_PERIOD = 0.5
HEALTH_PERIOD = 1.0
# The writer makes safe what is a second old; check often so that holds when idle.
TICK_PERIOD = 0.1
# After a stop, how long the readers may still be drained into the bag at most.
DRAIN_LIMIT = 10.0
# [s] after its start a recorder without a schedule says it cannot judge its bag
SCHEDULE_GRACE = 10.0
# [s] a received message waits at most this before it is made safe from a kill, then as
# long as the recorder is kept from running: 1.525 s were lost at load 13 with 1 s (a
# flush 0.5 s late). An MCAP flush ends a chunk; a sqlite3 one closes a file: a second.
FLUSH_SECONDS = {'mcap': 0.5, 'sqlite3': 1.0}


# The crawler's own topics are subscribed from the start, with the QoS their publishers
# offer: a topic whose publisher comes up later (the setpoints) loses nothing.
KNOWN_TOPICS = {
    'setpoints': ('sensor_msgs/msg/JointState', SETPOINT_QOS),
    'gait': ('std_msgs/msg/String', LATCHED_QOS),
    'config': ('std_msgs/msg/String', LATCHED_QOS),
    'joint_states': ('sensor_msgs/msg/JointState', STATE_QOS),
    'odom': ('nav_msgs/msg/Odometry', STATE_QOS),
    'progress': ('diagnostic_msgs/msg/DiagnosticArray', PROGRESS_QOS),
}


# The streams stamped with the setpoint's stamp; `~/recorded` is the least stamp of them.
STAMPED_STREAMS = ('setpoints', 'joint_states', 'odom')
# `~/recorded` goes out at most this often [s] (a fast-mode window takes about 0.25 s)
RECORDED_PERIOD = 0.01


header_stamp_ns = completeness.header_stamp_ns
# After a stop, the readers are drained until they stay empty this long [s].
QUIET = 0.3


class RecorderError(SystemExit):
    """A recorder that cannot start: bad parameters or an unusable bag directory (exit 2)."""


@dataclass(frozen=True)
class RecorderSettings:
    """
    The recorder's parameters (read only: the bag is chosen once, at start).

    Attributes:
        output: recorder.output, the bag directory ('' for bags/<time>).
        storage: recorder.storage, mcap or sqlite3.
        topics: recorder.topics: recorded beside the own namespace.
        max_bag_size: recorder.max_bag_size: bytes of a bag file before the next (0: one).
        max_bag_duration: recorder.max_bag_duration: seconds of a bag file likewise.
    """

    output: str
    storage: str
    topics: tuple
    max_bag_size: int
    max_bag_duration: int

    @classmethod
    def of(cls, params: dict) -> 'RecorderSettings':
        """Read the settings from the parameters."""
        return cls(params['recorder.output'], params['recorder.storage'],
                   tuple(params['recorder.topics'].split()), params['recorder.max_bag_size'],
                   params['recorder.max_bag_duration'])


def default_output(now: float = None) -> Path:
    """Return `bags/<YYYYmmdd-HHMMSS>`, with a suffix if that exists already."""
    base = Path('bags') / time.strftime('%Y%m%d-%H%M%S', time.localtime(now))
    candidate, n = base, 0
    while candidate.exists():
        n += 1
        candidate = base.with_name(f'{base.name}-{n}')
    return candidate


class Recorder(ParameterMixin, GracefulNode, Node):
    """Subscribes to its namespace (and what it is told to), raw, and writes it to a bag."""

    Settings = RecorderSettings
    start_error = RecorderError
    # nothing here is latency-bound: 5 ms between executor wake-ups
    spin_settings = SpinSettings(batch_pause=0.005)

    def __init__(self, faults=None, **kwargs):
        """
        Start recording.

        Args:
            faults: faults to inject into the write path (nodes/faults.py), default those
                the environment asks for (none unless CRAWLER_FAULTS=1).
            **kwargs: rclpy's Node arguments (context, parameter_overrides, ...).
        """
        super().__init__('recorder', namespace=kwargs.pop('namespace', 'crawler'), **kwargs)
        self.declare_crawler_parameters(('recorder',), read_only=True)
        settings = self.settings
        self.extra = list(settings.topics)
        # the faults' spec before the bag, so that a bad one writes nothing
        self.faults = faults
        if faults is None:
            try:
                self.faults, warning = recorder_faults()
            except ValueError as error:
                raise self.cannot_start(f'{self.get_name()}: {error}') from None
            if warning:
                self.get_logger().warning(warning)
        path = Path(settings.output) if settings.output else default_output()
        try:
            self.writer = BagWriter(path, settings.storage,
                                    max_bag_size=settings.max_bag_size,
                                    max_bag_duration=settings.max_bag_duration,
                                    flush_seconds=FLUSH_SECONDS[settings.storage]).open()
        except BagError as error:
            raise self.cannot_start(f'{self.get_name()}: {error}') from None
        self.bag = path.resolve()
        self.started_at = time.monotonic()
        self.recording = {}
        self.subscribed = {}  # topic -> (message class, QoS) of its reader, to remake it
        self.matched = {}     # topic -> publishers its reader is matched to
        self.skipped = {}
        self.lost = 0
        self.lost_by_topic = {}
        self.write_errors = 0
        self.health = Health(self, 'bag')
        self.hearing = hearing.Hearing(self, self._heal, muted=self.faults.deaf,
                                       changed=self.publish_health)
        # how far the stamped crawler streams are in the bag: fast mode paces on it
        self.recorded_pub = self.create_publisher(Header, '~/recorded', LATCHED_QOS)
        self.stamped = {}
        # what the stamped streams must hold, from the gait: counts what the bag misses
        self.timeline = completeness.Timeline()
        self.tracks = {}
        self.recorded_ns = -1
        self.recorded_sent = 0.0
        # Steady-clock timers: with use_sim_time and no /clock, ROS-time timers never fire.
        steady_timer(self, DISCOVERY_PERIOD, self.discover)
        steady_timer(self, TICK_PERIOD, self._tick)
        steady_timer(self, HEALTH_PERIOD, self.publish_health)
        heartbeat(self)
        self.get_logger().info(f'recording {self.get_namespace()}/ '
                               f'{" ".join(self.extra)} to {self.bag} ({settings.storage})')
        namespace = self.get_namespace().rstrip('/')
        self.latched_known = {}
        self.undeclared = {}
        for name, (msgtype, qos) in KNOWN_TOPICS.items():
            self._record(f'{namespace}/{name}', msgtype, None, qos)
            self.latched_known[f'{namespace}/{name}'] = msgtype
            if name in STAMPED_STREAMS:
                self.stamped[f'{namespace}/{name}'] = -1
                self.tracks[f'{namespace}/{name}'] = completeness.StreamTrack(
                    name, self.timeline)
        self.gait_topic = f'{namespace}/gait'
        if self.wanted('/clock'):
            self._record('/clock', 'rosgraph_msgs/msg/Clock', None, CLOCK_QOS)
        self.discover()

    # -- discovery ----------------------------------------------------------------------

    def wanted(self, topic: str) -> bool:
        """Tell whether `topic` is recorded: the own namespace, /clock with sim time, extras."""
        if any(e == topic or (e.endswith('/') and topic.startswith(e)) for e in self.extra):
            return True
        if any(token.startswith('_') for token in topic.split('/')):
            return False  # hidden (the nodes' heartbeats), as `ros2 bag record` has it
        if topic.startswith(self.get_namespace().rstrip('/') + '/'):
            return True
        if topic == '/clock' and self.get_parameter('use_sim_time').value:
            return True
        return '*' in self.extra

    def discover(self) -> None:
        """Subscribe to the topics that appeared since the last poll."""
        names_and_types = self.get_topic_names_and_types()
        self.hearing.discover(topic for topic, _ in names_and_types)
        for topic, types in names_and_types:
            if topic in self.latched_known:
                self._relax(topic)
            if topic in self.recording or topic in self.skipped or not self.wanted(topic):
                continue
            if len(types) != 1:
                self._skip(topic, f'{len(types)} types on one topic ({", ".join(types)})')
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # no offered QoS to go by yet: wait for a publisher
            self._record(topic, types[0], publishers)

    def _record(self, topic: str, msgtype: str, publishers, qos=None) -> None:
        """Subscribe raw; `qos` given: a known topic, offered (and taken) with that QoS."""
        try:
            msg_class = bag_ros.message_class(msgtype)
            if qos is None:
                qos = choose_qos(publishers)
                self.writer.add_topic(topic, msgtype, [bag_ros.qos_to_rosbags(p.qos_profile)
                                                       for p in publishers])
            else:
                # into the bag at its first message, with what its publishers offer then
                self.undeclared[topic] = (msgtype, qos)
        except BagError as error:
            self._skip(topic, str(error))
            return
        # deep on our side whatever the offer: a busy recorder must not drop samples
        qos = QoSProfile(history=qos.history, depth=max(qos.depth, 10000),
                         reliability=qos.reliability, durability=qos.durability)
        self._subscribe(topic, msg_class, qos)
        self.get_logger().info(
            f'recording {topic} [{msgtype}] {qos.reliability.name.lower()}, '
            f'{qos.durability.name.lower()}, depth {qos.depth}')

    def _declare(self, topic: str) -> None:
        msgtype, qos = self.undeclared.pop(topic)
        offers = [p.qos_profile for p in self.get_publishers_info_by_topic(topic)] or [qos]
        self.writer.add_topic(topic, msgtype, [bag_ros.qos_to_rosbags(q) for q in offers])

    def _relax(self, topic: str) -> None:
        """
        Take a known topic volatile once a publisher offers only that.

        Our transient-local reader would not match such a publisher.
        """
        publishers = self.get_publishers_info_by_topic(topic)
        if not publishers:
            return
        msgtype = self.latched_known.pop(topic)
        # the offered QoS stays the one declared at the start: rosbags reads a split only
        # through connections equal to the metadata's, so it must not change mid-bag
        if not any(p.qos_profile.durability == DurabilityPolicy.VOLATILE for p in publishers):
            return
        self.destroy_subscription(self.recording.pop(topic))
        qos = choose_qos(publishers)
        self._subscribe(topic, bag_ros.message_class(msgtype), QoSProfile(
            history=qos.history, depth=max(qos.depth, 10000), reliability=qos.reliability,
            durability=DurabilityPolicy.VOLATILE))
        self.get_logger().info(f'{topic}: a publisher offers volatile durability, '
                               'recording it volatile')

    def _subscribe(self, topic: str, msg_class, qos: QoSProfile) -> None:
        """Read `topic` raw with `qos` (kept, so that a heal can make the reader again)."""
        self.subscribed[topic] = (msg_class, qos)
        # what we publish ourselves (our statuses, recorder/recorded) is no sign of hearing
        self.own_topics = {name for name, _ in self.get_publisher_names_and_types_by_node(
            self.get_name(), self.get_namespace())}
        self.matched[topic] = 0
        self.recording[topic] = self.create_subscription(
            msg_class, topic, functools.partial(self._on_message, topic), qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(
                message_lost=functools.partial(self._on_lost, topic),
                matched=functools.partial(self._on_matched, topic)))

    def _on_matched(self, topic: str, event) -> None:
        self.matched[topic] = event.current_count

    def _heal(self) -> None:
        """
        Recreate every reader: what a deaf one missed of a writer's history comes again.

        A reader of a transient-local topic gets the writer's history anew: a reader that
        was not deaf after all (no peer heard: every peer stuck) repeats it in the bag, which
        the completeness check counts as repeated, not missing.
        """
        for topic, subscription in list(self.recording.items()):
            self.destroy_subscription(subscription)
            self._subscribe(topic, *self.subscribed[topic])
        self.faults.healed()

    def _skip(self, topic: str, reason: str) -> None:
        self.skipped[topic] = reason
        self.get_logger().warning(f'not recording {topic}: {reason}')

    # -- recording ----------------------------------------------------------------------

    def _on_message(self, topic: str, data: bytes, info) -> None:
        if topic not in self.own_topics and not self.faults.deaf():
            self.hearing.heard()  # from a peer: not deaf, however late its heartbeat
        self._write(topic, data, info)
        subscription = self.recording.get(topic)
        if subscription is not None:
            drain(subscription, functools.partial(self._write, topic))
        if topic in self.stamped:
            self._publish_recorded()

    def _publish_recorded(self, force: bool = False) -> None:
        """Publish the stamp up to which every stamped crawler stream is in the bag."""
        now = time.monotonic()
        if not force and now - self.recorded_sent < RECORDED_PERIOD:
            return
        recorded = min(self.stamped.values())
        if recorded > self.recorded_ns:
            self.recorded_ns, self.recorded_sent = recorded, now
            msg = Header(frame_id='setpoints, joint_states, odom')
            msg.stamp.sec, msg.stamp.nanosec = divmod(recorded, 1_000_000_000)
            self.recorded_pub.publish(msg)

    def _write(self, topic: str, data: bytes, info) -> None:
        if self.faults.deaf() or self.faults.drop(topic):
            return
        self.faults.stall()
        clock = self.get_clock()
        received_ns = info.get('received_timestamp') or time.time_ns()
        stamp = clock.now().nanoseconds if clock.ros_time_is_active else received_ns
        # how long it waited for us counts against the flush interval
        received = time.monotonic() - max(0, time.time_ns() - received_ns) / 1e9
        try:
            if topic in self.undeclared:
                self._declare(topic)
            self.writer.write(topic, stamp, data, received)
        except (BagError, OSError) as error:
            self.write_errors += 1
            self.get_logger().error(f'cannot write {topic}: {error}',
                                    throttle_duration_sec=5.0)
            return
        track = self.tracks.get(topic)
        if track is not None:
            stamp = header_stamp_ns(data)
            # `~/recorded` only moves on: a repeat must not take it back
            self.stamped[topic] = max(self.stamped[topic], stamp)
            track.feed(stamp)
        elif topic == self.gait_topic:
            self.timeline.add_gait_json(completeness.cdr_string(data))

    def _on_lost(self, topic: str, event) -> None:
        self.lost += event.total_count_change
        self.lost_by_topic[topic] = self.lost_by_topic.get(topic, 0) + event.total_count_change
        self.get_logger().warning(f'{event.total_count_change} message(s) lost on {topic}',
                                  throttle_duration_sec=5.0)

    def _tick(self) -> None:
        self._publish_recorded(force=True)
        try:
            self.writer.tick()
        except (BagError, OSError) as error:
            self.write_errors += 1
            self.get_logger().error(f'cannot flush the bag: {error}', throttle_duration_sec=5.0)

    def missing(self) -> int:
        """Count the scheduled samples of the stamped streams missing from the bag so far."""
        return sum(t.missing for t in self.tracks.values())

    def complete(self) -> str:
        """Say whether the bag holds every scheduled sample so far: true, false, unknown."""
        if not self.timeline:
            return 'unknown'  # no schedule: no stamp is known to be due
        short = any(t.missing or t.unexpected for t in self.tracks.values())
        return 'false' if short else 'true'

    def _unjudged(self) -> bool:
        """Tell whether the bag cannot be judged and should be: stamped, or long, unscheduled."""
        if self.timeline:
            return False
        stamped = any(t.received or t.pending for t in self.tracks.values())
        return stamped or time.monotonic() - self.started_at > SCHEDULE_GRACE

    def publish_health(self) -> None:
        """Publish messages written, drops, missing samples, completeness, hearing."""
        missing = self.missing()
        drops = self.lost + self.write_errors + missing
        unjudged = self._unjudged()
        deaf = self.hearing.state in (hearing.HEALING, hearing.NOT_HEALED)
        level = (ERROR if self.hearing.state == hearing.NOT_HEALED else
                 WARN if drops or self.skipped or unjudged or deaf else OK)
        message = f'recording to {self.bag}' + (f', {drops} dropped' if drops else '')
        if missing:
            message += f' ({missing} scheduled samples missing)'
        notes = [self.hearing.text()]
        if unjudged:
            notes.append(f'no schedule known (no {self.gait_topic}): completeness unknown')
        message += ''.join(f'; {note}' for note in notes if note)
        gaps = [f'{t.name} {t.first_gap.text()}' for t in self.tracks.values() if t.first_gap]
        values = {
            'bag': str(self.bag), 'storage': self.writer.storage,
            'messages': self.writer.messages, 'bytes': self.writer.bytes,
            'topics': len(self.recording), 'skipped_topics': len(self.skipped),
            'drops': drops, 'lost': self.lost, 'write_errors': self.write_errors,
            'missing': missing,
            **{f'{t.name}_missing': t.missing for t in self.tracks.values()},
            **{f'{t.name}_recorded': t.received for t in self.tracks.values()},
            'first_gap': gaps[0] if gaps else '',
            'lost_topics': ' '.join(f'{k}={v}' for k, v in sorted(self.lost_by_topic.items())),
            'splits': len(self.writer.splits), 'unsplit_messages': self.writer.open_messages,
            'matched_topics': ' '.join(sorted(t for t, n in self.matched.items() if n)),
            'complete': self.complete(), **self.hearing.values(),
        }
        self.health.publish(level, message, values, hardware_id=str(self.bag))

    def wind_down(self, executor: Executor) -> None:
        """
        Take what the readers still hold, until they stay empty for QUIET seconds.

        Each reader is drained directly: one executor turn may run a timer instead of a
        subscription, and a loop that stopped at the first turn without a message would
        leave samples in the readers (and lose them).
        """
        deadline = time.monotonic() + DRAIN_LIMIT
        quiet_since = time.monotonic()
        while time.monotonic() < deadline and self.context.ok():
            taken = sum(drain(subscription, functools.partial(self._write, topic))
                        for topic, subscription in list(self.recording.items()))
            now = time.monotonic()
            if taken:
                quiet_since = now
            elif now - quiet_since >= QUIET:
                break
            executor.spin_once(timeout_sec=0.02)

    def shutdown(self) -> None:
        """Close the bag before the node is destroyed."""
        self.close()

    def close(self) -> Path:
        """Close the bag (metadata.yaml over every split); idempotent."""
        for topic, (msgtype, qos) in list(self.undeclared.items()):
            self.writer.add_topic(topic, msgtype, [bag_ros.qos_to_rosbags(qos)])  # silent
        self.undeclared.clear()
        verdict = completeness.conclude(self.timeline, self.tracks, through_end=False,
                                        gait_topic=self.gait_topic)
        heard = self.hearing.verdict()
        self.writer.custom_data.update({
            'recorder_complete': verdict.complete_text(),
            'recorder_missing': verdict.missing, 'recorder_lost': self.lost,
            'recorder_hearing': heard})
        path = self.writer.close()
        self._say('info', f'bag closed: {self.bag} ({self.writer.messages} messages, '
                          f'{len(self.writer.topics)} topics)')
        if not verdict.gait:
            self._say('warn', f'no schedule heard (no {self.gait_topic}): completeness unknown')
        for track in self.tracks.values():
            self._say('info' if not track.missing else 'error', f'recorded {track.line()}')
        if heard != 'ok':
            self._say('error' if heard == 'deaf' else 'warn',
                      f'hearing: {self.hearing.text() or heard} (longest spell without '
                      f'anything from live peers {self.hearing.deaf_seconds:.1f} s)')
        if self.lost:
            # a keep-last writer of another topic (markers: depth 10) overwrites what a
            # lagging reader has not taken yet: a gap in that topic, not in a stamped stream
            streams = any(topic in self.tracks for topic in self.lost_by_topic)
            self._say('error' if streams else 'warn',
                      f'{self.lost} sample(s) reported lost by DDS: '
                      + ', '.join(f'{k} {v}' for k, v in sorted(self.lost_by_topic.items())))
        return path

    def _say(self, level: str, text: str) -> None:
        if self.context.ok():
            # rclpy ties a severity to its call site: one call per severity
            if level == 'error':
                self.get_logger().error(text)
            elif level == 'warn':
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)
        else:
            # After SIGINT/SIGTERM the context is shut down and /rosout is gone.
            print(f'[{level.upper()}] [{self.get_logger().name}]: {text}', file=sys.stderr,
                  flush=True)


def choose_qos(publishers: Iterable[TopicEndpointInfo]) -> QoSProfile:
    """
    Choose the QoS to subscribe with from what the publishers offer (ros2cli's choose_qos).

    Reliable if every publisher is reliable, transient local if every one is; deep, so a
    stalled writer does not lose messages.
    """
    reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                  for p in publishers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=1000 if reliable else 100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def main(args: Optional[List[str]] = None) -> int:
    """Run the recorder until SIGINT or SIGTERM, then drain its readers and close the bag."""
    return spin_node(Recorder, args=args)


if __name__ == '__main__':
    sys.exit(main())
