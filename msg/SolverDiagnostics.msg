# Diagnostics of one MPC solve. header.stamp is the stamp of the odometry the solve used (the
# lockstep simulator matches it to its control period); header.frame_id is "world".
Header header

# Ipopt outcome: "solved", "acceptable", "budget_hit", "infeasible", "failed", or "stale_odometry"
# / "invalid_odometry" when the node commanded zero thrust without solving.
string status
# Wall time of the solve [ms].
float64 solve_ms
# Wall time from the odometry pairing to the command being published [ms].
float64 latency_ms
# System (wall) clock at the odometry pairing and right after the command was published [s since
# the epoch]; with the publisher's own wall times they split a period's answer time into transport
# to the node, the node's work and transport back (the processes share the machine's clock).
float64 wall_start
float64 wall_end
# Ipopt iterations.
int32 iterations
# Optimal cost J of docs/ocp.md (NaN if no solution).
float64 cost
# Control period the solve had to fit into [s].
float64 period
# True when latency_ms exceeded the control period.
bool deadline_missed
# True when the command sent is the fallback rather than u_0 of this solve.
bool used_fallback
# Largest FOV constraint value over the horizon [m]; > 0 means a predicted step is outside a FOV.
float64 max_fov_violation
# Prediction mode used: "fixed" or the predictor name.
string predictor
# τ̂, the AUV body wrench the offset-free MPC held over this horizon (Fx, Fy, Fz [N], Mx, My, Mz
# [N·m], AUV body frame); zeros when offset_free is off or before the estimate has history.
float64[6] wrench_estimate
# True when τ̂ paired this odometry interval with the simulator's thrust feedback
# (auv/thrust_feedback); false when it assumed the previous command (no feedback for the interval,
# ~thrust_feedback off, or offset_free off).
bool thrust_feedback_used

# Where the command came from: "solution" (u_0 of this solve), "plan" (the last usable plan's input
# for this period, a fallback within degradation.max_plan_age), "stabilising" (the stabilising
# law: degraded, docs/ocp.md#compute-pressure) or "recovery" (the stabilising law flying the AUV
# back into the attitude envelope: degraded, docs/ocp.md#attitude-recovery).
string command_source
# Consecutive fallbacks up to and including this period (0 when this one is not).
int32 fallback_chain
# The time the measured states were predicted over before the solve (delay compensation) [s].
float64 compensated_delay
# Entries of the solver's first input u_0 beyond the thrust bounds (by more than 1e-6 N) before the
# node clamped the command into them; 0 when the command is not this solve's u_0.
int32 plan_bound_violations
