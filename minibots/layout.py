"""Row indices of the kernels' buffers (plain ints: numba folds them as constants).

Every buffer is struct-of-arrays: ``state[S_X]`` is the X coordinate of every robot.

    state   float64[S_COUNT, N]   continuous state (section 1) in SI units, world frame
    istate  int64[I_COUNT, N]     heading-logic mode and the control/noise countdowns
    rng     uint64[N, 4]          one xoshiro256** stream per robot (speed noise)
    command float64[C_COUNT, N]   what each robot is told to do (see C_*)
    diag    int64[D_COUNT, N]     counters, accumulated over advance() calls
    rec     float64[samples, R_COUNT, M]  trajectory samples of M recorded robots
    params  float64[P_COUNT]      packed parameters (params.pack)
"""

# ------------------------------------------------------------------ state rows
S_X, S_Y, S_PSI = 0, 1, 2            # CM position (m), yaw (rad, not wrapped)
S_VX, S_VY, S_OMEGA = 3, 4, 5        # CM velocity (m/s, world), yaw rate (rad/s)
S_TH_D, S_TH_E = 6, 7                # eccentric angles from the downward vertical (rad)
S_W_D, S_W_E = 8, 9                  # motor speeds (rad/s, signed)
S_INT_D, S_INT_E = 10, 11            # PI integrators (rad)
S_V_D, S_V_E = 12, 13                # held motor voltages (V)
S_EPS_D, S_EPS_E = 14, 15            # current speed-noise samples (fraction)
S_REF_D, S_REF_E = 16, 17            # speed references in force since the last tick (rad/s)
S_AX, S_AY = 18, 19                  # body-frame CM acceleration of the previous step (m/s^2)
S_PAX, S_PAY = 20, 21                # friction impulses of the previous step (N s, world,
S_PBX, S_PBY = 22, 23                # turned with the body by its last yaw step): the PGS
                                     # warm start
S_PCX, S_PCY = 24, 25
S_NA, S_NB, S_NC = 26, 27, 28        # leg normal forces of the last step (N)
# cos and sin of theta_D, theta_E and psi: set from the angles at every control tick and
# advanced between ticks by the rotation of each step's increment (no libm call per step)
S_COS_D, S_SIN_D, S_COS_E, S_SIN_E, S_COS_PSI, S_SIN_PSI = 29, 30, 31, 32, 33, 34
S_UNLOADED = 35                      # 1.0 if a leg unloaded since the last sample
S_QUICK = 36                         # 1.0 if the last friction solve took at most one sweep
S_COUNT = 37

STATE_NAMES = ("X", "Y", "psi", "VX", "VY", "omega", "theta_D", "theta_E", "omega_D",
               "omega_E", "I_D", "I_E", "V_D", "V_E", "eps_D", "eps_E", "ref_D", "ref_E",
               "a_x", "a_y", "P_Ax", "P_Ay", "P_Bx", "P_By", "P_Cx", "P_Cy", "N_A", "N_B",
               "N_C", "cos_D", "sin_D", "cos_E", "sin_E", "cos_psi", "sin_psi", "unloaded", "quick")

# ------------------------------------------------------------------ integer state rows
I_MODE = 0        # heading logic: TRANSLATE or ROTATE
I_TICK = 1        # integration steps left before the next control tick (0: tick now)
I_NOISE = 2       # control ticks left before the next noise draw (0: draw at the next tick)
I_COUNT = 3

TRANSLATE, ROTATE = 0, 1

# ------------------------------------------------------------------ command rows
# chi = NaN: the robot follows the signed references (ref_D, ref_E) directly (a motion
# pattern). Otherwise the heading logic of section 4.3 steers it to world heading chi (rad)
# with speed omega_translate while translating and omega_rotate while turning.
C_REF_D, C_REF_E, C_CHI, C_W_TRANSLATE, C_W_ROTATE = 0, 1, 2, 3, 4
C_COUNT = 5

# ------------------------------------------------------------------ diagnostic counters
D_STEPS = 0       # integration steps taken
D_UNLOADED = 1    # steps with a leg unloaded (N_k < 0 before the split, section 2.4)
D_HOP = 2         # steps with total normal force <= 0 (outside the model's validity)
D_SWEEPS = 3      # PGS sweeps, summed
D_SWEEP_CAP = 4   # steps whose PGS stopped at the sweep cap without converging
D_STICK = 5       # steps solved exactly by the all-legs-stick test (no PGS sweep)
D_JACOBI = 6      # steps whose first sweep was certified by the Jacobi check (dynamics.py)
D_COUNT = 7

# ------------------------------------------------------------------ record rows
R_X, R_Y, R_PSI, R_W_D, R_W_E, R_NA, R_NB, R_NC, R_UNLOADED = range(9)
R_COUNT = 9
RECORD_NAMES = ("X", "Y", "psi", "omega_D", "omega_E", "N_A", "N_B", "N_C", "unloaded")

# ------------------------------------------------------------------ packed parameters
# params.pack() writes these; the kernels read them once per robot and call.
P_DT = 0              # integration step (s)
P_M = 1               # eccentric mass per motor (kg)
P_R = 2               # eccentricity (m)
P_G = 3               # gravity (m/s^2)
P_MP = 4              # platform mass M - 2m (kg)
P_H = 5               # motor-axis height (m)
P_D = 6               # |y| of the eccentric-load plane (m)
P_ZC = 7              # CM height (m)
P_CX = 8              # CM offset x (m)
P_CY = 9              # CM offset y (m)
P_IZ = 10             # yaw inertia (kg m^2)
P_KE = 11             # back-emf constant (V s/rad)
P_KT = 12             # torque constant (N m/A)
P_RES = 13            # armature resistance (ohm)
P_JM = 14             # rotor + eccentric inertia (kg m^2)
P_BM = 15             # viscous motor loss (N m s)
P_CM = 16             # Coulomb motor loss (N m)
P_VMAX = 17           # supply voltage (V)
P_KP = 18             # PI gain (V s/rad)
P_KI = 19             # PI gain (V/rad)
P_TC = 20             # control period (s)
P_N_TICK = 21         # integration steps per control tick (integer valued)
P_N_NOISE = 22        # control ticks per noise draw (integer valued)
P_NOISE = 23          # half-width of the uniform speed noise (fraction)
P_PHASE_LOCK = 24     # 1.0 phase-locked, 0.0 free phase
P_LO = 25             # heading hysteresis, low (rad)
P_HI = 26             # heading hysteresis, high (rad)
P_REVERSE = 27        # 1.0 if reverse driving is allowed
P_MAX_SWEEPS = 28     # PGS sweep cap (integer valued)
P_TOL = 29            # PGS relative stop tolerance
P_LXA = 30            # leg lever r_k - c, body frame (m)
P_LYA = 31
P_LXB = 32
P_LYB = 33
P_LXC = 34
P_LYC = 35
P_MUA = 36            # Coulomb coefficients of legs A, B, C
P_MUB = 37
P_MUC = 38
P_INV_WA = 39         # 1 / (1/M_p + |rho_k|^2 / I_z) of legs A, B, C
P_INV_WB = 40
P_INV_WC = 41
P_G00 = 42            # G^-1 (section 2.4), row-major
P_G01 = 43
P_G02 = 44
P_G10 = 45
P_G11 = 46
P_G12 = 47
P_G20 = 48
P_G21 = 49
P_G22 = 50
# leg-unloading split when leg k is dropped: e = (l - j) / |l - j|, s_j = r_j . e, 1 / (s_l - s_j)
P_UA_EX = 51          # split when leg A is dropped: j = B, l = C
P_UA_EY = 52
P_UA_SJ = 53
P_UA_INV = 54
P_UB_EX = 55          # split when leg B is dropped: j = A, l = C
P_UB_EY = 56
P_UB_SJ = 57
P_UB_INV = 58
P_UC_EX = 59          # split when leg C is dropped: j = A, l = B
P_UC_EY = 60
P_UC_SJ = 61
P_UC_INV = 62
P_STICK = 63          # 1.0: try the exact all-legs-stick solution before PGS
P_JACOBI_MARGIN = 64  # 1 / (1 + r)^2 of the Jacobi check (params.jacobi_margin)
P_COUNT = 65
PARAM_NAMES = (
    'dt', 'm', 'r', 'g', 'mp', 'h', 'd', 'zc', 'cx', 'cy', 'iz', 'ke', 'kt', 'res',
    'jm', 'bm', 'cm', 'vmax', 'kp', 'ki', 'tc', 'n_tick', 'n_noise', 'noise',
    'phase_lock', 'lo', 'hi', 'reverse', 'max_sweeps', 'tol', 'lxa', 'lya', 'lxb',
    'lyb', 'lxc', 'lyc', 'mua', 'mub', 'muc', 'inv_wa', 'inv_wb', 'inv_wc', 'g00',
    'g01', 'g02', 'g10', 'g11', 'g12', 'g20', 'g21', 'g22', 'ua_ex', 'ua_ey', 'ua_sj',
    'ua_inv', 'ub_ex', 'ub_ey', 'ub_sj', 'ub_inv', 'uc_ex', 'uc_ey', 'uc_sj', 'uc_inv',
    'stick', 'jacobi_margin')
