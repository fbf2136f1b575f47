"""The two ways the exact solver's compiled functions are compiled, in one typed place.

Every compiled function of the solver runs without Numba's reference counting
(``_nrt=False``): nothing in them creates an array (the work arrays are allocated once, by
:func:`~.loop._kernel`), and every array a compiled call with reference counting touches
costs a pair of atomic updates, which measured half the kernel's time with one array per
quantity. ``compiled`` is a separate cached function (the root finders, the jet), and
``compiled_inline`` one that LLVM inlines into its callers (the small evaluations of the
closed form); ``inlined`` is a step of the main loop, inlined at Numba IR level
(``inline="always"``), so the loop is one function in machine code. (``forceinline`` is set
either way: Numba lets a callee inherit it from its first caller otherwise.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from numba import njit

_F = TypeVar("_F", bound=Callable[..., Any])


def _no_nrt(**options: Any) -> Callable[[_F], _F]:
    """``njit(nogil=True, _nrt=False, **options)`` as a decorator that keeps the signature."""
    # numba's stubs list the public options only; _nrt is the (private, long-standing) switch
    # of its runtime, which the stubs omit, so no overload matches
    return njit(nogil=True, _nrt=False, **options)  # type: ignore[call-overload]


#: a cached compiled function without reference counting
compiled = _no_nrt(cache=True, forceinline=False)
#: the same, inlined by LLVM into every caller (a small evaluation of the closed form: a
#: Segment is some 50 machine words, which a call would copy)
compiled_inline = _no_nrt(cache=True, forceinline=True)
#: a step of the main loop, inlined into it (Numba IR), without reference counting
inlined = _no_nrt(inline="always")
