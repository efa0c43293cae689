"""Memory layout of the constrained step's parameter and state arrays (``qp`` arrays).

The constrained step (``controller.constraints = "qp"``) keeps the clamp step's arrays
(:mod:`gpcemu_firmware.layout`) unchanged and adds one parameter array and one state array of
its own, the same indices in the float64 reference (engineering values) and in the
fixed-point firmware (int32 words). The problem it solves, over the moves
``z = (du_0 .. du_{p-1})`` (code):

    minimise  1/2 z' H z - z' G' Q rc  +  rho * sum(soft violations)
    subject to  |z_i| <= du_max,  |u(t-1) + z_0 + .. + z_i| <= u_max   (i < p)
    softly      lo_j <= fc_j + (G z)_j <= hi_j                          (j < p)

with ``rc`` the corrected row errors ``w_j - f_j - eps_j s``, ``fc`` the corrected free
response ``f_j + eps_j s`` and ``H = G'QG + lambda I``. Its constraint rows are intervals
``l <= a z <= u``, in groups of ``P_MAX`` (row i of a group belongs to move or prediction
row i): the increments, the codes, the predicted rates. Each row is scaled by ``S_i``
(``1 / sqrt((A H^-1 A')_ii)``); the solver iterates on the scaled rows' multipliers, one
signed multiplier a row (positive: the upper bound acts, negative: the lower).
"""

from gpcemu_firmware.layout import P_MAX

N_MAX = 64  # solver iterations
GROUPS = 3  # constraint row groups: the increments, the codes, the predicted rates
G_DU, G_U, G_Y = range(GROUPS)
ROWS_MAX = GROUPS * P_MAX

# ---- parameters -------------------------------------------------------------
QP_N = 0  # iterations N (fixed: the solver's time is a constant)
QP_ENV = 1  # 1: the soft envelope on the overshoot side of a step, 0: none
QP_PCT = 2  # envelope width, a fraction of the step
QP_RLIM = 3  # absolute bound of the predicted rate, deg/s (0: none)
QP_STEP = 4  # step size of the multiplier update (at most 1/L)
QP_UB_HARD = 5  # bound of a hard row's multiplier's magnitude (scaled)
# Right shifts of the fixed-point products (zero in the float64 reference). The
# formats: QE (row errors, fc, the rate bounds), QZ (moves), QD (multipliers), QV
# (A'y), QR (scaled rows: a z and the bounds), QU (the clamp step's code format).
QP_SH_EPS = 6  # eps * s (QY)     -> QE
QP_SH_KF = 7  # Kf * rc (QE)      -> QZ
QP_SH_HI = 8  # Hinv * v (QV)     -> QZ
QP_SH_SZ = 9  # S_du, S_u * z (QZ)  -> QR
QP_SH_SY = 10  # S_du, S_u * y (QD) -> QV
QP_SH_GSZ = 11  # GS * z (QZ)     -> QR
QP_SH_GSY = 12  # GS' * y (QD)    -> QV
QP_SH_SM = 13  # S_y * rate (QE)  -> QR
QP_SH_STEP = 14  # step * (a z), step * bound (QR) -> QD
QP_SH_BETA = 15  # beta * dy (QD)  -> QD
QP_SH_PCT = 16  # pct * step (QY)  -> QE
QP_SH_ZU = 17  # QZ -> QU: left shift of the first move into the code format
QP_SH_UZ = 18  # code bounds QU -> QZ: right shift
QP_SH_YE = 19  # rates QY -> QE: right shift (QY - QE)
QP_SA = 24  # S of the increment rows, per move
QP_SC = QP_SA + P_MAX  # S of the code rows, per move
QP_SM = QP_SC + P_MAX  # S of the rate rows, per prediction row
QP_EPS = QP_SM + P_MAX  # correction weight of each row (1 for "current")
QP_UB_SOFT = QP_EPS + P_MAX  # bound of each rate row's multiplier's magnitude (rho / S)
QP_BETA = QP_UB_SOFT + P_MAX  # momentum of iteration k (k = 0: none)
QP_KF = QP_BETA + N_MAX  # Kf[i, j] = ((G'QG + lambda I)^-1 G'Q)[i, j] at QP_KF + i * P_MAX + j
QP_HINV = QP_KF + P_MAX * P_MAX  # H^-1[i, j]
QP_GS = QP_HINV + P_MAX * P_MAX  # (S_y G)[j, i] = S_j g_{j-i} (j >= i)
QP_PRM_SIZE = QP_GS + P_MAX * P_MAX

# ---- state ------------------------------------------------------------------
QS_SP = 0  # the set-point of the previous period, rate
QS_STEP = 1  # set-point minus rate at its last change, rate (the step the envelope follows)
QS_Y = 2  # multipliers of the scaled rows, row r of group g at QS_Y + g * P_MAX + r
QS_STATE = QS_Y + ROWS_MAX  # words up to here carry over; the rest is scratch
QS_YP = QS_STATE  # the previous iterate
QS_W = QS_YP + ROWS_MAX  # the extrapolated point
QS_UBH = QS_W + ROWS_MAX  # this period's bound of each row's multiplier, upward
QS_UBL = QS_UBH + ROWS_MAX  # and downward (a magnitude)
QS_TH = QS_UBL + ROWS_MAX  # this period's step * upper bound of each scaled row
QS_TL = QS_TH + ROWS_MAX  # and step * lower bound
QS_RC = QS_TL + ROWS_MAX  # corrected row errors
QS_FC = QS_RC + P_MAX  # corrected free response
QS_ZU = QS_FC + P_MAX  # unconstrained moves
QS_Z = QS_ZU + P_MAX  # moves at the extrapolated point
QS_V = QS_Z + P_MAX  # A' y
QS_SIZE = QS_V + P_MAX
