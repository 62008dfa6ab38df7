"""Where MjData and MjModel keep what the native callback reads: offsets from MuJoCo's introspection.

The native callback receives raw ``mjModel*`` and ``mjData*`` pointers. The
byte offsets of the fields it reads are computed here from
``mujoco.introspect`` (the struct declarations of the installed MuJoCo, laid
out with the C ABI's natural alignment), never written by hand, and
:func:`verify` checks them against the Python bindings' own pointers on a
live MjData before any native run. A mismatch raises :class:`LayoutError`,
so a MuJoCo whose layout the introspection misdescribes fails loudly instead
of corrupting memory. The intrinsics at the bottom are the only code that
dereferences these pointers.
"""

from __future__ import annotations

import ctypes

import mujoco
from llvmlite import ir
from mujoco.introspect import ast_nodes, structs
from numba import types
from numba.extending import intrinsic

_SCALARS = {"mjtNum": 8, "double": 8, "float": 4, "int": 4, "unsigned int": 4, "mjtSize": 8, "size_t": 8,
            "uintptr_t": 8, "uint64_t": 8, "int64_t": 8, "mjtBool": 1, "mjtByte": 1, "char": 1,
            "unsigned char": 1}


class LayoutError(RuntimeError):
    """MuJoCo's struct layout is not what its introspection describes."""


def _size_align(t) -> tuple[int, int]:
    if isinstance(t, ast_nodes.PointerType):
        return 8, 8
    if isinstance(t, ast_nodes.ArrayType):
        size, align = _size_align(t.inner_type)
        for extent in t.extents:
            size *= extent
        return size, align
    if isinstance(t, ast_nodes.ValueType):
        if t.name in _SCALARS:
            return _SCALARS[t.name], _SCALARS[t.name]
        if t.name in structs.STRUCTS:
            return struct_layout(structs.STRUCTS[t.name].fields)[1:]
        if t.name.startswith("mjt"):
            return 4, 4  # an enum
        raise LayoutError(f"introspection: unknown type {t.name}")
    if isinstance(t, ast_nodes.AnonymousStructDecl):
        return struct_layout(t.fields)[1:]
    if isinstance(t, ast_nodes.AnonymousUnionDecl):
        sizes = [_size_align(f.type) for f in t.fields]
        align = max(a for _, a in sizes)
        return -(-max(s for s, _ in sizes) // align) * align, align
    raise LayoutError(f"introspection: unknown declaration {t!r}")


def struct_layout(fields) -> tuple[dict[str, int], int, int]:
    """(offset of each named field, struct size, alignment) with natural C alignment."""
    offset, widest, offsets = 0, 1, {}
    for f in fields:
        size, align = _size_align(f.type)
        offset = -(-offset // align) * align
        offsets[f.name] = offset
        offset += size
        widest = max(widest, align)
    return offsets, -(-offset // widest) * widest, widest


_DATA = struct_layout(structs.STRUCTS["mjData"].fields)[0]
_MODEL = struct_layout(structs.STRUCTS["mjModel"].fields)[0]
_WARNING = struct_layout(structs.STRUCTS["mjWarningStat"].fields)
WARNING_SIZE = _WARNING[1]
WARNING_NUMBER = _WARNING[0]["number"]
NWARNING = int(mujoco.mjtWarning.mjNWARNING)

D_TIME = _DATA["time"]
D_QPOS = _DATA["qpos"]
D_QVEL = _DATA["qvel"]
D_CTRL = _DATA["ctrl"]
D_XFRC = _DATA["xfrc_applied"]
D_XPOS = _DATA["xpos"]
D_XQUAT = _DATA["xquat"]
D_XMAT = _DATA["xmat"]
D_XAXIS = _DATA["xaxis"]
D_XANCHOR = _DATA["xanchor"]
D_SITE_XPOS = _DATA["site_xpos"]
D_SITE_XMAT = _DATA["site_xmat"]
D_USERDATA = _DATA["userdata"]
D_M = _DATA["M"]  # the mass matrix, MuJoCo's compressed lower triangle (M_rowadr, M_colind)
D_WARNING = _DATA["warning"]
M_NUSERDATA = _MODEL["nuserdata"]

#: The pointer fields the callback reads, checked by verify().
POINTERS = {"qpos": D_QPOS, "qvel": D_QVEL, "ctrl": D_CTRL, "xfrc_applied": D_XFRC, "xpos": D_XPOS,
            "xquat": D_XQUAT, "xmat": D_XMAT, "xaxis": D_XAXIS, "xanchor": D_XANCHOR, "site_xpos": D_SITE_XPOS,
            "site_xmat": D_SITE_XMAT, "M": D_M, "userdata": D_USERDATA}


def verify(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Check every offset against the bindings on this model and data; LayoutError if one is off."""
    base = data._address
    for name, offset in POINTERS.items():
        array = getattr(data, name)
        if array.size == 0:
            continue
        seen = ctypes.c_void_p.from_address(base + offset).value
        if seen != array.ctypes.data:
            raise LayoutError(f"mjData.{name} is not at byte {offset} in MuJoCo {mujoco.__version__}")
    if ctypes.c_double.from_address(base + D_TIME).value != data.time:
        raise LayoutError(f"mjData.time is not at byte {D_TIME} in MuJoCo {mujoco.__version__}")
    number = data.warning.number
    if number.ctypes.data != base + D_WARNING + WARNING_NUMBER or number.strides[0] != WARNING_SIZE:
        raise LayoutError(f"mjData.warning is not at byte {D_WARNING} in MuJoCo {mujoco.__version__}")
    if ctypes.c_int64.from_address(model._address + M_NUSERDATA).value != model.nuserdata:
        raise LayoutError(f"mjModel.nuserdata is not at byte {M_NUSERDATA} in MuJoCo {mujoco.__version__}")


def _address(builder, base, offset):
    return builder.gep(base, [offset])


@intrinsic
def load_f64_pointer(typingctx, base, offset):
    """The ``mjtNum*`` stored at ``base + offset`` bytes."""
    signature = types.CPointer(types.float64)(base, offset)

    def codegen(context, builder, sig, args):
        target = builder.bitcast(_address(builder, *args), ir.PointerType(ir.PointerType(ir.DoubleType())))
        return builder.load(target)
    return signature, codegen


@intrinsic
def load_f64(typingctx, base, offset):
    """The double at ``base + offset`` bytes."""
    signature = types.float64(base, offset)

    def codegen(context, builder, sig, args):
        return builder.load(builder.bitcast(_address(builder, *args), ir.PointerType(ir.DoubleType())))
    return signature, codegen


@intrinsic
def load_i64(typingctx, base, offset):
    """The int64 at ``base + offset`` bytes."""
    signature = types.int64(base, offset)

    def codegen(context, builder, sig, args):
        return builder.load(builder.bitcast(_address(builder, *args), ir.PointerType(ir.IntType(64))))
    return signature, codegen


@intrinsic
def load_i32(typingctx, base, offset):
    """The int32 at ``base + offset`` bytes, widened to int64."""
    signature = types.int64(base, offset)

    def codegen(context, builder, sig, args):
        value = builder.load(builder.bitcast(_address(builder, *args), ir.PointerType(ir.IntType(32))))
        return builder.sext(value, ir.IntType(64))
    return signature, codegen
