"""LLVM intrinsics numba does not expose: a cache prefetch and two bit counts.

``prefetch``: each robot-step reads the table row of its next state, a random cache line
of a table set (4 robots, 8,649 states, two tables: 4.4 MB per run) that does not stay in
cache. Requesting every robot's row as soon as its next state is known lets the misses of
all robots overlap instead of queueing one behind the other.

``popcount`` / ``lowest_bit``: the greedy argmax keeps its tied actions as a bit mask, so
counting and picking ties costs a few instructions instead of two more passes.
"""

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic


@intrinsic
def prefetch(typingctx, q, i, s, t):
    """Prefetch q[i, s, t, 0] (a 4-D array) for reading; a hint, never a fault."""
    sig = types.void(q, i, s, t)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        index = [context.cast(builder, v, ty, types.intp)
                 for v, ty in zip(args[1:], signature.args[1:])]
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, index + [zero])
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        # read (0), high temporal locality (3), data cache (1)
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0),
                          ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


def _int64_unary(name, *extra):
    """Codegen calling the LLVM intrinsic ``name`` on an int64 (plus constant i1 flags)."""
    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fnty = ir.FunctionType(i64, [i64] + [ir.IntType(1)] * len(extra))
        fn = cgutils.get_or_insert_function(builder.module, fnty, name)
        value = context.cast(builder, args[0], signature.args[0], types.int64)
        return builder.call(fn, [value] + [ir.Constant(ir.IntType(1), e) for e in extra])
    return codegen


@intrinsic
def popcount(typingctx, x):
    """Number of set bits of a non-negative integer (as int64)."""
    return types.int64(x), _int64_unary("llvm.ctpop.i64")


@intrinsic
def lowest_bit(typingctx, x):
    """Index of the lowest set bit of a non-zero integer (as int64)."""
    return types.int64(x), _int64_unary("llvm.cttz.i64", 1)
