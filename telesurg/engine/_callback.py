"""The native mjcb_control: a numba @cfunc that MuJoCo calls with its raw mjModel* and mjData*.

Imported only through telesurg.engine.native.callback(), which points numba's
cache at a folder keyed by the MuJoCo, numba and telesurg versions and the
kernels' sources (a cached function keeps the struct offsets it was compiled
with). Everything it reads is located through telesurg.engine.mjdata.
"""

from numba import cfunc, types

from telesurg.engine.mjdata import (
    D_CTRL,
    D_M,
    D_QPOS,
    D_QVEL,
    D_SITE_XMAT,
    D_SITE_XPOS,
    D_TIME,
    D_USERDATA,
    D_WARNING,
    D_XANCHOR,
    D_XAXIS,
    D_XFRC,
    D_XMAT,
    D_XPOS,
    D_XQUAT,
    M_NUSERDATA,
    NWARNING,
    WARNING_NUMBER,
    WARNING_SIZE,
    load_f64,
    load_f64_pointer,
    load_i32,
    load_i64,
)
from telesurg.engine.step import control_call
from telesurg.layout import H_SIZE, HEADER, MAGIC


@cfunc(types.void(types.voidptr, types.voidptr), cache=True, error_model="numpy")
def control(m, d):
    size = load_i64(m, M_NUSERDATA)
    if size < HEADER:
        return  # not a telesurg model: leave it alone
    # Buffers are raw pointers (the layout bounds every index): no reference counting, no
    # wraparound checks on the hot path, where numba arrays would add ~100 runtime calls a step.
    U = load_f64_pointer(d, D_USERDATA)
    if U[0] != MAGIC or U[H_SIZE] != size:
        return
    warnings = 0
    for i in range(NWARNING):
        warnings += load_i32(d, D_WARNING + i * WARNING_SIZE + WARNING_NUMBER)
    control_call(U, load_f64(d, D_TIME), load_f64_pointer(d, D_QPOS), load_f64_pointer(d, D_QVEL),
                 load_f64_pointer(d, D_CTRL), load_f64_pointer(d, D_XFRC), load_f64_pointer(d, D_XPOS),
                 load_f64_pointer(d, D_XQUAT), load_f64_pointer(d, D_XMAT), load_f64_pointer(d, D_XAXIS),
                 load_f64_pointer(d, D_XANCHOR), load_f64_pointer(d, D_SITE_XPOS), load_f64_pointer(d, D_SITE_XMAT),
                 load_f64_pointer(d, D_M), warnings)
