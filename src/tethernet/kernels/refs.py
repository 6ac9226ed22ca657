"""The model's state tuples passed to the kernels by reference.

numba passes a named tuple by value: every array in it as its seven native fields (meminfo,
parent, size, item size, data, shape, strides), so a call with ``System``, ``Memory`` and
``Work`` (about 150 arrays) moves about a thousand values, and numba types, lowers and
optimises each of them at every call site, in every callee's prologue, and in the Python
wrapper of every entry that unboxes them -- most of a small kernel's compile time
(docs/notes.md, "Compile time"). Instead, :func:`reference` writes a tuple's native structure
once, in Python, into a buffer, and the entries (``steppers/drive.py``) receive a pointer to
it (numba type :class:`TupleRef`); an attribute of the reference reads that one field, so the
kernels' code is the same as for the tuple (``system.node_mass``), and a call passes one
pointer.

A :class:`Reference` holds its tuple, so that the arrays live as long as it does; a tuple
replaced in Python (``mem._replace(...)``) needs a new reference. The structure is never
written by the kernels (named tuples are immutable; the arrays' elements are written, as
before). A field that is itself a named tuple of arrays (``Stepper.damp``) reads as a
reference too; one of scalars (``Stepper.settings``) by value.

Every field must be an array, a 64-bit integer or float, or such a named tuple: the native
structure is then a sequence of 8-byte words with no padding (:func:`_words`; each reference
checks their number against the structure's size in numba's own data model).
"""

from __future__ import annotations

import functools

import numpy as np
from numba import typeof, types
from numba.core.datamodel import models
from numba.core.extending import (NativeValue, infer_getattr, lower_getattr_generic,
                                  register_model, typeof_impl, unbox)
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


def referenced(field_type):
    """The type a field of type ``field_type`` reads as: a :class:`TupleRef` for a named tuple
    that holds arrays or tuples, else the type itself (by value)."""
    if isinstance(field_type, types.BaseNamedTuple) and any(
            isinstance(t, (types.Array, types.BaseTuple)) for t in field_type.types):
        return TupleRef(field_type)
    return field_type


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
    """Field ``attr``: a load from the structure (a pointer into it for a nested reference)."""
    index = typ.tuple_type.fields.index(attr)
    zero = context.get_constant(types.int32, 0)
    ptr = builder.gep(value, [zero, context.get_constant(types.int32, index)])
    if isinstance(referenced(typ.tuple_type.types[index]), TupleRef):
        return ptr
    return builder.load(ptr)


def _words(value, typ, out: list) -> None:
    """Append the native structure of ``value`` (numba type ``typ``) to ``out``, one Python
    int or float per 8-byte word, in numba's field order (``ArrayModel``: meminfo, parent,
    size, item size, data, shape, strides; meminfo and parent are null, as the kernels take
    no references of their own, ``kernels.kernel``)."""
    if isinstance(typ, types.Array):
        out += [0, 0, value.size, value.itemsize, value.ctypes.data, *value.shape,
                *value.strides]
    elif isinstance(typ, types.BaseTuple):
        for v, t in zip(value, typ.types):
            _words(v, t, out)
    elif isinstance(typ, types.Integer) and typ.bitwidth == 64:
        out.append(int(value))
    elif isinstance(typ, types.Float) and typ.bitwidth == 64:
        out.append(float(value))
    else:
        raise TypeError(f"a state tuple's field of numba type {typ} cannot be passed by "
                        "reference: one of an array, a 64-bit integer or float, or a named "
                        "tuple of these")


@functools.lru_cache(maxsize=64)
def _checked_type(tuple_type) -> tuple[TupleRef, int]:
    """``TupleRef(tuple_type)`` and the size of the tuple's native structure in 8-byte words
    (numba's data model; :func:`Reference` checks it against the words it writes)."""
    from numba.core.registry import cpu_target
    context = cpu_target.target_context
    size = context.get_abi_sizeof(context.get_value_type(tuple_type))
    return TupleRef(tuple_type), size // 8 if size % 8 == 0 else -1


class Reference:
    """A reference to the named tuple ``tup`` for the kernels' entries (module docstring)."""

    __slots__ = ("tuple", "numba_type", "words", "address")

    def __init__(self, tup):
        tuple_type = typeof(tup)
        if not isinstance(tuple_type, types.BaseNamedTuple):
            raise TypeError(f"a reference is made to a named tuple, not {type(tup).__name__}")
        values: list = []
        _words(tup, tuple_type, values)
        self.numba_type, count = _checked_type(tuple_type)
        if len(values) != count:
            raise TypeError(f"{tuple_type}: {len(values)} words written, but numba's native "
                            "structure is not as many 8-byte words")
        self.tuple = tup
        self.words = np.empty(count, np.int64)
        floats = self.words.view(np.float64)
        for k, w in enumerate(values):
            if isinstance(w, float):
                floats[k] = w
            else:
                self.words[k] = w
        self.address = self.words.ctypes.data


def reference(tup) -> Reference:
    """A :class:`Reference` to the named tuple ``tup``."""
    return Reference(tup)


@typeof_impl.register(Reference)
def _typeof_reference(value, context):
    return value.numba_type


@unbox(TupleRef)
def _unbox_reference(typ, obj, c):
    """The reference's pointer, from its ``address``."""
    address = c.pyapi.object_getattr_string(obj, "address")
    pointer = c.pyapi.long_as_voidptr(address)
    c.pyapi.decref(address)
    return NativeValue(c.builder.bitcast(pointer, c.context.get_value_type(typ)),
                       is_error=c.pyapi.c_api_error())
