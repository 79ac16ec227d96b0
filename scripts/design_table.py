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
The designer against the best of the paper's families on 20 seeded random problems.

Each problem (crawler_ros/design/cases.py): a law, N = 1 to 4, a length box and a max
rate; the design searches every family, the baseline is the best of breathing,
constant_length, composite_stride and square_wave under the same limits. Prints the
markdown table of docs/design.md. Usage: python scripts/design_table.py [--objective O]
"""

import argparse
import time

from crawler_ros.design import design, LawSet
from crawler_ros.design.cases import random_case


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--objective', default='speed')
    parser.add_argument('--cases', type=int, default=20)
    args = parser.parse_args()
    print('| seed | N | law (tau_-, tau_+, mu_-, mu_+) | box [m] | max_rate [m/s] | design | '
          'value | paper\'s best | value | design / paper | s |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    for seed in range(args.cases):
        body, law, limits = random_case(seed)
        began = time.perf_counter()
        result = design(body, LawSet(law), limits, args.objective, seed=seed)
        seconds = time.perf_counter() - began
        base = result.baseline
        ratio = result.value / base['value'] if base['value'] else float('nan')
        law_text = ', '.join(f'{v:.2f}' for v in law.law)
        print(f'| {seed} | {body.segments} | {law_text} | [{limits.low:.3f}, '
              f'{limits.high:.3f}] | {limits.max_rate:.3f} | {result.family} | '
              f'{result.value:.5g} | {base["family"]} | {base["value"]:.5g} | {ratio:.4f} | '
              f'{seconds:.1f} |', flush=True)


if __name__ == '__main__':
    main()
