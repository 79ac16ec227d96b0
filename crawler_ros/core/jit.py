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
The compiler of the kernel: numba's njit, with an on-disk cache where one can be written.

`make setup` warms the cache (kernel.warm), so a node loads the compiled kernel instead of
compiling it (about 0.17 s instead of about 35 s of CPU). The cache sits in the installed
package's __pycache__ (numba checks the source's time stamp and size, so an edited kernel
is recompiled, never loaded stale); where that is read-only numba's user-wide cache
(NUMBA_CACHE_DIR, else ~/.cache) is used, and where neither can be written the kernel is
compiled in memory at the first call. NUMBA_DISABLE_JIT=1 runs the same code as Python
(for a debugger; slow).

numba itself (about 0.25 s to import) is imported at the first call of a kernel function,
not at import: a node that never integrates (the gait generator) does not pay for it.

Three helpers are plain Python here and compiled to something else (`_register`):
`unowned`, `fmax` and `fmin`. numba caches a kernel by its own file's time stamp, so an
edit to them here needs the kernel's cache cleared (`make setup` rebuilds it).
"""

import os
import tempfile
import threading
from typing import Any, Callable, Dict, Tuple

import numpy.typing as npt


def _writable(directory: str) -> bool:
    try:
        os.makedirs(directory, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
        return True
    except OSError:
        return False


def _cache_usable() -> bool:
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), '__pycache__')
    user = os.environ.get('NUMBA_CACHE_DIR') or os.path.join(
        os.path.expanduser('~'), '.cache', 'numba')
    return _writable(here) or _writable(user)


_PENDING = []
_LOCK = threading.Lock()    # the batch calls the kernel from threads


class _Lazy:
    """A kernel function until its first call; then its module holds the compiled one."""

    def __init__(self, function: Callable[..., Any], options: Dict[str, Any]):
        self.function = function
        self.options = options
        self.compiled = None
        self.__doc__ = function.__doc__
        self.__name__ = function.__name__
        _PENDING.append(self)

    def __call__(self, *args):
        if self.compiled is None:
            with _LOCK:
                if self.compiled is None:
                    _compile_all()
        return self.compiled(*args)


def unowned(array: npt.NDArray[Any]) -> npt.NDArray[Any]:
    """
    Return a view of array that owns nothing; the caller keeps the owner alive.

    numba counts the references to an owning array at every call it is passed to, inlined
    ones included: an atomic add each way, about 5 ns, 20 per interval, a quarter of a
    small body's time. A view without an owner counts nothing. Python: the array itself.
    """
    return array


def fmax(a: float, b: float) -> float:
    """max(a, b); compiled, llvm.maxnum, whose reductions the loop vectorizer handles."""
    return a if a > b else b


def fmin(a: float, b: float) -> float:
    """min(a, b); compiled, llvm.minnum."""
    return a if a < b else b


def _register():
    """Give numba the compiled forms of `unowned`, `fmax` and `fmin`."""
    import numba
    from llvmlite import ir
    from numba import types
    from numba.core.base import BaseContext
    from numba.core.extending import intrinsic, overload
    from numba.core.typing.templates import Signature

    codegen_type = Callable[[BaseContext, ir.IRBuilder, Signature, Tuple[ir.Value, ...]], ir.Value]

    @intrinsic
    def data(typingctx: object, array: types.Array) -> Tuple[Signature, codegen_type]:
        """Typing of the pointer to an array's first element (its data, no owner)."""
        def codegen(context: BaseContext, builder: ir.IRBuilder, signature: Signature,
                    args: Tuple[ir.Value, ...]) -> ir.Value:
            """Load the data pointer out of the array's struct."""
            return context.make_array(signature.args[0])(context, builder, args[0]).data
        return types.CPointer(array.dtype)(array), codegen

    # numba wants the typing function's signature to equal its lambdas', annotations included
    def _unowned_typing(array):
        """Compiled `unowned`: a C-contiguous array as a carray over its data."""
        if array.layout != 'C':
            return lambda array: array    # strided: a carray would misread it
        return lambda array: numba.carray(data(array), array.shape)

    overload(unowned, inline='always')(_unowned_typing)

    def llvm(name: str) -> Callable[[types.Type, types.Type], Callable[[float, float], float]]:
        """Overload of a float64 (a, b) -> float64 helper that calls the LLVM intrinsic `name`."""
        @intrinsic
        def call(typingctx: object, a: types.Type,
                 b: types.Type) -> Tuple[Signature, codegen_type]:
            """Typing of the call to `name` on two float64."""
            def codegen(context: BaseContext, builder: ir.IRBuilder, signature: Signature,
                        args: Tuple[ir.Value, ...]) -> ir.Value:
                """Declare the intrinsic in the module and call it on (a, b)."""
                double = ir.DoubleType()
                function = builder.module.declare_intrinsic(
                    name, [double], ir.FunctionType(double, [double, double]))
                return builder.call(function, args)
            return types.float64(types.float64, types.float64), codegen
        return lambda a, b: lambda a, b: call(a, b)

    overload(fmax, inline='always')(llvm('llvm.maxnum'))
    overload(fmin, inline='always')(llvm('llvm.minnum'))


def _compile_all():
    """Wrap every kernel function with numba, and put the wrappers in their modules."""
    import numba
    _register()
    cache = _cache_usable()
    wrapped = [numba.njit(cache=cache, nogil=True, error_model='numpy', **lazy.options)(
        lazy.function) for lazy in _PENDING]
    for lazy, dispatcher in zip(_PENDING, wrapped):
        lazy.function.__globals__[lazy.function.__name__] = dispatcher
    # only once every module global is a dispatcher: another thread may call at once
    for lazy, dispatcher in zip(_PENDING, wrapped):
        lazy.compiled = dispatcher


def njit(function: Callable[..., Any]) -> '_Lazy':
    """Compile `function` in nopython mode at its first call, cached on disk where possible."""
    return _Lazy(function, {})


def vectorized(function: Callable[..., Any]) -> '_Lazy':
    """
    njit, with its loops' sums free to be reordered (fastmath 'reassoc' alone).

    The loop vectorizer needs that to sum several elements at once; nothing else of
    fastmath (no NaN or infinity assumptions). Only for sums whose order does not matter
    beyond rounding.
    """
    return _Lazy(function, {'fastmath': {'reassoc'}})


def inline(function: Callable[..., Any]) -> '_Lazy':
    """
    njit, and inline into every caller (numba's IR inlining).

    numba compiles each function apart and calls it through a pointer: a helper of a few
    lines called per element (a piece's terms, a root) then costs more than its work.
    """
    return _Lazy(function, {'inline': 'always'})
