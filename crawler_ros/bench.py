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
`crawler bench`: how fast the exact core, the batch API and the running system are.

Every figure is a median over repeats, on fixed pseudo-random inputs (seed 0):

- balance: one force balance (solve_velocity) at N = 1 .. 10^4, random lengths and rates,
  30 % rigid segments, a Bingham law (every branch of the law in play) [us];
- cycles: one full cycle of each stroke family at the default 200 setpoints/s, through the
  path `crawler simulate` takes (Schedule, then its intervals in one batch.step call; the
  simulator node calls integrate_interval, the same kernel, per setpoint) and through
  batch_cycle_displacements, with the error against the paper's closed form
  (theory.predict) beside the time;
- batch: B crawlers of N = 10 (peristaltic waves at random phases, random laws) stepped
  one 5 ms interval in one call of batch.step [segment-steps/s];
- system (skipped by --quick): the four nodes in fast mode end to end (setpoints/s and the
  count lost, from the bag), and the real-time latency from setpoint stamp to odometry
  receive at 200 Hz and 1 kHz (p50, p99);
- recorder: BagWriter fed directly, and (not --quick) the recorder node fed by a
  publisher: sustained messages/s and bytes/s, and the messages that did not reach the bag;
- sweep (skipped by --quick): `crawler sweep` on LocalClusters of 1 and 2 worker
  processes, the overhead per task, the store's writes, a projection for 100 nodes
  (crawler_ros/sweep/measure.py);
- design (skipped by --quick; alone with --design): `crawler design --objective speed` over
  every family at N = 4, 10 and 100 on a Bingham law [s, evaluations/s], and the designer's
  evaluations per second of one loop population (docs/design.md).

speed_up: each core figure against the numpy code the compiled kernel replaced (its
figures recorded in NUMPY_BASELINE before it was deleted).

--json prints the same figures under stable keys; docs/benchmarks.md keeps a full run.
"""

import json
import math
import os
import platform
import statistics
import subprocess
import tempfile
import time
from typing import Any, Callable, Dict, List, Tuple

from crawler_ros import harness
from crawler_ros.bag.completeness import header_stamp_ns
from crawler_ros.core import params as schema
from crawler_ros.core import theory
from crawler_ros.core.arrays import FloatArray
from crawler_ros.core.balance import solve_velocity
from crawler_ros.core.batch import step, threads as batch_threads
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import batch_cycle_displacements, interval_displacements, Schedule
from crawler_ros.core.strokes import composite_stride, SquareWave, Stroke
import numpy as np

BINGHAM = Friction(1.0, 0.5, 2.0, 0.7)
# sliding square wave of Table 2 (tau_+ = 0, (4.22)): its N = 1000 body is within 0.1 %
WAVE_LAW = Friction(0.5, 0.0, 1.0, 2.0)
WAVE = {'epsilon': 0.5, 'width': 0.25, 'speed': 1.0}
TARGETS = {'balance_10_us': 2.0, 'balance_10000_us': 100.0, 'breathing_ms': 0.05,
           'breathing_error': 1e-9, 'square_wave_1000_ms': 20.0,
           'square_wave_1000_error': 1e-3, 'batch_10000_segment_steps_per_s': 5e7,
           'fast_setpoints_per_s': 5000.0, 'fast_lost_in_bag': 0, 'latency_1000_p99_ms': 3.0,
           'latency_1000_max_ms': 20.0, 'latency_1000_lost': 0, 'sweep_scaling_2_over_1': 1.8,
           'design_10_s': 10.0, 'design_100_s': 60.0}
LATENCY_SECONDS = 10.0  # a real-time run of the latency bench (issue 13: five of 10 s at 1 kHz)


# The numpy core that kernel.py replaced (commit a6cbcd5), measured by `crawler bench --json`
# on this machine on 2026-12-14, under the same kind of load, just before it was deleted.
NUMPY_BASELINE = {
    'balance_us': {'1': 0.92, '10': 15.73, '100': 75.1, '1000': 109.77, '10000': 393.56},
    'cycles_ms': {'breathing_1': 0.378, 'constant_length': 6.843, 'composite_stride': 5.544,
                  'square_wave_100': 15.938, 'square_wave_1000': 89.915},
    'batch_segment_steps_per_s': {'1': 25323, '100': 1593175, '10000': 3893794},
}


def baseline_ratios(figures: dict) -> dict:
    """Speed-up of every core figure over the numpy code it replaced (> 1: faster now)."""
    old = NUMPY_BASELINE
    balance = {n: round(old['balance_us'][n] / us, 2)
               for n, us in figures['balance']['us'].items()}
    cycles = {key: round(old['cycles_ms'][key] / row['ms'], 2)
              for key, row in figures['cycles'].items()}
    batch = {b: round(rate / old['batch_segment_steps_per_s'][b], 2)
             for b, rate in figures['batch']['segment_steps_per_s'].items()}
    return {'numpy_figures': old, 'balance': balance, 'cycles': cycles, 'batch': batch}


def run(quick: bool = False) -> dict:
    """Measure everything; the figures as one JSON-ready dict."""
    figures = {'machine': machine(), 'quick': quick,
               'balance': bench_balance(quick), 'cycles': bench_cycles(quick),
               'batch': bench_batch(quick)}
    if quick:
        figures['system'] = {'skipped': 'quick'}
    else:
        figures['system'] = {'fast': _guarded(bench_fast_mode),
                             'latency': {str(rate): _guarded(bench_latency, rate, repeats)
                                         for rate, repeats in ((200, 3), (1000, 5))}}
    figures['sweep'] = {'skipped': 'quick'} if quick else _guarded(_sweep_figures)
    figures['recorder'] = {'writer': _guarded(bench_writer, quick),
                           'node': ({'skipped': 'quick'} if quick
                                    else _guarded(bench_recorder_node))}
    figures['design'] = {'skipped': 'quick'} if quick else _guarded(bench_design)
    figures['targets'] = targets(figures)
    figures['speed_up'] = baseline_ratios(figures)
    figures['machine']['reference_ms'] = [figures['machine']['reference_ms'][0],
                                          reference_ms()]
    return figures


def _sweep_figures() -> dict:
    from crawler_ros.sweep import measure
    return measure.run()


def _guarded(function, *args):
    try:
        return function(*args)
    except Exception as error:  # noqa: B902 - a failed figure is reported, not fatal
        return {'error': f'{type(error).__name__}: {error}'}


def machine() -> dict:
    """CPU model, cores, Python and numpy: what the figures were taken on."""
    model = platform.processor() or platform.machine()
    try:
        lscpu = subprocess.run(['lscpu'], capture_output=True, text=True, timeout=10).stdout
        for line in lscpu.splitlines():
            if line.startswith('Model name:'):
                model = line.split(':', 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return {'cpu': model, 'cores': os.cpu_count(), 'python': platform.python_version(),
            'numpy': np.__version__, 'system': f'{platform.system()} {platform.release()}',
            'load_average': [round(x, 2) for x in os.getloadavg()],
            'reference_ms': [reference_ms()]}


def reference_ms() -> float:
    """
    Time a fixed pure-Python loop [ms], the least of five: the host's speed now.

    Taken before and after the figures (`machine.reference_ms`): a shared virtual machine's
    speed moves by tens of percent within minutes, and the same kernel's figures with it.
    """
    best = math.inf
    for _ in range(5):
        began = time.perf_counter()
        total = 0
        for i in range(200_000):
            total += i * i
        best = min(best, time.perf_counter() - began)
    return round(1e3 * best, 3)


def _median_time(function, repeats: int, inner: int = 1) -> float:
    """Median over `repeats` of the time per call [s], each timing `inner` calls."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            function()
        times.append((time.perf_counter() - start) / inner)
    return statistics.median(times)


# ----------------------------------------------------------------------------------------
# The core
# ----------------------------------------------------------------------------------------


def random_body(rng: np.random.Generator, segments: int) -> Tuple[FloatArray, FloatArray]:
    """Return random lengths [m] and rates [m/s] of a body, 30 % of its segments rigid."""
    lengths = rng.uniform(0.1, 1.0, segments)
    rates = rng.normal(size=segments) * (rng.uniform(size=segments) < 0.7)
    return lengths, rates


def bench_balance(quick: bool) -> dict:
    """One force balance at N = 1 .. 10^4 [us]."""
    rng = np.random.default_rng(0)
    out = {}
    for segments in (1, 10, 100, 1000, 10000):
        bodies = [random_body(rng, segments) for _ in range(8)]
        inner = 1 if segments >= 1000 else 20
        repeats = 3 if quick else (15 if segments >= 1000 else 40)
        times = [_median_time(lambda b=b: solve_velocity(b[0], b[1], BINGHAM),
                              repeats, inner) for b in bodies]
        out[str(segments)] = round(1e6 * statistics.median(times), 2)
    return {'law': BINGHAM.as_dict(), 'us': out}


def cycle_cases() -> List[Tuple[str, Stroke, Friction]]:
    """(key, stroke, friction): the stroke families at the defaults of config/crawler.yaml."""
    defaults = schema.resolve({})
    friction = schema.build_friction(defaults)
    breathing = schema.build_stroke(defaults)
    constant = schema.build_stroke(schema.resolve({'gait.type': 'constant_length',
                                                   'body.segments': 2}))
    stride = composite_stride(defaults['gait.stride_delta'], defaults['gait.stride_lambda'],
                              defaults['gait.stride_h'], defaults['gait.period'])
    waves = [(f'square_wave_{n}', SquareWave(1.0, WAVE['epsilon'], WAVE['width'],
                                             WAVE['speed'], n), WAVE_LAW) for n in (100, 1000)]
    return [('breathing_1', breathing, friction), ('constant_length', constant, friction),
            ('composite_stride', stride, friction)] + waves


def bench_cycles(quick: bool) -> dict:
    """One full cycle of each stroke family, timed, beside the paper's closed form."""
    rate = schema.resolve({})['gait.rate']
    out = {}
    for key, stroke, friction in cycle_cases():
        schedule = Schedule.of(stroke, rate)
        big = stroke.n_segments >= 1000
        repeats = 1 if quick or big else 7
        steps = interval_displacements(schedule, friction)
        seconds = _median_time(lambda: interval_displacements(schedule, friction), repeats)
        batch_seconds = _median_time(
            lambda: batch_cycle_displacements([stroke], friction, rate), repeats)
        batch = float(batch_cycle_displacements([stroke], friction, rate)[0])
        displacement = float(np.cumsum(steps)[-1])
        prediction = theory.predict(stroke, friction)
        predicted = prediction.displacement
        error = (None if predicted is None else
                 abs(displacement - predicted) / max(abs(predicted), 1e-300))
        out[key] = {'segments': stroke.n_segments, 'intervals': schedule.samples,
                    'law': friction.as_dict(), 'ms': round(1e3 * seconds, 3),
                    'batch_ms': round(1e3 * batch_seconds, 3),
                    'displacement': displacement, 'predicted': predicted,
                    'equation': prediction.equation, 'rel_error': error,
                    'batch_vs_simulate': abs(batch - displacement) / max(abs(displacement),
                                                                         1e-300)}
    return out


def peristaltic_states(rng: np.random.Generator, crawlers: int, segments: int,
                       dt: float) -> Tuple[FloatArray, FloatArray]:
    """Lengths [m] of `crawlers` peristaltic waves at random phases, now and dt [s] later."""
    eps = rng.uniform(0.05, 0.5, crawlers) * rng.choice([-1.0, 1.0], crawlers)
    wavelength = rng.uniform(0.3, 2.0, crawlers)
    speed = rng.uniform(0.2, 2.0, crawlers)
    phase = rng.uniform(0.0, 10.0, crawlers)
    middles = (np.arange(segments) + 0.5) / segments

    def lengths(t: FloatArray) -> FloatArray:
        """Return each crawler's segment lengths [m] at its time t [s], (crawlers, N)."""
        argument = np.pi * (speed[:, None] * t[:, None] - middles) / wavelength[:, None]
        return (1.0 + eps[:, None] * np.sin(argument) ** 2) / segments
    return lengths(phase), lengths(phase + dt)


def bench_batch(quick: bool) -> dict:
    """
    B crawlers of N = 10 stepped one interval in one call [segment-steps/s].

    With the threads batch.step uses (CRAWLER_THREADS, else every usable core), and at
    B = 10^4 also on one thread, the kernel's own speed.
    """
    rng = np.random.default_rng(0)
    segments, dt = 10, 0.005
    out, ms = {}, {}
    for crawlers in (1, 100, 10000):
        start, end = peristaltic_states(rng, crawlers, segments, dt)
        laws = rng.uniform(0.0, 2.0, (crawlers, 4))
        durations = np.full(crawlers, dt)
        # 21 calls of about 2 ms at B = 10^4: this host's speed moves from second to second
        repeats = 2 if quick else (21 if crawlers == 10000 else 30)
        seconds = _median_time(lambda: step(start, end, durations, laws), repeats)
        out[str(crawlers)] = round(crawlers * segments / seconds)
        ms[str(crawlers)] = round(1e3 * seconds, 3)
    threads = batch_threads()
    saved = os.environ.get('CRAWLER_THREADS')
    os.environ['CRAWLER_THREADS'] = '1'
    try:
        seconds = _median_time(lambda: step(start, end, durations, laws), repeats)
    finally:
        if saved is None:
            del os.environ['CRAWLER_THREADS']
        else:
            os.environ['CRAWLER_THREADS'] = saved
    return {'segments': segments, 'stroke': 'peristaltic wave, 5 ms step, random laws',
            'threads': threads, 'segment_steps_per_s': out, 'ms': ms,
            'one_thread_10000_segment_steps_per_s': round(10000 * segments / seconds)}


# ----------------------------------------------------------------------------------------
# The system: processes, as `crawler run` starts them
# ----------------------------------------------------------------------------------------


def _crawler_env() -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    return env


def _fast_run(cycles: int, rate: float, work: str, run: int) -> dict:
    """
    One `crawler run --fast`; the cycles' arrival times on /crawler/progress, here.

    The rate is taken between the first and the last cycle reported, so the start-up and
    the shut-down of the processes stay out of it.
    """
    from crawler_ros import bag
    path = os.path.join(work, f'bag-{run}')
    command = [harness.executable('crawler'), 'run', '--fast', '--json', '--cycles',
               str(cycles), '--bag', path, '--set', f'gait.rate={rate!r}']
    listener = harness.Listener('crawler_bench')
    listener.watch_progress()
    processes = harness.Harness(work, _crawler_env(), listener)
    name = f'crawler-run-{run}'
    try:
        process = processes.start(name, command, output=True)
        processes.wait(lambda: process.poll() is not None, 120.0, 'crawler run to end',
                       ignore=[name])
    finally:
        processes.close()
    code, out = process.returncode, processes.output(name)
    if code != 0:
        with open(process.log_path) as log:
            last = log.read().strip().splitlines()[-1:]
        raise RuntimeError(f'crawler run exited {code}: {last}')
    arrivals = {}
    for moment, _, result in listener.progress:
        arrivals.setdefault(result.cycle, moment)
    rows = json.loads(out)['cycles']
    topic = bag.summary(path).topic('/crawler/setpoints')
    stroke = schema.build_stroke(schema.resolve({'gait.rate': rate}))
    samples = Schedule.of(stroke, rate).samples
    expected = cycles * samples + 1   # setpoints 0 .. cycles * n: the last closes the last
    first, last = min(arrivals), max(arrivals)
    per_s = (last - first) * samples / max(arrivals[last] - arrivals[first], 1e-9)
    return {'setpoints_per_s': per_s, 'in_bag': topic.count if topic else 0,
            'expected': expected, 'cycles': len(rows),
            'rel_error': max((abs(r['rel_error']) for r in rows
                              if r['rel_error'] is not None), default=None)}


def bench_fast_mode() -> dict:
    """
    Run the four nodes in fast (sim-time) mode, end to end, recording; count from the bag.

    The default breather at 2000 setpoints/s for 20 cycles, three times; the rate is the
    median, each taken between the first and the last cycle reported. `crawler run`
    returns once the estimator has reported every cycle, so every setpoint was integrated
    (the cycles' error against (3.15) shows none was lost on the way); the bag's count
    shows what the recorder kept of them.
    """
    rate, cycles = 2000.0, 20
    with tempfile.TemporaryDirectory(prefix='crawler-bench-') as work:
        runs = [_fast_run(cycles, rate, work, k) for k in range(3)]
    rates = sorted(r['setpoints_per_s'] for r in runs)
    worst = min(runs, key=lambda r: r['in_bag'] - r['expected'])
    return {'gait_rate': rate, 'cycles': cycles, 'setpoints': worst['expected'],
            'setpoints_per_s': round(rates[1], 1),
            'setpoints_per_s_runs': [round(r, 1) for r in rates],
            'cycle_rel_error': max(r['rel_error'] for r in runs),
            'in_bag': worst['in_bag'], 'lost_in_bag': worst['expected'] - worst['in_bag']}


def _start(processes, name: str, params: dict):
    """Start one node of the package through the harness, with `params` in its own file."""
    path = os.path.join(processes.work, f'{name}.yaml')
    harness.params_file(params, path)
    processes.start_node(name, ['--params-file', path])


def bench_latency(rate: int, repeats: int = 3, seconds: float = LATENCY_SECONDS) -> dict:
    """Run `_latency_once` `repeats` times: the medians, and each run's p99, max and loss."""
    runs = [_latency_once(rate, seconds) for _ in range(repeats)]
    middle = sorted(runs, key=lambda r: r['p99_ms'])[repeats // 2]
    return dict(middle, repeats=repeats, p99_ms_runs=sorted(r['p99_ms'] for r in runs),
                max_ms_runs=sorted(r['max_ms'] for r in runs),
                lost_runs=[r['lost'] for r in runs],
                p50_ms=float(np.median([r['p50_ms'] for r in runs])))


def _spread(values_ns) -> dict:
    values = np.asarray(values_ns, dtype=float) * 1e-6
    return {'p50_ms': round(float(np.percentile(values, 50)), 3),
            'p99_ms': round(float(np.percentile(values, 99)), 3),
            'max_ms': round(float(values.max()), 3)}


def _latency_once(rate: int, seconds: float = LATENCY_SECONDS) -> dict:
    """
    Real time: setpoint stamp to odometry receive time, simulator and gait generator.

    The times are DDS's (the message info of raw subscriptions: the writer's source
    timestamp, the reader's received timestamp), so this process's own executor does not
    add to them. The hops, per setpoint: `gait` (stamp to the generator's write),
    `to_reader` (that write to its arrival here, as at the simulator: a reader of the
    same writer), `simulator` (that arrival to the simulator's odometry write: its wake-up,
    check, integration and publish), `to_listener` (the odometry's write to its arrival).
    """
    from crawler_ros.nodes.drain import drain
    from crawler_ros.nodes.qos import SETPOINT_QOS, STATE_QOS
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    params = schema.resolve({'gait.rate': float(rate), 'gait.cycles': int(seconds)})
    odom, setpoints = {}, {}
    listener = harness.Listener('crawler_bench')

    def keep(into: Dict[int, Tuple[int, int]]) -> Callable[[bytes, Dict[str, int]], None]:
        """Return a raw callback that keeps each message's DDS times [ns] by its stamp."""
        def take(data: bytes, info: Dict[str, int]) -> None:
            """Keep (source, received) times [ns] of one message under its header stamp."""
            into[header_stamp_ns(data)] = (info.get('source_timestamp') or 0,
                                           info.get('received_timestamp') or time.time_ns())

        def on_message(data: bytes, info: Dict[str, int]) -> None:
            """Keep this message and whatever else is waiting."""
            take(data, info)
            drain(subscriptions[id(into)], take)  # what else is there: one executor turn
        return on_message
    subscriptions = {
        id(odom): listener.node.create_subscription(Odometry, '/crawler/odom', keep(odom),
                                                    STATE_QOS, raw=True),
        id(setpoints): listener.node.create_subscription(
            JointState, '/crawler/setpoints', keep(setpoints), SETPOINT_QOS, raw=True)}
    expected = int(round(seconds * rate)) + 1
    with tempfile.TemporaryDirectory(prefix='crawler-bench-') as work:
        processes = harness.Harness(work, _crawler_env(), listener)
        try:
            _start(processes, 'simulator', params)
            failure = processes.wait(lambda: listener.subscribers('/crawler/setpoints') >= 2
                                     and listener.publishers('/crawler/odom') >= 1, 30.0,
                                     'the simulator to come up')
            if failure:
                raise RuntimeError(failure)
            _start(processes, 'gait_generator', params)
            processes.wait(lambda: len(odom) >= expected, seconds + 20.0, 'the odometry')
        finally:
            processes.close(10.0)
    stamps = sorted(odom)[rate // 4:]   # after a warm-up
    if not stamps:
        raise RuntimeError('no odometry received')
    total = [odom[k][1] - k for k in stamps]
    both = [k for k in stamps if k in setpoints and odom[k][0] and setpoints[k][0]]
    hops = {'gait': [setpoints[k][0] - k for k in both],
            'to_reader': [setpoints[k][1] - setpoints[k][0] for k in both],
            'simulator': [odom[k][0] - setpoints[k][1] for k in both],
            'to_listener': [odom[k][1] - odom[k][0] for k in both]}
    values = np.array(total, dtype=float) * 1e-6
    worst = stamps[int(np.argmax(total))]
    return dict(_spread(total), rate=rate, seconds=seconds, received=len(odom),
                expected=expected, lost=max(0, expected - len(odom)),
                over_20_ms=int((values > 20.0).sum()),
                # the delay at the start and the end of the run: a growing one falls behind
                first_s_p50_ms=round(float(np.percentile(values[:rate], 50)), 3),
                last_s_p50_ms=round(float(np.percentile(values[-rate:], 50)), 3),
                hops={name: _spread(v) for name, v in hops.items() if v},
                worst=_worst(worst, odom, setpoints))


def _worst(stamp, odom, setpoints) -> dict:
    """Return the hops of the slowest setpoint [ms]: where its delay went."""
    sp = setpoints.get(stamp)
    od = odom[stamp]
    if sp is None or not sp[0] or not od[0]:
        return {'total_ms': round((od[1] - stamp) * 1e-6, 3)}
    return {'total_ms': round((od[1] - stamp) * 1e-6, 3),
            'gait_ms': round((sp[0] - stamp) * 1e-6, 3),
            'to_reader_ms': round((sp[1] - sp[0]) * 1e-6, 3),
            'simulator_ms': round((od[0] - sp[1]) * 1e-6, 3),
            'to_listener_ms': round((od[1] - od[0]) * 1e-6, 3)}


# ----------------------------------------------------------------------------------------
# The recorder
# ----------------------------------------------------------------------------------------


def _joint_state_cdr(typestore, segments: int, k: int) -> bytes:
    types = typestore.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=k // 1000, nanosec=(k % 1000) * 10 ** 6),
        frame_id='')
    msg = types['sensor_msgs/msg/JointState'](
        header=header, name=[f'segment_{i}' for i in range(segments)],
        position=np.full(segments, 0.1), velocity=np.zeros(segments),
        effort=np.zeros(0))
    return bytes(typestore.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))


def bench_writer(quick: bool) -> dict:
    """Feed a BagWriter as fast as it takes: messages/s, bytes/s, what did not arrive."""
    from crawler_ros.bag import BagWriter, summary
    from rosbags.typesys import get_typestore, Stores
    typestore = get_typestore(Stores.ROS2_JAZZY)
    data = _joint_state_cdr(typestore, 10, 1)
    count = 2000 if quick else 50000
    out = {}
    for storage in ('mcap', 'sqlite3'):
        with tempfile.TemporaryDirectory(prefix='crawler-bench-') as work:
            path = os.path.join(work, 'bag')
            start = time.perf_counter()
            with BagWriter(path, storage) as writer:
                writer.add_topic('/crawler/setpoints', 'sensor_msgs/msg/JointState')
                for k in range(count):
                    writer.write('/crawler/setpoints', 1_000_000 * k, data)
            seconds = time.perf_counter() - start
            stored = summary(path).message_count
        out[storage] = {'messages': count, 'bytes_per_message': len(data),
                        'messages_per_s': round(count / seconds),
                        'bytes_per_s': round(count * len(data) / seconds),
                        'dropped': count - stored}
    return out


def bench_recorder_node() -> dict:
    """Feed the recorder process from a publisher here, 4 s at 500 Hz, 5 kHz and 20 kHz."""
    return {str(int(rate)): _recorder_at(rate) for rate in (500.0, 5000.0, 20000.0)}


def _recorder_at(rate: float) -> dict:
    from crawler_ros import bag
    from crawler_ros.nodes.qos import SETPOINT_QOS
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    seconds, segments = 4.0, 10
    listener = harness.Listener('crawler_bench')
    publisher = listener.node.create_publisher(JointState, '/crawler/setpoints', SETPOINT_QOS)
    sent = 0
    with tempfile.TemporaryDirectory(prefix='crawler-bench-') as work:
        path = os.path.join(work, 'bag')
        params = schema.resolve({'recorder.output': path})
        processes = harness.Harness(work, _crawler_env(), listener)
        _start(processes, 'recorder', params)
        try:
            if processes.wait(lambda: publisher.get_subscription_count() >= 1, 30.0,
                              'the recorder to subscribe'):
                raise RuntimeError('the recorder did not subscribe')
            msg = JointState()
            msg.name = [f'segment_{i}' for i in range(segments)]
            msg.position = [0.1] * segments
            msg.velocity = [0.0] * segments
            size = len(serialize_message(msg))
            start = time.perf_counter()
            while True:
                elapsed = time.perf_counter() - start
                if elapsed >= seconds:
                    break
                while sent < elapsed * rate:
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(sent, 1000)
                    msg.header.stamp.nanosec *= 10 ** 6
                    publisher.publish(msg)
                    sent += 1
                listener.spin(0.0)
            processes.wait(lambda: False, 1.5, 'the last ones')   # let them arrive
        finally:
            processes.close(10.0)
        topic = bag.summary(path).topic('/crawler/setpoints')
        stored = topic.count if topic else 0
    return {'rate': rate, 'seconds': seconds, 'published': sent, 'stored': stored,
            'dropped': sent - stored, 'messages_per_s': round(stored / seconds),
            'bytes_per_s': round(stored * size / seconds)}


# ----------------------------------------------------------------------------------------
# The designer
# ----------------------------------------------------------------------------------------


def design_figures() -> dict:
    """Return the machine and the design figures alone (`crawler bench --design`)."""
    figures = {'machine': machine(), 'design': bench_design()}
    figures['machine']['reference_ms'].append(reference_ms())
    return figures


def bench_design() -> dict:
    """Design at N = 4, 10, 100 (every family, objective speed) [s]; a loop population [ev/s]."""
    from crawler_ros.design import Body, design, families, LawSet, Limits
    from crawler_ros.design.designer import _score
    runs = {}
    for segments in (4, 10, 100):
        share = 1.0 / segments
        body, limits = Body(segments, 1.0), Limits(0.5 * share, 1.5 * share, share)
        began = time.perf_counter()
        result = design(body, LawSet(BINGHAM), limits, 'speed')
        seconds = time.perf_counter() - began
        runs[str(segments)] = {'seconds': round(seconds, 2), 'evaluations': result.evaluations,
                               'evaluations_per_s': round(result.evaluations / seconds),
                               'family': result.family, 'value': result.value,
                               'baseline': result.baseline['family'],
                               'baseline_value': result.baseline['value']}
    rng = np.random.default_rng(0)
    body, limits = Body(10, 1.0), Limits(0.05, 0.15, 0.1)
    loop = families.REGISTRY['loop']
    points = rng.uniform(0.0, 1.0, (64, loop.dimension(body)))
    laws = np.array([BINGHAM.law])
    seconds = _median_time(lambda: _score(loop, points, body, limits, laws, 'speed'), 9)
    return {'law': BINGHAM.as_dict(), 'box': '[0.5, 1.5] L/N, max_rate (L/N)/s',
            'runs': runs, 'loop_population': 64,
            'loop_evaluations_per_s_10': round(64 / seconds)}


def format_design(figures: dict) -> str:
    """Return the design figures as text lines."""
    design = figures['design']
    lines = [f"design (objective speed, every family, law {design['law']}):"]
    for n, row in design['runs'].items():
        lines.append(f"  N = {n:>3}: {row['seconds']} s, {row['evaluations']} evaluations "
                     f"({row['evaluations_per_s']}/s): {row['family']} {row['value']:.5g} m/s, "
                     f"the paper's best {row['baseline']} {row['baseline_value']:.5g}")
    lines.append(f"  a loop population of {design['loop_population']} at N = 10: "
                 f"{design['loop_evaluations_per_s_10']} evaluations/s")
    return '\n'.join(lines)


# ----------------------------------------------------------------------------------------
# Targets and the table
# ----------------------------------------------------------------------------------------


def targets(figures: dict) -> dict:
    """Each target of the issue: the figure, the bound, met or not."""
    balance = figures['balance']['us']
    cycles = figures['cycles']
    batch = figures['batch']['segment_steps_per_s']
    rows = {
        'balance_10_us': (balance['10'], TARGETS['balance_10_us'], '<='),
        'balance_10000_us': (balance['10000'], TARGETS['balance_10000_us'], '<='),
        'breathing_ms': (cycles['breathing_1']['ms'], TARGETS['breathing_ms'], '<='),
        'breathing_error': (cycles['breathing_1']['rel_error'], TARGETS['breathing_error'],
                            '<='),
        'square_wave_1000_ms': (cycles['square_wave_1000']['ms'],
                                TARGETS['square_wave_1000_ms'], '<='),
        'square_wave_1000_error': (cycles['square_wave_1000']['rel_error'],
                                   TARGETS['square_wave_1000_error'], '<='),
        'batch_10000_segment_steps_per_s': (batch['10000'],
                                            TARGETS['batch_10000_segment_steps_per_s'], '>='),
    }
    system = figures.get('system') or {}
    fast, fast_hz = system.get('fast') or {}, (system.get('latency') or {}).get('1000') or {}
    if 'setpoints_per_s' in fast:
        rows['fast_setpoints_per_s'] = (fast['setpoints_per_s'],
                                        TARGETS['fast_setpoints_per_s'], '>=')
        rows['fast_lost_in_bag'] = (fast['lost_in_bag'], TARGETS['fast_lost_in_bag'], '<=')
    if 'p99_ms' in fast_hz:
        rows['latency_1000_p99_ms'] = (fast_hz['p99_ms'], TARGETS['latency_1000_p99_ms'],
                                       '<=')
    if 'max_ms_runs' in fast_hz:
        # every run, not the median one: the bound holds for each of the five
        rows['latency_1000_p99_ms'] = (max(fast_hz['p99_ms_runs']),
                                       TARGETS['latency_1000_p99_ms'], '<=')
        rows['latency_1000_max_ms'] = (max(fast_hz['max_ms_runs']),
                                       TARGETS['latency_1000_max_ms'], '<=')
        rows['latency_1000_lost'] = (sum(fast_hz['lost_runs']), TARGETS['latency_1000_lost'],
                                     '<=')
    scaling = (figures.get('sweep') or {}).get('rates', {}).get('scaling_2_over_1')
    if scaling is not None:
        rows['sweep_scaling_2_over_1'] = (scaling, TARGETS['sweep_scaling_2_over_1'], '>=')
    design = figures.get('design') or {}
    for n in ('10', '100'):
        if n in design.get('runs', {}):
            rows[f'design_{n}_s'] = (design['runs'][n]['seconds'], TARGETS[f'design_{n}_s'],
                                     '<=')
    out = {}
    for key, (value, bound, sense) in rows.items():
        met = value is not None and (value <= bound if sense == '<=' else value >= bound)
        out[key] = {'value': value, 'target': bound, 'sense': sense, 'met': bool(met)}
    return out


def _g(value) -> str:
    if value is None:
        return '-'
    if isinstance(value, float):
        return f'{value:.3g}'
    return str(value)


def _listed(values) -> str:
    return ', '.join(f'{v:.2f}' for v in values)


def _sweep_lines(sweep: dict) -> list:
    if 'skipped' in sweep or 'error' in sweep:
        return ['  ' + sweep.get('error', 'skipped (--quick)')]
    rates, over, project = sweep['rates'], sweep['overhead'], sweep['projection']
    per_s = rates['points_per_s']
    lines = [f"  N = 10 map of {rates['points']} points: {per_s['1']:.0f} points/s on 1 worker "
             f"process, {per_s['2']:.0f} on 2 (x{rates['scaling_2_over_1']}), "
             f"{per_s['in_process']:.0f} in process",
             f"  cores the workers got: 1 worker {_listed(rates['cores_used']['1'])}, 2 workers "
             f"{_listed(rates['cores_used']['2'])} (load average "
             f"{_listed(rates['load_average'])})",
             f"  overhead per task {over['overhead_ms_per_task']} ms ({over['tasks']} tasks of "
             f"one point in {over['wall_s']} s on 2 workers)",
             '  store writes per chunk: ' + ', '.join(
                 f'{p} points {ms} ms' for p, ms in sweep['write_ms'].items()),
             f"  projection, {project['nodes']} nodes x {project['cores_per_node']} cores: "
             f"compute {project['compute_bound_points_per_s']:.3g} points/s; "
             + ', '.join(f"chunks of {p}: {row['points_per_s']:.3g} ({row['bound_by']})"
                         for p, row in project['by_chunk'].items())]
    return lines


def format_figures(figures: Dict[str, Any]) -> str:
    """Return the figures of `crawler bench` as text: the machine, then a block per bench."""
    m = figures['machine']
    lines = [f"crawler bench{' --quick' if figures['quick'] else ''}: {m['cpu']}, "
             f"{m['cores']} cores, Python {m['python']}, numpy {m['numpy']}",
             'host speed, a fixed Python loop before and after [ms]: '
             + ', '.join(_g(v) for v in m['reference_ms']), '',
             'force balance (solve_velocity), Bingham law, 30 % rigid [us]']
    lines += [f'  N = {n:>5}: {_g(us)}' for n, us in figures['balance']['us'].items()]
    lines += ['', 'one cycle at 200 setpoints/s: simulate path [ms], batch [ms], '
              'error against the closed form']
    for key, row in figures['cycles'].items():
        lines.append(f"  {key:<18} N={row['segments']:<5} {row['intervals']:>5} intervals "
                     f"{row['ms']:>10.3f} ms {row['batch_ms']:>10.3f} ms   "
                     f"{row['equation']:<8} rel error {_g(row['rel_error'])}")
    batch = figures['batch']
    lines += ['', f"batch.step, N = {batch['segments']} ({batch['stroke']}) "
              '[segment-steps/s]']
    lines += [f'  B = {b:>5}: {v:.3g}   ({batch["ms"][b]} ms per call)'
              for b, v in batch['segment_steps_per_s'].items()]
    lines.append(f"  ({batch['threads']} threads; B = 10000 on one thread: "
                 f"{batch['one_thread_10000_segment_steps_per_s']:.3g})")
    lines += ['', 'system']
    system = figures['system']
    if 'skipped' in system:
        lines.append('  skipped (--quick)')
    else:
        fast = system['fast']
        lines.append('  fast mode: ' + (fast.get('error') or (
            f"{fast['setpoints_per_s']:.0f} setpoints/s end to end, median of "
            f"{', '.join(f'{v:.0f}' for v in fast['setpoints_per_s_runs'])} "
            f"({fast['setpoints']} setpoints a run, cycle error "
            f"{_g(fast['cycle_rel_error'])}); in the bag {fast['in_bag']}, lost "
            f"{fast['lost_in_bag']}")))
        for rate, row in system['latency'].items():
            lines.append(f'  latency at {rate} Hz: ' + (row.get('error') or (
                f"p50 {row['p50_ms']:.3g} ms, p99 {row['p99_ms']} ms (median of "
                f"{row['repeats']} runs: {', '.join(str(v) for v in row['p99_ms_runs'])}), "
                f"max {row['max_ms']} ms (runs: {', '.join(str(v) for v in row['max_ms_runs'])})"
                f", lost {sum(row['lost_runs'])} ({row['received']} of {row['expected']} "
                f"odometry in the median run, {row['seconds']:g} s; p50 over the first "
                f"second {row['first_s_p50_ms']} ms, the last {row['last_s_p50_ms']} ms); "
                'hops p50/p99: ' + ', '.join(
                    f"{name} {hop['p50_ms']}/{hop['p99_ms']}"
                    for name, hop in row.get('hops', {}).items()))))
    lines += ['', 'sweep'] + _sweep_lines(figures.get('sweep') or {})
    lines += ['', 'recorder']
    writer = figures['recorder']['writer']
    if 'error' in writer:
        lines.append(f"  BagWriter: {writer['error']}")
    else:
        for storage, row in writer.items():
            lines.append(f"  BagWriter {storage:<7}: {row['messages_per_s']:.3g} msg/s, "
                         f"{row['bytes_per_s']:.3g} B/s, dropped {row['dropped']}")
    node = figures['recorder']['node']
    if 'skipped' in node or 'error' in node:
        lines.append('  recorder node: ' + node.get('error', 'skipped (--quick)'))
    for rate, row in ({} if 'skipped' in node or 'error' in node else node).items():
        text = row.get('error') or (
            f"{row['messages_per_s']:.3g} msg/s, {row['bytes_per_s']:.3g} B/s, "
            f"dropped {row['dropped']} of {row['published']}")
        lines.append(f'  recorder node at {rate} Hz: ' + text)
    ratios = figures['speed_up']
    lines += ['', 'speed-up over the numpy core it replaced (NUMPY_BASELINE)']
    lines.append('  balance: ' + ', '.join(f'N = {n} {v}x' for n, v in ratios['balance'].items()))
    lines.append('  cycles: ' + ', '.join(f'{k} {v}x' for k, v in ratios['cycles'].items()))
    lines.append('  batch: ' + ', '.join(f'B = {b} {v}x' for b, v in ratios['batch'].items()))
    if 'runs' in figures.get('design', {}):
        lines += [''] + format_design(figures).splitlines()
    lines += ['', 'targets']
    for key, row in figures['targets'].items():
        lines.append(f"  {key:<32} {_g(row['value']):>10} {row['sense']} {_g(row['target'])}"
                     f"   {'met' if row['met'] else 'MISSED'}")
    return '\n'.join(lines)
