# The flight controller's control inputs for one wingbeat (Sun & Wang 2007, J Exp Biol
# 210:2714-2722; docs/control.md): changes of the wing kinematics from trim, in rad. The
# kinematics node applies them to wingbeat `wingbeat_index`, blended in over the pronation
# centred on that wingbeat's start (phase -f/2 .. +f/2, f the flip fraction).
# header.stamp is the simulated time of the body state the control was computed from.
std_msgs/Header header

uint64 wingbeat_index            # the wingbeat the inputs apply to
uint64 measured_wingbeat_index   # the body state used was that at the start of this wingbeat
bool measured                    # false: a zero control sent before any measurement (the delay's first wingbeats)

# The applied inputs (after the limits), rad
float64 stroke_amplitude_rad     # dPhi: stroke amplitude
float64 mean_stroke_rad          # dphibar: mean stroke angle (positive: toward the tail)
float64 alpha_equal_rad          # dalpha1: equal change of the down- and upstroke angles of attack
float64 alpha_differential_rad   # dalpha2: downstroke angle of attack up, upstroke down

# The control law's output before the limits, same order (dPhi, dphibar, dalpha1, dalpha2), rad
float64[4] unsaturated_rad
bool[4] saturated                # true where the limit cut the input this wingbeat
float64 input_limit_rad          # |input| <= this
uint64 saturated_wingbeats       # wingbeats so far with at least one input at its limit

string design                    # "paper" or "lqr"
