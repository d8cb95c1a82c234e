"""Array views that numba does not reference-count, for the kernel's step loop.

numba counts references to every array a function receives or slices, with an atomic increment and
decrement of the array's meminfo each time, and its pruning pass left those of the step loop in
place: 10 atomic operations a step (the sensor's three queue arrays, the turn schedule's two), 40-45 %
of the engine's samples under perf (docs/performance.md, "Reference counts in the step"). A view made
by :func:`borrowed` has no meminfo, so numba's counting skips it and every slice of it.

Borrow only what outlives the view and what the caller does not read back: the kernel's inputs and
the scratch its caller allocates for it (numba frees an array after its last use in a function, so
an array allocated beside the view could be freed under it). Stores through a borrowed view of an
array that only the caller read afterwards were lost in the compiled kernel (the NaN rows after an
early stop in a recorded run; ``tests/test_engine.py``); what the caller reads is written through the
arrays themselves.
"""

from numba import types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


@intrinsic
def borrowed(typingctx, array):
    """A view of ``array`` (same type, data, shape and strides) without a meminfo; a tuple or a scalar as it is."""
    if not isinstance(array, types.Array):
        if isinstance(array, (types.BaseTuple, types.Number)):
            return array(array), lambda context, builder, signature, args: args[0]
        return None

    def codegen(context, builder, signature, args):
        source = make_array(array)(context, builder, value=args[0])
        view = make_array(array)(context, builder)
        populate_array(view, data=source.data, shape=source.shape, strides=source.strides, itemsize=source.itemsize, meminfo=None)
        return view._getvalue()

    return array(array), codegen
