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

"""Array types for the core's hints: float arrays, and a float or a float array."""

from typing import Union

import numpy as np
import numpy.typing as npt

# A float64 array of any shape: times [s], lengths [m], rates [m/s], forces [N]...
FloatArray = npt.NDArray[np.float64]
# What the closed forms take and return: a float for a float, an array for an array.
FloatOrArray = Union[float, FloatArray]
# Integer scratch and indices (numpy's intp).
IndexArray = npt.NDArray[np.intp]
# Time stamps [ns] (int64).
StampArray = npt.NDArray[np.int64]
