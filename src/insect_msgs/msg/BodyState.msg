# Longitudinal state of the body (paper body axes: x forward, z down, pitch up positive),
# as perturbations from hover. header.stamp is simulated time.
std_msgs/Header header
uint64 step_index

uint64 wingbeat_index
float64 phase              # 0..1 within the current wingbeat

# Dimensional
float64 u_m_s              # forward velocity perturbation, m/s
float64 w_m_s              # downward velocity perturbation, m/s
float64 q_rad_s            # pitch rate, rad/s
float64 theta_rad          # pitch angle perturbation, rad
float64 x_m                # forward displacement (inertial), m
float64 z_m                # downward displacement (inertial), m

# Non-dimensional: velocities / U, q * c / U, lengths / c, time * U / c
float64 u_nd
float64 w_nd
float64 q_nd
float64 x_nd
float64 z_nd
float64 time_nd

# Deviation from the periodic (trim) orbit at the same wingbeat phase, non-dimensional: the
# disturbance state of the paper's Eq. 27 (du/U, dw/U, dq c/U, dtheta)
float64 du_nd
float64 dw_nd
float64 dq_nd
float64 dtheta_rad

string STATUS_OK="ok"
string STATUS_NONLINEAR="nonlinear"
string STATUS_DIVERGED="diverged"
string status              # one of the STATUS_* values

# DisturbanceEvent messages the dynamics node has published up to and including this step (their
# effective_step <= step_index). Events and states travel on different topics, whose arrival
# order a reader cannot rely on: a reader that needs a step's events holds the state until it
# has this many events (the estimator does).
uint32 events_applied
