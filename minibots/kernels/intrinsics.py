"""LLVM intrinsics numba does not expose: a cache prefetch, a vector argmax mask, two bit
counts and a stack copy of a small array.

``prefetch``: each robot-step reads the table row of its next state, a random cache line
of a table set (4 robots, 8,649 states, two tables: 4.4 MB per run) that does not stay in
cache. Requesting every robot's row as soon as its next state is known lets the misses of
all robots overlap instead of queueing one behind the other.

``tied_actions``: the greedy argmax over a table row (8 actions) as a few vector
instructions: the row (or the sum of both rows of double Q) is loaded as two 4-wide
vectors, its maximum found by a shuffle tree, and the actions equal to it returned as a
bit mask. Maximum and equality are exact, so the mask is the one a scalar loop finds.
``popcount`` / ``lowest_bit`` then count and pick ties in a few instructions.

``stack_copy``: a run's generator state (4 words) copied to the stack for one episode.
Numba cannot tell that the state array and the tables never overlap, so every draw would
store the state and load it back; a stack copy that never escapes lives in registers.
"""

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from .grid import N_ACTIONS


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


@intrinsic
def tied_actions(typingctx, q, i, s, t, two):
    """Bit mask of the actions a with the largest value v(a) at row q[i, s, t, :] (8
    actions), v(a) = q[i, s, t, a] + (q[i, s, 1, a] if two else 0.0). q is a C-contiguous
    4-D float64 array holding no NaN."""
    if not (isinstance(q, types.Array) and q.ndim == 4 and q.layout == "C"
            and q.dtype == types.float64):
        return None
    sig = types.int64(q, i, s, t, two)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        one = context.get_constant(types.intp, 1)
        i_, s_, t_ = [context.cast(builder, v, ty, types.intp)
                      for v, ty in zip(args[1:4], signature.args[1:4])]
        two_ = context.cast(builder, args[4], signature.args[4], types.boolean)
        f64 = ir.DoubleType()
        vec = ir.VectorType(f64, N_ACTIONS)
        # The second row only for double Q (single Q has no q[i, s, 1]): else row t again.
        t2 = builder.select(two_, one, t_)
        rows = [builder.load(builder.bitcast(
            cgutils.get_item_pointer(context, builder, aryty, ary, [i_, s_, k, zero]),
            vec.as_pointer()), align=8) for k in (t_, t2)]
        other = builder.select(two_, rows[1], ir.Constant(vec, [0.0] * N_ACTIONS))
        return max_mask(builder, builder.fadd(rows[0], other))

    return sig, codegen


def max_mask(builder, v):
    """Codegen: the int64 bit mask of the lanes of the 8-wide double vector v that equal its
    maximum (a shuffle tree for the maximum, then one equality compare)."""
    def vmax(a, b):
        return builder.select(builder.fcmp_ordered(">", b, a), b, a)

    def half(x, lo, n):
        return builder.shuffle_vector(x, x, ir.Constant(
            ir.VectorType(ir.IntType(32), n), list(range(lo, lo + n))))

    m = v
    n = N_ACTIONS
    while n > 1:
        n //= 2
        m = vmax(half(m, 0, n), half(m, n, n))
    best = builder.extract_element(m, ir.Constant(ir.IntType(32), 0))
    undefined = ir.Constant(v.type, ir.Undefined)
    first = builder.insert_element(undefined, best, ir.Constant(ir.IntType(32), 0))
    splat = builder.shuffle_vector(first, undefined, ir.Constant(
        ir.VectorType(ir.IntType(32), N_ACTIONS), [0] * N_ACTIONS))
    mask = builder.bitcast(builder.fcmp_ordered("==", v, splat), ir.IntType(N_ACTIONS))
    return builder.zext(mask, ir.IntType(64))


@intrinsic
def stack_copy(typingctx, a, n):
    """A copy of the 1-D array a (n elements, n a literal) on the caller's stack: valid
    until the calling kernel returns, so it must not escape it."""
    if not (isinstance(a, types.Array) and a.ndim == 1
            and isinstance(n, types.IntegerLiteral)):
        return None
    count = n.literal_value
    result = types.Array(a.dtype, 1, "C")
    sig = result(a, n)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        src = context.make_array(aryty)(context, builder, args[0])
        item = context.get_data_type(aryty.dtype)
        data = cgutils.alloca_once(builder, item, size=count)   # in the entry block
        for k in range(count):
            index = context.get_constant(types.intp, k)
            source = cgutils.get_item_pointer(context, builder, aryty, src, [index])
            builder.store(builder.load(source), builder.gep(data, [index]))
        out = context.make_array(result)(context, builder)
        size = context.get_constant(types.intp, context.get_abi_sizeof(item))
        length = context.get_constant(types.intp, count)
        context.populate_array(out, data=data, shape=[length], strides=[size], itemsize=size,
                               meminfo=None)
        return out._getvalue()

    return sig, codegen



@intrinsic
def stack_zeros(typingctx, rows, cols, dtype):
    """A zeroed C-contiguous (rows, cols) array of dtype on the caller's stack, rows known
    at run time and cols a literal: valid until the calling kernel returns, so it must not
    escape it. The kernel's other arrays cannot point into it, so its values are not
    reloaded after every store to them, and its constant row stride needs no multiply."""
    if not (isinstance(cols, types.IntegerLiteral) and isinstance(dtype, types.NumberClass)):
        return None
    width = cols.literal_value
    element = dtype.instance_type
    result = types.Array(element, 2, "C")
    sig = result(rows, cols, dtype)

    def codegen(context, builder, signature, args):
        item = context.get_data_type(element)
        itemsize = context.get_abi_sizeof(item)
        n = context.cast(builder, args[0], signature.args[0], types.intp)
        intp = context.get_value_type(types.intp)
        count = builder.mul(n, ir.Constant(intp, width))
        data = builder.alloca(item, size=count)
        cgutils.memset(builder, data, builder.mul(count, ir.Constant(intp, itemsize)), 0)
        out = context.make_array(result)(context, builder)
        const = lambda v: context.get_constant(types.intp, v)   # noqa: E731
        context.populate_array(out, data=data, shape=[n, const(width)],
                               strides=[const(width * itemsize), const(itemsize)],
                               itemsize=const(itemsize), meminfo=None)
        return out._getvalue()

    return sig, codegen
