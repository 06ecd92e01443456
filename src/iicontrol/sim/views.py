"""Block views of compiled vectors: ``a[start:]`` at no cost.

A block's law reads its parameters (or states) through a view that starts at the block
(:mod:`iicontrol.sim.blocks`). A numpy slice ``a[start:]`` clamps ``start`` to the array's
length at run time, and that select stands between every later load and its constant
address; in a closed loop that takes about twenty views per right-hand side it measurably
slows the step. :func:`block_view` builds the same view without the clamp: the caller
guarantees ``0 <= start <= len(a)`` (the layouts do, by construction).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic


@intrinsic
def block_view(typingctx, arr, start):
    """``arr[start:]`` of a contiguous 1-d array without bounds clamping (compiled code only).

    Args:
        typingctx: Numba's typing context (supplied by numba).
        arr: A C-contiguous 1-d array.
        start: First element of the view, ``0 <= start <= len(arr)`` (not checked).

    Returns:
        The view, of the same type as ``arr``, sharing its memory.

    """
    contiguous = isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C"
    if not (contiguous and isinstance(start, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        array_type = signature.args[0]
        src = context.make_array(array_type)(context, builder, args[0])
        view = context.make_array(array_type)(context, builder)
        first = context.cast(builder, args[1], signature.args[1], types.intp)
        context.populate_array(
            view,
            data=builder.gep(src.data, [first]),
            shape=cgutils.pack_array(builder, [builder.sub(builder.extract_value(src.shape, 0), first)]),
            strides=src.strides,
            itemsize=src.itemsize,
            meminfo=src.meminfo,
            parent=src.parent,
        )
        return impl_ret_borrowed(context, builder, signature.return_type, view._getvalue())

    return arr(arr, start), codegen
