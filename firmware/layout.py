"""Memory layout of the controller's parameter and state arrays.

The float64 reference (``gpcemu_firmware.gpc_step_f64``) and the fixed-point step
(``gpcemu_firmware.gpc_step``) use the same indices, so that one loop can run either:
the reference stores engineering values in a ``float64`` array, the firmware the
quantised integers in an ``int32`` array (the DSP's parameter and state structs).
Array blocks have the maximum sizes, so every offset is a compile-time constant.
"""

P_MAX = 16  # prediction horizon, rows
NA1_MAX = 4  # measured outputs in the free response: y(t) .. y(t-na), na <= 3
NB_MAX = 3  # past increments in the free response: du(t-1) .. du(t-nb), nb <= 3

# Correction source (PRM_MODE): which scalar s multiplies kc and c1.
MODE_NONE = 0  # s = 0
MODE_ERROR = 1  # s = e(t), the current prediction error ([28], [29])
MODE_INTEGRAL = 2  # s = E(t), its integral (the paper)

# ---- parameters -------------------------------------------------------------
PRM_P = 0  # horizon p
PRM_NA1 = 1  # na + 1
PRM_NB = 2  # nb
PRM_MODE = 3  # MODE_*
PRM_ALPHA = 4  # alpha (reference softening)
PRM_OMA = 5  # 1 - alpha
PRM_KC = 6  # weight of s in the increment, code per deg/s
PRM_C1 = 7  # weight of s in the one-step prediction
PRM_G1 = 8  # g_1 = b0, deg/s per code
PRM_DU_MAX = 9  # increment bound, code
PRM_U_MAX = 10  # code bound
PRM_E_MAX = 11  # bound of e(t) and E(t), deg/s
PRM_RATE_MAX = 12  # bound of the measured rate and the set-point, deg/s
# Right shifts of the fixed-point products (zero in the float64 reference). QY is
# the rate format, QE the row-error format (coarser), QU the code format.
PRM_SH_F = 13  # F * y (QY)       -> QY (64-bit)
PRM_SH_H = 14  # H * du (QU)      -> QY (64-bit)
PRM_SH_ALPHA = 15  # alpha * w (QY)   -> QY
PRM_SH_K = 16  # k * err (QE)     -> QU
PRM_SH_KC = 17  # kc * s (QY)      -> QU
PRM_SH_C1 = 18  # c1 * s (QY)      -> QY
PRM_SH_G1 = 19  # g1 * du (QU)     -> QY
PRM_SH_CODE = 20  # QU               -> integer code
PRM_SH_ERR = 21  # row error QY     -> QE
PRM_K = 24  # k_1 .. k_p
PRM_F = PRM_K + P_MAX  # F[j, i] at PRM_F + j * NA1_MAX + i
PRM_H = PRM_F + P_MAX * NA1_MAX  # H[j, i] at PRM_H + j * NB_MAX + i
PRM_SIZE = PRM_H + P_MAX * NB_MAX

# ---- state ------------------------------------------------------------------
ST_YH = 0  # y(t), y(t-1), .. (NA1_MAX), rate
ST_DUH = ST_YH + NA1_MAX  # du(t-1), du(t-2), .. (NB_MAX), code
ST_U = ST_DUH + NB_MAX  # u(t-1), code
ST_E = ST_U + 1  # E(t), rate
ST_ERR = ST_E + 1  # e(t), rate
ST_PRED = ST_ERR + 1  # corrected one-step prediction y'(t+1|t), rate
ST_CORR = ST_PRED + 1  # correction scalar s(t), rate
ST_SAT = ST_CORR + 1  # count of steps whose increment or code was clamped
ST_OVF = ST_SAT + 1  # count of 32-bit saturations (fixed point only)
ST_SIZE = ST_OVF + 1
