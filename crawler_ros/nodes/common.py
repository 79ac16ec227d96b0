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

"""What every crawler node shares: parameters from the core's schema, QoS, main()."""

import functools
import gc
import json
import math
import os
import signal
import time

from crawler_ros import dds
from crawler_ros.core import params as schema
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import (InvalidHandle, InvalidParameterTypeException,
                              InvalidParameterValueException)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Empty

# Setpoints must never be lost: reliable, deep enough to ride out a stalled reader, and
# transient local so a reader matched a moment late (the recorder) still gets them all.
SETPOINT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
# What a reader takes from a stream it must not replay after a restart (the simulator).
LIVE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                      reliability=ReliabilityPolicy.RELIABLE)
# Descriptions (the gait, the parameters in force) are latched for late joiners.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Odometry feeds the estimator's cycle accounting: like the setpoints, so a late or
# restarted estimator resynchronises from the history.
STATE_QOS = SETPOINT_QOS
# /clock as rclpy's time source subscribes to it (reliable, volatile); deep on the writer's
# side so a recorder that lags a fast-mode window behind still gets every tick.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                       reliability=ReliabilityPolicy.RELIABLE)
# Progress is one message per cycle and must reach late readers such as `crawler run`.
PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _reason(error) -> str:
    """Keep the useful part of rclpy's message (it repeats the name and the value)."""
    text = str(error)
    if 'Reason: ' in text:
        text = text.split('Reason: ', 1)[1]
    return text.rsplit(': ', 1)[0] if text.count(': ') else text


def descriptor(spec: schema.Spec) -> ParameterDescriptor:
    """Describe a parameter: the spec's description and (closed) range."""
    text = spec.description
    if spec.choices:
        text += f' (one of {", ".join(spec.choices)})'
    desc = ParameterDescriptor(description=text, read_only=spec.read_only)
    if isinstance(spec.default, bool):
        return desc
    if isinstance(spec.default, float) and spec.low is not None:
        high = spec.high if spec.high is not None else math.inf
        desc.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                        to_value=high)]
    elif isinstance(spec.default, int) and spec.low is not None:
        desc.integer_range = [IntegerRange(from_value=int(spec.low),
                                           to_value=int(spec.high), step=1)]
    return desc


class ParameterMixin:
    """
    Declares the schema's parameters with `prefixes` and validates every change.

    A change is checked value by value (types, ranges) and then as a whole (the
    stroke and friction must build); a rejected change keeps the old values and
    returns the reason. `on_parameters_applied` runs after an accepted change.
    """

    def declare_crawler_parameters(self, prefixes):
        self._crawler_names = [n for n in schema.SPECS if n.split('.')[0] in prefixes]
        for name in self._crawler_names:
            spec = schema.SPECS[name]
            try:
                self.declare_parameter(name, spec.default, descriptor(spec))
            except (InvalidParameterTypeException, InvalidParameterValueException) as error:
                raise SystemExit(f'{self.get_name()}: invalid parameter {name}: '
                                 f'{_reason(error)}') from None
        current = self.crawler_params()
        try:
            self.check_params(current)
        except schema.ParamError as error:
            raise SystemExit(f'{self.get_name()}: invalid parameters: {error}')
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._applied)

    def crawler_params(self) -> dict:
        values = dict(schema.DEFAULTS)
        for name in self._crawler_names:
            value = self.get_parameter(name).value
            values[name] = list(value) if isinstance(value, (list, tuple)) or (
                hasattr(value, 'tolist')) else value
        return values

    def check_params(self, params: dict):
        """Cross-field checks for this node (default: stroke and friction build)."""
        schema.resolve({k: params[k] for k in self._crawler_names})

    def _validate(self, parameters):
        proposed = self.crawler_params()
        try:
            for parameter in parameters:
                if parameter.name in proposed:
                    value = parameter.value
                    if hasattr(value, 'tolist'):
                        value = value.tolist()
                    proposed[parameter.name] = schema.check_value(parameter.name, value)
            self.check_params(proposed)
        except schema.ParamError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _applied(self, parameters):
        if any(p.name in self._crawler_names for p in parameters):
            self.on_parameters_applied(self.crawler_params())

    def on_parameters_applied(self, params: dict):
        pass


# At most this many messages taken in one go from one reader: the other readers and the
# timers get their turn at least this often.
DRAIN_BATCH = 500


def drain(subscription, handle, limit: int = DRAIN_BATCH) -> int:
    """
    Take what `subscription` holds now and pass each (message, info) to `handle`.

    The executor takes one message per wait; a burst then costs a wait-set round trip
    per message (about 1 ms in rclpy). Called from the subscription's own callback,
    this takes the rest of the burst straight from the reader. Returns the count.
    """
    count = 0
    try:
        with subscription.handle:
            while count < limit:
                taken = subscription.handle.take_message(subscription.msg_type,
                                                         subscription.raw)
                if taken is None:
                    break
                handle(*taken)
                count += 1
    except InvalidHandle:
        pass  # destroyed under us: nothing left to take
    return count


def steady_timer(node, period: float, callback):
    """Create a timer on the steady clock: it fires with sim time too, before any /clock."""
    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


class HistoryReader:
    """
    A transient-local reader of a stream, and a volatile one once a source needs it.

    Transient local gets what a publisher of ours sent before the match; a source that
    offers only volatile durability (`ros2 topic pub`, a robot's driver) would not match
    it, so a volatile reader is added as soon as one appears. A message may then arrive
    twice: the callers ignore exact repeats. `raw`: the callback gets the CDR bytes.
    """

    def __init__(self, node, msg_type, topic: str, callback, qos=None, raw=False):
        self.node, self.msg_type, self.callback, self.raw = node, msg_type, callback, raw
        self.readers = []
        self._subscribe(topic, qos or SETPOINT_QOS)
        self.timer = steady_timer(node, 0.2, self._check)

    def _subscribe(self, topic: str, qos):
        index = len(self.readers)
        self.readers.append(self.node.create_subscription(
            self.msg_type, topic, lambda msg: self._on_message(index, msg), qos,
            raw=self.raw))

    def _on_message(self, index: int, msg):
        self.callback(msg)
        drain(self.readers[index], lambda taken, info: self.callback(taken))

    def _check(self):
        offers = self.node.get_publishers_info_by_topic(self.readers[0].topic_name)
        if any(o.qos_profile.durability == DurabilityPolicy.VOLATILE for o in offers):
            self._subscribe(self.readers[0].topic_name, LIVE_QOS)
            self.node.destroy_timer(self.timer)


# A stream that should flow and is quiet this long [s] is reported.
SILENCE = 2.0


def gait_end_ns(gait: dict):
    """Return the stamp of a gait description's last setpoint, None if it runs on."""
    cycles = gait.get('cycles') or 0
    if not cycles:
        return None
    return gait['start_ns'] + (cycles - gait['first_cycle']) * gait['schedule']['period_ns']


def silence(last_at, last_stamp_ns, end_ns):
    """Seconds without a message on a stream that should flow, or 0.0."""
    if last_at is None or (end_ns is not None and last_stamp_ns is not None
                           and last_stamp_ns >= end_ns):
        return 0.0
    quiet = time.monotonic() - last_at
    return quiet if quiet > SILENCE else 0.0


# Liveness (docs/interfaces.md): every node offers `~/_alive`, a data-free heartbeat whose
# writer has an AUTOMATIC liveliness lease and a deadline; a peer's reader requests the
# same, so DDS itself reports a process that vanished or stopped (SIGSTOP: the lease) and a
# node whose executor is stuck (the deadline), in about LEASE seconds, not the ~20 s
# participant lease the graph goes by. The data topics keep their QoS: a source without
# a lease (`ros2 topic pub`, a robot's driver) still matches them.
LEASE = 2.0  # [s]
HEARTBEAT = 0.5  # [s] between heartbeats, well inside the deadline
ALIVE_TOPIC = '~/_alive'
ALIVE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE,
                       liveliness=LivelinessPolicy.AUTOMATIC,
                       liveliness_lease_duration=Duration(seconds=LEASE),
                       deadline=Duration(seconds=LEASE))


def heartbeat(node):
    """Offer the node's `~/_alive`: a liveliness lease and a deadline its peers watch."""
    publisher = node.create_publisher(Empty, ALIVE_TOPIC, ALIVE_QOS)
    return steady_timer(node, HEARTBEAT, lambda: publisher.publish(Empty()))


class PeerWatch:
    """
    The crawler's peer nodes in our namespace, by their heartbeats' QoS events.

    A peer is gone once its liveliness was lost (killed, stopped) or its writer unmatched,
    or once its writer matched and asserted no liveliness within a lease: a peer killed
    soon after we started (its first assertion can come a second or more after the match,
    more after a restart) was never alive to us, and would otherwise never be reported.
    It is silent while its heartbeat misses the deadline (alive, but its executor stuck);
    a restarted peer is alive again at its first liveliness assertion.
    """

    def __init__(self, node, peers):
        self.node, self.peers = node, tuple(peers)
        namespace = node.get_namespace().rstrip('/')
        self.names = {peer: f'{namespace}/{peer}' for peer in self.peers}
        self.alive = dict.fromkeys(self.peers, 0)   # writers alive now
        self.seen = set()                            # asserted liveliness once
        self.matched_at = {}                         # peer -> monotonic time of its match
        self.missed_at = {}                          # peer -> monotonic time of a miss
        self.readers = [node.create_subscription(
            Empty, f'{self.names[peer]}/_alive', lambda msg: None, ALIVE_QOS,
            event_callbacks=SubscriptionEventCallbacks(
                liveliness=functools.partial(self._on_liveliness, peer),
                deadline=functools.partial(self._on_deadline, peer),
                matched=functools.partial(self._on_matched, peer)))
            for peer in self.peers]

    def _on_liveliness(self, peer, event):
        self.alive[peer] = event.alive_count
        if event.alive_count:
            self.seen.add(peer)
            self.missed_at.pop(peer, None)

    def _on_deadline(self, peer, event):
        self.missed_at[peer] = time.monotonic()

    def _on_matched(self, peer, event):
        if event.current_count == 0:
            self.alive[peer] = 0
        elif event.current_count_change > 0:
            self.matched_at[peer] = time.monotonic()

    def gone(self) -> list:
        """Return the peers known (seen, or matched a lease ago) and not alive now, by name."""
        known_since = time.monotonic() - LEASE
        return [self.names[p] for p in self.peers if not self.alive[p]
                and (p in self.seen or self.matched_at.get(p, math.inf) < known_since)]

    def silent(self) -> list:
        """Return the peers alive whose heartbeat missed its deadline within a lease."""
        now = time.monotonic()
        return [self.names[p] for p in self.peers if self.alive[p]
                and now - self.missed_at.get(p, -math.inf) < LEASE]


OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def status(name: str, level: bytes, message: str, values: dict) -> DiagnosticStatus:
    """Make a DiagnosticStatus with values as decimal strings (repr precision)."""
    return DiagnosticStatus(
        level=level, name=name, message=message,
        values=[KeyValue(key=k, value=v if isinstance(v, str) else repr(v))
                for k, v in values.items()])


def diagnostic_array(stamp, statuses) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = list(statuses)
    return msg


def to_json(value) -> str:
    return json.dumps(value, sort_keys=True)


class StopRequest:
    """
    SIGINT and SIGTERM set a flag; the spin loop then ends and the node winds down.

    rclpy's own handlers shut the context down at once, which drops what is still queued
    or unacknowledged (the recorder's readers, the last progress of a run); ours let the
    node finish: wait for its reliable messages to be acknowledged, drain, close.
    """

    def __init__(self):
        self.requested = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._request)

    def _request(self, signum, frame):
        self.requested = True


def make_executor(node):
    """
    Return the node's executor: the SingleThreadedExecutor, or an experiment's.

    CRAWLER_EXECUTOR=events (an experiment, off by default) puts the real-time path (the
    gait generator and the simulator in real time: `events_executor`) on rclpy's
    EventsExecutor (rclpy.experimental, C++): a message or a timer without a wait set
    rebuilt, about 30 % less CPU and half the wake-up delay at 1 kHz. It is not the
    default: under it test_faults failed 3 of 5 (peers killed not reported gone by the
    simulator and the gait generator; docs/benchmarks.md).
    """
    if getattr(node, 'events_executor', False) and os.environ.get('CRAWLER_EXECUTOR') == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=node.context)
    return SingleThreadedExecutor(context=node.context)


class CollectorPauses:
    """The garbage collector's pauses in this process, by gc.callbacks: one per process."""

    _instance = None

    def __init__(self):
        self.collections = self.full = 0
        self.longest_ms = 0.0
        self._started = None
        gc.callbacks.append(self._on_phase)

    @classmethod
    def watch(cls) -> 'CollectorPauses':
        if cls._instance is None:
            cls._instance = cls()
        return cls._instance

    def _on_phase(self, phase, info):
        if phase == 'start':
            self._started = time.perf_counter()
        elif self._started is not None:
            self.collections += 1
            self.full += info['generation'] == 2
            self.longest_ms = max(self.longest_ms, 1e3 * (time.perf_counter() - self._started))

    def values(self) -> dict:
        """`gc_collections`, `gc_full` (of the oldest generation), `gc_longest_ms`."""
        return {'gc_collections': self.collections, 'gc_full': self.full,
                'gc_longest_ms': round(self.longest_ms, 3)}


def spin_until_stopped(node, stop: StopRequest):
    """Spin until a stop is requested or the context ends."""
    executor = make_executor(node)
    executor.add_node(node)
    # a node that need not answer at once lets messages gather between its wake-ups: one
    # executor round trip then takes a batch (drain) instead of a message
    batch = getattr(node, 'batch_pause', 0.0)
    # a full garbage collection traverses every object: about 120 000 in the simulator
    # once started (numba, rclpy, numpy), 32 to 43 ms. The steady loop of the real-time
    # nodes triggers none (0 in 60 s at 1 kHz: they free what they allocate), but a node
    # that grows (history, a new gait) would stall that long; what exists now lives as
    # long as the node, and frozen it is never traversed again
    gc.collect()
    gc.freeze()
    CollectorPauses.watch()    # the pauses from here on (diagnostics `gc_*`)
    try:
        while not stop.requested and node.context.ok():
            executor.spin_once(timeout_sec=0.1)
            if batch:
                time.sleep(batch)
        node.wind_down(executor)
    finally:
        executor.remove_node(node)
        executor.shutdown()


class GracefulNode:
    """Mixin: after a stop, wait (bounded) until reliable readers have what we published."""

    ACK_TIMEOUT = Duration(seconds=8.0)  # a lagging recorder must get the tail of a fast run

    def wind_down(self, executor):
        for publisher in self.publishers:
            if publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                if not publisher.wait_for_all_acked(self.ACK_TIMEOUT):
                    # a reader still waits for repairs that this exit takes with it
                    print(f'[WARN] [{self.get_name()}]: {publisher.topic_name}: not every '
                          f'sample acknowledged after {self.ACK_TIMEOUT.nanoseconds / 1e9} s; '
                          'a reader may miss the last ones', flush=True)

    def shutdown(self):
        pass


def spin_node(node_class, args=None, **kwargs):
    """Run a node: SIGINT and SIGTERM end it cleanly, without a traceback."""
    dds.use_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest()
    node = None
    try:
        node = node_class(**kwargs)
        spin_until_stopped(node, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemExit as error:
        # a start-up error, or a refusal (a second /clock source): one line, exit 2
        if isinstance(error.code, str):
            print(error.code, flush=True)
            return 2
        raise
    finally:
        if node is not None:
            node.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
