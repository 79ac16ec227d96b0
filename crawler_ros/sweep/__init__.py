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
`crawler sweep`: maps over any parameters of the schema, on Dask, into Zarr.

spec (SPEC.yaml, checked), grid (the chunks), outputs (what is stored), evaluate (a
chunk through the batch kernel; no engine), engine (in-process or dask.distributed),
store (Zarr with the chunk record), plot (the maps), run (a sweep from spec to store),
measure (the bench); crawler_ros/verbs/sweep.py is the verb. docs/sweep.md.
"""
