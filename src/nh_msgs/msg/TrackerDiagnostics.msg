# Per-sample diagnostics of the adaptive velocity tracker (law 12).

std_msgs/Header header
string law
# Tracking error e = v_d - v.
float64[] tracking_error
# Reduced generalized force F commanded (before actuator mapping).
float64[] reduced_force
# Actuator efforts T actually published (after limits).
float64[] effort
# Norms of the adaptive elements f (vector), A and B (Frobenius).
float64 f_norm
float64 a_norm
float64 b_norm
# True when any effort was clipped at its limit (adaptation frozen).
bool saturated
# Published zero effort because state or v_d was older than the allowed age.
bool stale_input
# Running counters since start.
uint32 rejected_messages
uint32 stale_events
uint32 saturation_events
