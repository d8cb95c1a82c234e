"""The paper's numbers (Cichella et al., 2017, Section 4), in one place [SI units].

Every default that comes from the paper is read from here; a module that restates one is a defect.
"""

GAIN = 1.1
"""k of Eq. (7) [1/s]."""
UAV_SPEED = 23.0
"""V_r of both scenarios [m/s]."""
UAV_SPEED_MIN = 18.0
"""V_r,min of Eq. (4) [m/s]."""
UAV_SPEED_MAX = 32.0
"""V_r,max of Eq. (4) [m/s]."""
TURN_RATE_MAX = 0.2
"""b of Eq. (13), and b_tr of Eq. (15) and the attacker's bound [rad/s]."""
SAFETY_DISTANCE = 50.0
"""d_sf [m]; also the NMAC distance of the built-in campaigns."""
DD = 40.0
"""d_d of Lemma 1 [m]."""
ETA0 = 0.2
"""eta(t1) of Section 4.1 [rad]."""
DETECTION_RADIUS = 1155.0
"""d(t1) of Section 4.1 [m]."""
