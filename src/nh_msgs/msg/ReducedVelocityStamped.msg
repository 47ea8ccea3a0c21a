# Desired reduced velocity v_d and its total time derivative, computed by the
# kinematic stabilizer from the state whose stamp is in header.stamp.
# Units follow the system's reduced velocity (m/s, rad/s).

uint8 STATUS_OK = 0
# State is within the configured margin of the chart's singular set: v_d is zero.
uint8 STATUS_SINGULAR = 1
# Input state was rejected (non-finite, stale, inconsistent): v_d is zero.
uint8 STATUS_INVALID_STATE = 2

std_msgs/Header header
# Seed system name (two_wheel, car, hopping, space).
string system
# Kinematic law that produced v_d (rho_exponential, smooth_time_varying, ...).
string law
uint8 status
# Desired reduced velocity v_d, in the order of the system's reduced velocity names.
float64[] v_d
# Total derivative d(v_d)/dt along the measured motion.
float64[] vdot_d
# Homogeneous norm of the chained-form state (distance to the goal).
float64 rho
# True when rho <= eps (Theorem 1 smoothing region).
bool inside_eps_ball
# Chained-form coordinates z(x) of the state, for analysis.
float64[] z
