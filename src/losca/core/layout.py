"""Index layout of the flat arrays the kernels work on.

A scenario is lowered to one float64 parameter vector ``p`` (indices ``P_*``) and one state vector
``x`` (indices ``X_*``); the kernels read them by these compile-time constants. Mode codes are stored
as floats in ``p`` and compared after ``int()``.
"""

# ---- state vector x -------------------------------------------------------------------------
X_XR = 0  # UAV east position x_r [m]
X_YR = 1  # UAV north position y_r [m]
X_PSIR = 2  # UAV heading psi_r [rad]
X_XO = 3  # obstacle x_o [m]
X_YO = 4  # obstacle y_o [m]
X_PSIO = 5  # obstacle heading psi_o [rad]
X_XVT = 6  # virtual target x_vt [m]
X_YVT = 7  # virtual target y_vt [m]
X_PSIVT = 8  # virtual target heading psi_vt [rad]
NX = 9

# ---- mode codes -----------------------------------------------------------------------------
TASK_STRAIGHT = 0  # constant speed, omega_tr = constant (usually 0)
TASK_VIRTUAL_TARGET = 1  # tracking laws (14), (15)

OBSTACLE_STATIC = 0
OBSTACLE_STRAIGHT = 1
OBSTACLE_TURN_SCHEDULE = 2  # piecewise-constant turn rate at constant speed
OBSTACLE_ATTACKER = 3  # pursuit laws of Section 4.2

LAW_NONE = 0
LAW_PAPER = 1  # omega_ca = -k eta_s, Eq. (7); side s = +1 obstacle on the left, -1 mirrored
LAW_BIASED = 2  # omega_ca = -k (eta_s + s beta): drives eta_s to -s beta, so that d_dot > 0 (static)
LAW_ADAPTIVE = 3  # biased, with beta raised while the filtered bearing rate is small (collision course)
LAW_FULL_INFO = 10  # codes from here on are full-information baselines (true relative state)
LAW_VELOCITY_OBSTACLE = 10  # FULL-INFO: heading nearest the current one outside the collision cone
LAW_MVP = 11  # FULL-INFO: modified voltage potential (BlueSky's MVP), heading-only resolution

SIDE_FIXED = 0  # the law's configured side
SIDE_SHORTEST = 1  # at activation, the side that needs the smaller turn
SIDE_PASS_BEHIND = 2  # at activation, the side that passes behind the obstacle (sign of lambda_dot)

SWITCH_NEVER = 0
SWITCH_TIME = 1  # on for t_on <= t < t_off
SWITCH_DETECTION = 2  # acquire at d <= R_acq, release at d > R_rel (unless latched)

# ---- parameter vector p ---------------------------------------------------------------------
P_DT = 0  # control period [s]
P_TASK = 1
P_VR = 2  # UAV speed for the straight task [m/s]
P_VR_MIN = 3
P_VR_MAX = 4
P_OMEGA_MAX = 5  # total turn-rate bound b in |omega_r| <= b, Eq. (13) [rad/s]
P_OMEGA_TR = 6  # constant omega_tr of the straight task [rad/s]
P_VT_SPEED = 7  # V_vt [m/s]
P_VT_RATE = 8  # omega_vt [rad/s]
P_ETA_V = 9  # eta_v of Eq. (14)
P_ETA_OMEGA = 10  # eta_omega of Eq. (15)
P_M_GAIN = 11  # m of Eq. (15)
P_BTR = 12  # b_tr of Eq. (15) [rad/s]
P_LAW = 13
P_K = 14  # gain k of Eq. (7) [1/s]
P_SIDE = 15  # +1 paper side (obstacle on the left), -1 mirrored
P_SWITCH = 16
P_T_ON = 17  # [s]
P_T_OFF = 18  # [s], inf for latched
P_R_ACQ = 19  # [m]
P_R_REL = 20  # [m]
P_LATCHED = 21  # 1.0 latched, 0.0 release with hysteresis
P_OBSTACLE = 22
P_VO = 23  # obstacle speed (static/straight/turn schedule) [m/s]
P_VO_MIN = 24  # attacker speed limits [m/s]
P_VO_MAX = 25
P_BO = 26  # attacker turn-rate bound [rad/s]
P_ETA_VO = 27  # attacker speed gain
P_ETA_WO = 28  # attacker turn gain
P_STOP_RANGE = 29  # early stop: range opening beyond this [m] (inf: never)
P_STOP_AFTER = 30  # early stop allowed only from this time on [s]
P_STOP_DISTANCE = 31  # early stop: range below this (a collision) [m] (0: never)
P_PATH_X = 32  # nominal path for the cross-track deviation: a point of the line, or the circle's centre [m]
P_PATH_Y = 33
P_PATH_UX = 34  # line direction (unit vector), unused for a circle
P_PATH_UY = 35
P_PATH_RADIUS = 36  # circle radius [m]; 0 for a straight line
P_COAST = 37  # 1.0: while nothing can change, cover many holds by one exact hold (see engine.coast_holds)
P_SIDE_POLICY = 38
P_BETA = 39  # bias angle beta [rad]
P_ADAPT_GAIN = 40  # adaptive law: beta (1 + gain exp(-|lambda_dot| / rate))
P_ADAPT_RATE = 41  # [rad/s]
P_COAST_TIME = 42  # coast policy: dead-reckon the last bearing this long, then omega_ca = 0 [s]
P_RATE_TAU = 43  # time constant of the bearing-rate filter [s]
P_THREAT_RATE = 44  # threat test: activate only while |filtered lambda_dot| <= this (0: off) [rad/s]
P_PROTECT_RADIUS = 45  # full-info baselines: protected radius [m]
P_HEADING_GAIN = 46  # full-info baselines: heading-error gain [1/s]
P_NOISE = 47  # sensor: Gaussian bearing noise (1 sigma) [rad]
P_SENSOR_BIAS = 48  # sensor: bearing bias [rad]
P_FOCAL_PX = 49  # sensor: focal length in pixels (0: no quantisation)
P_PAN_LIMIT = 50  # sensor: gimbal pan limit [rad]
P_SLEW_RATE = 51  # sensor: gimbal slew rate [rad/s]
P_HALF_FOV = 52  # sensor: camera half field of view [rad]
P_FRAME_DT = 53  # sensor: frame period [s] (0: every control step)
P_LATENCY = 54  # sensor: latency [s]
P_DROPOUT = 55  # sensor: stationary fraction of dropped frames
P_BURST = 56  # sensor: mean dropout burst length [frames] (1: independent)
NP = 57

# ---- parameter groups handed to the hot functions (tuples of floats: numba passes them by value,
# whereas every array argument costs a reference-count round trip per call) ---------------------
# law tuple: what an LOS-only law may know besides time, heading and bearing
LAW_CODE = 0
LAW_K = 1
LAW_SIDE = 2
LAW_SIDE_POLICY = 3
LAW_BETA = 4
LAW_ADAPT_GAIN = 5
LAW_ADAPT_RATE = 6
LAW_COAST_TIME = 7
LAW_RATE_TAU = 8
LAW_THREAT_RATE = 9
# law state (the law's own memory, built from its measurements only)
LS_SIDE = 0  # side in use
LS_ACTIVE = 1  # 1 once a side has been chosen for the current activation
LS_STAMP = 2  # time stamp of the last bearing [s] (-inf: none yet)
LS_BEARING = 3  # last bearing [rad]
LS_RATE = 4  # filtered bearing rate [rad/s]
LS_COUNT = 5  # bearings received
# sensor tuple
SEN_NOISE = 0
SEN_BIAS = 1
SEN_FOCAL_PX = 2
SEN_PAN_LIMIT = 3
SEN_SLEW_RATE = 4
SEN_HALF_FOV = 5
SEN_FRAME_DT = 6
SEN_LATENCY = 7
SEN_DROPOUT = 8
SEN_BURST = 9
SEN_R_ACQ = 10
SEN_R_REL = 11
# switch tuple
SW_MODE = 0
SW_T_ON = 1
SW_T_OFF = 2
SW_LATCHED = 3
# UAV tuple
UAV_TASK = 0
UAV_SPEED = 1
UAV_SPEED_MIN = 2
UAV_SPEED_MAX = 3
UAV_OMEGA_MAX = 4
UAV_OMEGA_TR = 5
UAV_VT_SPEED = 6
UAV_VT_RATE = 7
UAV_ETA_V = 8
UAV_ETA_OMEGA = 9
UAV_M_GAIN = 10
UAV_BTR = 11
# obstacle tuple
OBS_KIND = 0
OBS_SPEED = 1
OBS_SPEED_MIN = 2
OBS_SPEED_MAX = 3
OBS_OMEGA_MAX = 4
OBS_ETA_V = 5
OBS_ETA_OMEGA = 6

# ---- recorded time-series columns -----------------------------------------------------------
RECORD_COLUMNS = (
    "t",
    "x_r",
    "y_r",
    "psi_r",
    "v_r",
    "x_o",
    "y_o",
    "psi_o",
    "v_o",
    "x_vt",
    "y_vt",
    "psi_vt",
    "lambda",
    "eta",
    "d",
    "omega_tr",
    "omega_ca",
    "omega_r",
    "omega_o",
    "switch",
    "bearing",
    "bearing_stamp",
)
NR = len(RECORD_COLUMNS)

# ---- summary vector returned by the kernel ---------------------------------------------------
S_MIN_D = 0  # minimum distance [m]
S_T_MIN_D = 1  # time of the minimum distance [s]
S_STEPS_ON = 2  # number of control steps with avoidance on
S_STEPS = 3  # number of control steps flown (fewer than asked after an early stop)
S_MAX_DEVIATION = 4  # maximum cross-track deviation from the nominal path, at the samples [m]
S_PATH_LENGTH = 5  # UAV path length flown [m]
S_FIRST_ON = 6  # time the avoidance first switched on [s] (inf: never)
S_HOLDS = 7  # holds integrated one by one (S_STEPS less the holds covered by coasting)
S_EXTRA_PATH = 8  # path length flown less the progress along a straight nominal path [m] (NaN: curved)
NS = 9
