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
Which of K participants in one domain discovered each other (docs/reliability.md).

Starts K rclpy processes in a fresh domain with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
Process i publishes /disc/p<i> and subscribes to every other /disc/p<j>; it reports, by
its subscriptions' matched events, which writers it matched within --wait seconds, and
the UDP ports its participant listens on (the participant id: (port - 7410 - 250 d) / 2).
`--block N` first binds the metatraffic ports of participant ids 0..N-1 (as sockets
left over by other programs would), so the K participants get ids N.. and up.
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import time


def udp_ports(pid='self') -> list:
    """UDP ports the process pid listens on (its sockets' inodes in /proc/net/udp)."""
    inodes = set()
    for fd in os.listdir(f'/proc/{pid}/fd'):
        try:
            link = os.readlink(f'/proc/{pid}/fd/{fd}')
        except OSError:
            continue
        if link.startswith('socket:['):
            inodes.add(link[8:-1])
    ports = set()
    with open(f'/proc/{pid}/net/udp') as table:
        for line in table.readlines()[1:]:
            fields = line.split()
            if fields[9] in inodes:
                ports.add(int(fields[1].split(':')[1], 16))
    return sorted(ports)


def child(index: int, count: int, wait: float):
    """One participant: publish our topic, report which of the others we matched."""
    import rclpy
    from rclpy.event_handler import SubscriptionEventCallbacks
    from std_msgs.msg import Empty
    rclpy.init()
    node = rclpy.create_node(f'p{index}')
    publisher = node.create_publisher(Empty, f'/disc/p{index}', 10)
    node.create_timer(0.1, lambda: publisher.publish(Empty()))
    matched = {}
    heard = set()
    start = time.time()

    def on_matched(peer, event):
        if event.current_count and peer not in matched:
            matched[peer] = time.time()
    for peer in range(count):
        if peer != index:
            node.create_subscription(
                Empty, f'/disc/p{peer}', lambda msg, peer=peer: heard.add(peer), 10,
                event_callbacks=SubscriptionEventCallbacks(
                    matched=lambda event, peer=peer: on_matched(peer, event)))
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline and len(heard) < count - 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({'index': index, 'start': start, 'matched': matched,
                      'heard': sorted(heard),
                      'ports': udp_ports()}), flush=True)
    # stay a little so that the slower ones can still match us
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()


def participant_id(ports: list, domain: int):
    """The participant id of the metatraffic unicast port among ports (even offset)."""
    base = 7400 + 250 * domain + 10
    ids = [(p - base) // 2 for p in ports if p >= base and (p - base) % 2 == 0
           and (p - base) // 2 < 120]
    return min(ids) if ids else None


def check(count: int, domain: int, wait: float, env: dict, block: int = 0,
          stagger: float = 0.3) -> dict:
    """Start count participants in domain, return who matched whom and their ids."""
    env = dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    held = []
    for pid in range(block):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(('0.0.0.0', 7400 + 250 * domain + 10 + 2 * pid))
        held.append(sock)
    procs = []
    try:
        for index in range(count):
            procs.append(subprocess.Popen(
                [sys.executable, __file__, '--child', str(index), '--count', str(count),
                 '--wait', str(wait)], env=env, stdout=subprocess.PIPE, text=True))
            time.sleep(stagger)
        reports = {}
        for proc in procs:
            out, _ = proc.communicate(timeout=wait + 30)
            for line in out.splitlines():
                if line.startswith('{'):
                    report = json.loads(line)
                    report['matched'] = {int(k): v for k, v in report['matched'].items()}
                    reports[report['index']] = report
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        for sock in held:
            sock.close()
    missing = [[i, j] for i in range(count) for j in range(count)
               if i != j and j not in reports.get(i, {}).get('matched', [])]
    unheard = [[i, j] for i in range(count) for j in range(count)
               if i != j and j not in reports.get(i, {}).get('heard', [])]
    delays = [reports[i]['matched'][j] - max(reports[i]['start'], reports[j]['start'])
              for i in reports for j in reports[i]['matched'] if j in reports]
    matrix = [[round(reports[i]['matched'][j] - max(reports[i]['start'], reports[j]['start']), 2)
               if j in reports.get(i, {}).get('matched', {}) else None for j in range(count)]
              for i in range(count)]
    return {'delays': matrix, 'count': count, 'slowest_match': round(max(delays), 3) if delays else None, 'domain': domain, 'blocked_ids': block,
            'ids': {i: participant_id(r['ports'], domain) for i, r in sorted(reports.items())},
            'missing_pairs': missing, 'unheard_pairs': unheard,
            'complete': not missing and not unheard and len(reports) == count}


def main(argv=None):
    """Run the check (or, with --child, be one participant)."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--child', type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument('--count', type=int, default=8, help='participants (default 8)')
    parser.add_argument('--wait', type=float, default=6.0,
                        help='seconds each waits for its matches (default 6)')
    parser.add_argument('--domain', type=int, default=None,
                        help='ROS domain (default: one claimed like the tests)')
    parser.add_argument('--block', type=int, default=0,
                        help='bind the ports of participant ids 0..N-1 first')
    args = parser.parse_args(argv)
    if args.child is not None:
        child(args.child, args.count, args.wait)
        return 0
    lock = None
    domain = args.domain
    if domain is None:
        from crawler_ros import harness
        domain, lock = harness.claim_domain(os.getpid())
    try:
        result = check(args.count, domain, args.wait, dict(os.environ), args.block)
    finally:
        if lock is not None:
            lock.close()
    print(json.dumps(result))
    return 0 if result['complete'] else 1


if __name__ == '__main__':
    sys.exit(main())
