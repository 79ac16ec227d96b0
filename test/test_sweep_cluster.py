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
`crawler sweep` on a LocalCluster of worker processes, as the user runs it.

Bit-identical to the in-process path over 11 200 points of dry, Newtonian and Bingham
laws; a worker SIGKILLed mid-sweep: every chunk computed and stored once; a sweep stopped
by SIGINT and run again: only the missing chunks computed; an unreachable scheduler: a
clear error within 10 s. The reference values are computed here, chunk by chunk, by the
evaluator in this process. Every process started is stopped (its group) in `finally`.
"""

import os
import signal
import socket
import subprocess
import time

from ament_index_python.packages import get_package_prefix
from crawler_ros.sweep import grid
from crawler_ros.sweep import spec as specs
from crawler_ros.sweep.evaluate import block_of, evaluate_chunk
import numpy as np
import yaml
import zarr

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')
LAWS = {'friction.tau_minus': [1.0, 0.3, 0.0, 0.0, 1.0, 0.2, 0.5],
        'friction.tau_plus': [0.4, 1.0, 0.0, 0.0, 0.5, 1.0, 0.0],
        'friction.mu_minus': [0.0, 0.0, 4.0, 0.5, 2.0, 0.1, 0.0],
        'friction.mu_plus': [0.0, 0.0, 1.0, 2.0, 4.0, 3.0, 2.0]}   # 2 dry, 2 Newtonian, 3 Bingham
MIXED = {'set': {'gait.rate': 20.0},
         'axes': {'gait.amplitude': {'linspace': [-0.5, 0.5, 40]},
                  'gait.period': {'logspace': [-1, 1, 40]}, 'law': LAWS},
         'outputs': ['displacement', 'speed', 'predicted', 'difference', 'regime', 'sign'],
         'chunk': 2000}
# long enough to be killed or interrupted mid-way: 160 chunks of one stroke on 200 laws,
# a few hundredths of a second each (80 chunks took 2.0 s on two quiet workers: over before
# the test's signal)
LONG = {'set': {'body.segments': 4, 'gait.rate': 400.0},
        'axes': {'gait.amplitude': {'linspace': [0.05, 0.3, 160]},
                 'friction.tau_minus': {'linspace': [0.5, 3.0, 200]}},
        'outputs': ['displacement', 'speed', 'sign'], 'chunk': 200}
SPOT = 7    # the reference is computed on every 7th chunk
STORED = ('displacement', 'speed', 'sign')


def write(tmp_path, document, name) -> str:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return str(path)


def start(argv, ignore_sigint: bool = False) -> subprocess.Popen:
    """Start `crawler sweep`; ignore_sigint: as a shell's background job starts it."""
    def ignore():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return subprocess.Popen([CRAWLER, 'sweep', *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=ignore if ignore_sigint else None)


def finish(process, timeout: float):
    try:
        out, err = process.communicate(timeout=timeout)
        return process.returncode, err
    finally:
        stop(process)


def stop(process) -> None:
    """Stop the sweep and its cluster's processes (its session), then reap it."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait(timeout=30)


def record(path: str) -> dict:
    root = zarr.open_group(path, mode='r')
    rows = root['chunk_record'][:]
    return {'chunk_writes': rows[:, 0], 'chunk_run': rows[:, 1], 'chunk_time': rows[:, 2],
            'chunk_worker': root['chunk_worker'][:]}


def wait_for_chunks(path: str, count: int, process, timeout: float = 120.0) -> dict:
    """Return the record once `count` chunks are stored (polled by their record files)."""
    rows = os.path.join(path, 'chunk_record', 'c')
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, process.communicate()[1]
        stored = sum(len(files) for _, _, files in os.walk(rows))  # one file a stored row
        if stored >= count:
            return record(path)
        time.sleep(0.005)
    raise AssertionError(f'fewer than {count} chunks stored in {timeout} s')


def assert_stored(path: str, spec_path: str, names, every: int = 1) -> None:
    """Every point stored (no fill value), and every `every`-th chunk as evaluated here."""
    spec = specs.load(spec_path)
    root = zarr.open_group(path, mode='r')
    stored = {name: root[name][:] for name in names}
    assert not np.isnan(stored['displacement']).any()
    for k in range(0, grid.count(spec.shape, block_of(spec)), every):
        result = evaluate_chunk(spec, k)
        for name in names:
            np.testing.assert_array_equal(stored[name][result['region']],
                                          result['outputs'][name], err_msg=f'{name} {k}')


def test_two_workers_match_the_in_process_path_bit_for_bit(tmp_path):
    spec = write(tmp_path, MIXED, 'mixed.yaml')
    here, there = str(tmp_path / 'here.zarr'), str(tmp_path / 'there.zarr')
    code, err = finish(start([spec, '--out', here, '--workers', '0']), 300)
    assert code == 0, err
    code, err = finish(start([spec, '--out', there, '--workers', '2']), 300)
    assert code == 0, err
    assert 'LocalCluster of 2 worker processes on 127.0.0.1' in err
    a, b = zarr.open_group(here, mode='r'), zarr.open_group(there, mode='r')
    assert a['displacement'].shape == (40, 40, 7) and a['displacement'].size >= 10 ** 4
    names = ('displacement', 'speed', 'predicted', 'difference', 'admissible', 'regime',
             'sign')
    for name in names:
        assert np.array_equal(a[name][:], b[name][:]), name
        assert a[name][:].dtype == b[name][:].dtype
    assert not np.isnan(a['displacement'][:]).any()
    # the cluster really spread the chunks: two worker processes, neither this one
    workers = set(b['chunk_worker'][:].tolist())
    assert len(workers) == 2 and all(int(w.split(':')[1]) != os.getpid() for w in workers)
    assert (record(there)['chunk_writes'] == 1).all()
    # and they are those of the evaluator in this process, chunk by chunk
    assert_stored(here, spec, ('displacement',), 2)


def test_a_killed_worker_costs_nothing_but_time(tmp_path):
    spec = write(tmp_path, LONG, 'long.yaml')
    out = str(tmp_path / 'out.zarr')
    process = start([spec, '--out', out, '--workers', '2'])
    try:
        first = wait_for_chunks(out, 1, process)
        done = first['chunk_writes'] > 0
        victim = int(str(first['chunk_worker'][np.flatnonzero(done)[0]]).split(':')[1])
        os.kill(victim, signal.SIGKILL)
        killed_at = time.time()
        code, err = finish(process, 300)
    finally:
        stop(process)
    assert code == 0, err
    after = record(out)
    assert (after['chunk_writes'] == 1).all(), after['chunk_writes']   # each stored once
    assert (after['chunk_run'] == 1).all()
    # a result the victim sent just before it died may still be written just after
    later = after['chunk_time'] > killed_at + 0.5
    assert later.sum() > 0, 'the sweep ended before the kill took effect'
    assert all(int(w.split(':')[1]) != victim for w in after['chunk_worker'][later].tolist())
    assert_stored(out, spec, STORED, SPOT)


def test_an_interrupted_sweep_resumes_where_it_stopped(tmp_path):
    spec = write(tmp_path, LONG, 'long.yaml')
    out = str(tmp_path / 'out.zarr')
    # started with SIGINT ignored, as `crawler sweep ... &` from a script: it stops all the same
    process = start([spec, '--out', out, '--workers', '2'], ignore_sigint=True)
    try:
        wait_for_chunks(out, 1, process)
        process.send_signal(signal.SIGINT)
        code, err = finish(process, 60)
    finally:
        stop(process)
    assert code == 130, err
    assert 'interrupted' in err and 'run the same command again' in err
    before = record(out)
    stored = before['chunk_writes'] > 0
    assert 1 <= stored.sum() < len(stored), stored.sum()
    code, err = finish(start([spec, '--out', out, '--workers', '0']), 300)
    assert code == 0, err
    assert (f'{stored.sum()} of {len(stored)} chunks stored already (resumed); computing '
            f'{len(stored) - stored.sum()}') in err
    after = record(out)
    assert (after['chunk_writes'] == 1).all()
    # the chunks of the first run were not computed again: their record is untouched
    np.testing.assert_array_equal(after['chunk_time'][stored], before['chunk_time'][stored])
    assert (after['chunk_run'][stored] == 1).all() and (after['chunk_run'][~stored] == 2).all()
    assert_stored(out, spec, STORED, SPOT)


def test_an_unreachable_scheduler_is_a_clear_error_within_10_s(tmp_path):
    with socket.socket() as probe:       # a port nobody listens on
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    spec = write(tmp_path, LONG, 'long.yaml')
    out = tmp_path / 'out.zarr'
    began = time.monotonic()
    code, err = finish(start([spec, '--out', str(out), '--scheduler',
                              f'tcp://127.0.0.1:{port}']), 30)
    took = time.monotonic() - began
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and '--scheduler' in lines[0] and 'cannot reach' in lines[0], err
    assert took < 10.0, took
    assert not out.exists()
