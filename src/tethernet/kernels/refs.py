"""The model's state tuples passed by reference between kernels.

numba passes a named tuple by value: every array in it as its seven native fields (data, shape,
strides, ...), so a call with ``System``, ``Memory`` and ``Work`` (about 150 arrays) moves about
a thousand values, and numba types, lowers and optimises each of them at every call site and in
every callee's prologue -- most of a small kernel's compile time (docs/notes.md, "Compile
time"). :func:`by_reference` stores a tuple once, in the calling entry's stack frame, and gives
a pointer to it (:class:`TupleRef`): an attribute of the reference reads that one field, so the
kernels' code is unchanged (``system.node_mass``), and a call passes one pointer.

A reference lives as long as the entry's call that made it (``steppers/drive.py``), and the
tuple it points to is never written: named tuples are immutable, and the arrays in them are
the same arrays (their elements are written, as before). A field that is itself a named tuple
of arrays (``Stepper.damp``) reads as a reference too; one of scalars (``Stepper.settings``) by
value.
"""

from numba import types
from numba.core import cgutils
from numba.core.datamodel import models
from numba.core.extending import (infer_getattr, intrinsic, lower_getattr_generic,
                                  register_model)
from numba.core.typing.templates import AttributeTemplate


class TupleRef(types.Type):
    """The numba type of a reference to a named tuple of type ``tuple_type``."""

    def __init__(self, tuple_type):
        self.tuple_type = tuple_type
        super().__init__(name=f"TupleRef({tuple_type})")

    @property
    def key(self):
        return self.tuple_type


@register_model(TupleRef)
class TupleRefModel(models.PrimitiveModel):
    """A pointer to the tuple's native structure."""

    def __init__(self, dmm, fe_type):
        pointee = dmm.lookup(fe_type.tuple_type).get_value_type()
        super().__init__(dmm, fe_type, pointee.as_pointer())


def referenced(tuple_type):
    """The type a field of type ``tuple_type`` reads as: a :class:`TupleRef` for a named tuple
    that holds arrays, else the type itself (by value)."""
    if isinstance(tuple_type, types.BaseNamedTuple) and any(
            isinstance(t, (types.Array, types.BaseNamedTuple)) for t in tuple_type.types):
        return TupleRef(tuple_type)
    return tuple_type


@infer_getattr
class TupleRefAttributes(AttributeTemplate):
    key = TupleRef

    def generic_resolve(self, typ, attr):
        fields = typ.tuple_type.fields
        if attr in fields:
            return referenced(typ.tuple_type.types[fields.index(attr)])
        return None


@lower_getattr_generic(TupleRef)
def _tuple_ref_getattr(context, builder, typ, value, attr):
    """Field ``attr``: a load from the tuple (a pointer into it for a nested reference)."""
    index = typ.tuple_type.fields.index(attr)
    zero = context.get_constant(types.int32, 0)
    ptr = builder.gep(value, [zero, context.get_constant(types.int32, index)])
    if isinstance(referenced(typ.tuple_type.types[index]), TupleRef):
        return ptr
    return builder.load(ptr)


@intrinsic
def by_reference(typingctx, tup):
    """A reference (:class:`TupleRef`) to the named tuple ``tup``, stored in the caller's
    stack frame: valid until the caller returns."""
    if not isinstance(tup, types.BaseNamedTuple):
        return None

    def codegen(context, builder, signature, args):
        ptr = cgutils.alloca_once(builder, context.get_value_type(tup))
        builder.store(args[0], ptr)
        return ptr

    return TupleRef(tup)(tup), codegen
