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

"""Which crawler a bag holds: its namespace, found from the bag's own topics."""

from dataclasses import dataclass
from typing import TYPE_CHECKING

from crawler_ros.bag.errors import BagError

if TYPE_CHECKING:    # names is read without rosbags (which reader imports)
    from crawler_ros.bag.reader import BagSummary

DEFAULT_NAMESPACE = '/crawler'
# A crawler's namespace is where its gait description is (else its odometry).
MARKERS = (('gait', 'std_msgs/msg/String'), ('odom', 'nav_msgs/msg/Odometry'))


def namespace_of(info: 'BagSummary', default: str = DEFAULT_NAMESPACE) -> str:
    """
    Return the namespace of the crawler recorded in a bag (a `summary`), e.g. '/r1'.

    `default` if the bag has no crawler topic; a BagError if it holds several crawlers.
    """
    for leaf, msgtype in MARKERS:
        found = sorted({t.name[:-len(leaf) - 1] for t in info.topics
                        if t.name.endswith('/' + leaf) and t.msgtype == msgtype})
        if len(found) == 1:
            return found[0] or '/'
        if len(found) > 1:
            raise BagError(f'bag {info.path} holds several crawlers ({", ".join(found)}): '
                           'record each with its own recorder')
    return default


def topic(namespace: str, leaf: str) -> str:
    """Join a namespace and a topic: '/r1' and 'odom' make '/r1/odom'."""
    return f'{namespace.rstrip("/")}/{leaf}'


@dataclass(frozen=True)
class CrawlerTopics:
    """The topics of the crawler a bag holds, under its namespace (default /crawler)."""

    namespace: str
    gait: str
    config: str
    odom: str
    progress: str

    @classmethod
    def of(cls, info: 'BagSummary') -> 'CrawlerTopics':
        """Return the topics of the crawler in a bag (a `summary`); BagError if several."""
        return cls.under(namespace_of(info))

    @classmethod
    def under(cls, namespace: str) -> 'CrawlerTopics':
        """Return the topics of the crawler in `namespace`."""
        return cls(namespace, *(topic(namespace, leaf)
                                for leaf in ('gait', 'config', 'odom', 'progress')))

    def __getitem__(self, leaf: str) -> str:
        """Return the topic `leaf` ('joint_states', 'twin/odom') of this crawler."""
        return topic(self.namespace, leaf)
