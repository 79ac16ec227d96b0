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
The chunks of a sweep: blocks of the store's arrays, one task each.

A chunk is a block of the points' N-dimensional array (one Zarr chunk of every output):
the trailing dimensions are taken whole while the block stays within the spec's `chunk`
points, the next one partly, the leading ones one value at a time. Chunk k is the k-th
block in C order of the chunk grid.
"""

import math

import numpy as np


def chunk_shape(shape: tuple, target: int) -> tuple:
    """Return the block shape of at most `target` points (at least one point)."""
    block, room = [1] * len(shape), max(1, target)
    for d in reversed(range(len(shape))):
        take = min(shape[d], room)
        block[d] = take
        room //= take
        if take < shape[d]:
            break
    return tuple(block)


def chunk_grid(shape: tuple, block: tuple) -> tuple:
    """Return the number of chunks along each dimension."""
    return tuple(math.ceil(n / b) for n, b in zip(shape, block))


def count(shape: tuple, block: tuple) -> int:
    """Return the number of chunks."""
    return math.prod(chunk_grid(shape, block))


def slices(shape: tuple, block: tuple, index: int) -> tuple:
    """Return the region (one slice per dimension) of chunk `index`."""
    position = np.unravel_index(index, chunk_grid(shape, block))
    return tuple(slice(int(p) * b, min(n, (int(p) + 1) * b))
                 for p, b, n in zip(position, block, shape))


def points_of(region: tuple) -> int:
    """Return the number of points of a region."""
    return math.prod(s.stop - s.start for s in region)


def indices(region: tuple) -> list:
    """Return, per dimension, the global index of every point of the region (C order)."""
    ranges = [np.arange(s.start, s.stop) for s in region]
    return [g.ravel() for g in np.meshgrid(*ranges, indexing='ij')]
