# The closed loop identified online from one run with the control inputs known (the stability
# estimator with a flight controller; insect_stability.closed_loop_identification,
# docs/node_graph.md "Online identification"). Published once per wingbeat once the fit is
# possible. Eigenvalues in U/c (non-dimensional: lambda c / U). header.stamp is simulated time.
std_msgs/Header header
string insect

# The control law the estimator was told (its parameters) and checked against every control
string design                    # "paper" or "lqr"
uint32 delay_wingbeats
string[] inputs                  # the inputs the law drives (dPhi, dphibar, dalpha1, dalpha2)
float64 dither_rad               # the law's known excitation; 0: none (then no open-loop A, below)
bool law_verified                # every control received so far equals the law's output for the states received

# The data: stroboscopic deviations x_0 .. x_W (phase 0) and the applied inputs u_0 .. u_W
uint64 wingbeat_index            # W
uint32 n_transitions             # transitions in the fit (those holding a disturbance left out)
uint32 n_events                  # disturbances inside the data
uint32 regressor_rank
float64 relative_residual        # of the fit x_{k+1} = Phi x_k + Gamma_prev u_{k-1} + Gamma u_k (+ Gamma_next u_{k+1})
float64[4] fit_r2                # per state row (du, dw, dq, dtheta)
bool converged

# Closed loop: the identified model with the law. Its eigenvalues with |z| >= 0.1 per wingbeat,
# each matched to the design's (the same order), and |identified - design| / |design|
float64[] closed_real_uc
float64[] closed_imag_uc
float64[] design_real_uc
float64[] design_imag_uc
float64[] relative_difference
uint32 closed_matrix_size        # n: closed_matrix is n x n, row-major (control.sampled_closed_loop's state)
float64[] closed_matrix

# Open loop: A = logm(Phi_o) / T of the four-term fit, the plant. Identified only with a dither
# (open_loop_identified); without one the inputs are the law's function of the states and A is
# not identifiable from the run: a_open_nd is NaN, open_* are empty, and only a_absorbed_nd
# (logm(Phi) / T with the u_{k+1} term absorbed, not the plant's A) is given
bool open_loop_identified
float64[16] a_open_nd            # row-major, state order (du, dw, dq, dtheta), time in c/U
float64[] open_real_uc
float64[] open_imag_uc
float64[16] a_absorbed_nd
string note                      # what the open-loop part means for this run (dither or not)
