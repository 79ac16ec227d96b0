"""Let the tests see the installed crawler_ros, never the source tree."""

import os
import sys

# `python -m pytest` from the repo root puts the root first on sys.path, where the source
# package would shadow the colcon install that the tests are meant to exercise.
_SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _SOURCE_ROOT]

# One DDS domain per test run, kept on loopback, so parallel runs never cross-talk. Shells
# from env.sh take domains 1..101; test runs take 102..231.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(102 + os.getpid() % 130)
