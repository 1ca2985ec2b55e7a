# Docking NMPC (the OCP is docs/ocp.md; the targets docs/scenarios.md#targets). Loaded by
# auv_docking::loadMpcSettings(). Every key is required; a missing, misspelt, mistyped or
# out-of-range value is an error naming the key and the value. bench/casadi_nmpc.py (the CasADi
# comparator) reads the same values from the bench_nmpc dump, so both sides solve the same problem
# with the same tolerances.
mpc:
  # Prediction horizon ph [steps]. Thesis §6.4: 25 steps of 0.02 s = 0.5 s of look-ahead.
  horizon: 25
  # Control horizon ch [steps], 1 <= ch <= ph; inputs beyond it are held, u_i = u_{ch-1} (4.5).
  control_horizon: 15
  # MPC step [s]; also the control period of the loop (50 Hz).
  dt: 0.02
  # Discretisation of the MPC model (4.2) over one step (4.4): euler (the thesis's) or rk4.
  integrator: euler
  # Prediction model (docs/model.md): fossen = the full Fossen model (2.5) (Coriolis and
  # added-mass coupling, linear and smoothed quadratic damping, restoring wrench, and the
  # offset-free wrench estimate below); thesis = the thesis's reduced model (4.2) (diagonal mass,
  # linear damping, no Coriolis), kept for the reproduction rows of the chapter-6 grid.
  model: fossen
  # δ of the smoothed quadratic damping ψ(ν)_i = ν_i sqrt(ν_i² + δ²) (fossen), which makes the
  # Hessian exist at ν_i = 0 [m/s, rad/s]. > 0. The simulator keeps the exact |ν|ν.
  damping_smoothing: 0.01
  # Offset-free MPC (fossen only): τ̂, the AUV's unmodelled body wrench (currents, model error),
  # estimated by windowed least squares from its odometry and the thrust that acted between
  # consecutive samples (the same estimator as the DS predictor's) and held constant over the
  # horizon. That thrust is the plant's thrust feedback where there is one (the in-process loop;
  # auv/thrust_feedback through ROS, README.md#nodes-and-topics), else the previous command,
  # which is only right when commands land at the odometry instants. It removes the steady
  # offset an unknown constant wrench leaves (test/mpc/test_offset_free.cpp).
  offset_free:
    enabled: true
    # Window of AUV odometry used for the estimate [s]. > 0.
    estimation_window: 0.5
    # Tikhonov regularisation of the estimate (relative; pulls it toward 0). >= 0.
    estimation_regularisation: 1.0e-6

  # Cost (4.3), docs/ocp.md. No factor 1/2 anywhere.
  weights:
    # Q: stage weights of (x_i - r_i), i = 1..ph [1/m², 1/rad², s²/m², s²/rad²].
    # docs/decisions.md#optimal-control-problem: the pose at every step, pitch most.
    q_diag: [1, 1, 1, 3, 8, 4, 0, 0, 0, 0, 0, 0]
    # Q_t: terminal weights of (x_ph - r_ph): the velocities at the end (same units).
    qt_diag: [0, 0, 0, 0, 0, 0, 1.4, 1.4, 1.4, 1.4, 1.4, 1.4]
    # S: weights of the input increments (u_{i+1} - u_i) [1/N²].
    s_diag: [1, 1, 1, 1, 1, 1, 1, 1]
    # ε of ε Σ u_iᵀu_i over all ph steps [1/N²]. >= 0. The 6×8 TCM has a 2-D null space, so
    # without it the thrusts are not unique (docs/decisions.md). It must stay small: over a
    # 0.5 s horizon a thrust moves the AUV very little, so ε trades position error against thrust
    # magnitude, and a larger ε leaves a steady offset wherever a force must be held (a heavy
    # AUV, following a sinking DS): see the "input weight" rows of results/evaluation.md.
    input_weight: 1.0e-6

  # Co-visibility (4.6)-(4.9), docs/model.md#co-visibility.
  constraints:
    # The AUV centre inside the DS camera pyramid at every step (linear in the AUV position).
    ds_fov: true
    # The DS centre inside the AUV camera pyramid at every step (nonlinear in the attitude).
    auv_fov: true
    # Soft constraints: one slack >= 0 per FOV row with an exact L1 penalty, so that the MPC still
    # returns a sensible command when a constraint cannot hold (the thesis's future work).
    soft: true
    # ρ, the L1 penalty per metre of violation [1/m]. Exact when larger than the rows' multipliers;
    # 1000 is two orders above those seen in the docking scenarios. > 0.
    soft_penalty: 1000.0
    # Margin by which the MPC narrows both camera pyramids' half-angles [deg], in [0, 20): the
    # plan keeps the other vehicle this far inside, so that the true states, which the plan only
    # approximates, stay inside the real pyramids (measured on the ground truth:
    # results/evaluation.md, results/mismatch/montecarlo.md). A plant lighter than the model
    # (plant mismatch) overshoots the plan by a few degrees; 3 deg keeps such runs inside.
    fov_margin_deg: 3.0
    # Approach corridor (docs/physical_docking.md#approach-corridor): the AUV connector, the
    # probe's tip, inside a round region on the DS funnel's axis at the steps step_spacing apart
    # (below), always with L1 slacks, so that the probe reaches the funnel's mouth inside its rim. Its radius is
    # throat_radius at the throat, (mouth_radius - probe_radius - margin) at the mouth, and grows
    # with the square of the distance along the axis.
    approach_corridor:
      enabled: true
      # Radius at the throat [m], in [1e-4, 1], below the radius at the mouth. Wider than the
      # funnel's throat: the funnel's wall guides the last centimetres, and the MPC sees the
      # connector's offset only as well as the odometry gives it.
      throat_radius: 0.04
      # The radius at the throat instead of throat_radius when the MPC's DS state is the camera's
      # estimate (localization camera) [m], in [1e-4, 1], below the radius at the mouth. The
      # filtered estimate is smooth, like an exact DS state: a connector a few centimetres off
      # the axis stays inside a wide throat without the cost pulling it in, and meets the funnel's
      # wall; a narrower throat centres it before the mouth (docs/camera.md#corridor).
      camera_throat_radius: 0.025
      # Clearance inside the funnel's rim at the mouth [m], in [0, 1].
      margin: 0.01
      # Closing speed of the connector along the funnel axis allowed at the throat [m/s], in
      # [0.001, 10]; below the latch speed (vehicle collision.latch.speed), so that the probe is
      # slow enough to latch when it arrives.
      throat_speed: 0.15
      # Growth of the allowed closing speed with the distance along the axis [1/s], in [0, 100]:
      # v_allowed = throat_speed + speed_gain * distance.
      speed_gain: 1.0
      # L1 penalty of the corridor rows' slacks in soft mode (per metre and per m/s), > 0.
      penalty: 1000.0
      # Time between the horizon steps the rows constrain [s], in [0, 10]: steps ph, ph - k,
      # ph - 2k, ... counted back from the last, k = round(step_spacing / dt) within [1, ph]
      # (0 = every step). Both rows are smooth in time, so a subset of the steps shapes the plan
      # like every step, and the solves need fewer Ipopt iterations; 0.2 s (steps 25, 15 and 5 at
      # dt = 0.02 s) still leads the fixed-goal runs into the funnel, where constraining only
      # steps 25 and 10 did not (docs/physical_docking.md#approach-corridor).
      step_spacing: 0.2
      # How far past the DS connector, along the funnel axis toward the hull, the references put
      # the AUV connector [m], in [0, 0.1] and below throat_speed / speed_gain: the seat stops the
      # probe at the connector, so the approach ends pushing through the latch sphere (radius
      # vehicle collision.latch.radius) instead of hovering at its centre, where a DS estimate
      # that is a few centimetres short along the line of sight (the camera's) holds the probe
      # just outside it. 0 = aim at the connector, as a scenario without physical_docking does
      # (no seat; docs/physical_docking.md#insertion).
      insertion_depth: 0.03
      # Radial distance of the AUV connector from the funnel's axis at which the depth has faded
      # to 0 [m], >= 0: the depth used is insertion_depth * max(0, 1 - rho / this), rho on the
      # MPC's states. Off the axis the probe rests on the funnel's wall, and an aim point past the
      # connector would press it into the wall instead of letting the cone centre it. 0 = the
      # full depth everywhere.
      insertion_fade_radius: 0.05
    # Attitude envelope (docs/ocp.md#attitude-envelope): the plan keeps |roll| <= max_roll_deg and
    # |pitch| <= max_pitch_deg at every step, as rows phi^2 - phi_max^2 <= s, theta^2 - theta_max^2
    # <= s with L1 slacks s >= 0 (a start outside the envelope is allowed and pays for its
    # excess). Without it the plan may roll the AUV to sway on its vertical thrusters, which loses
    # the DS camera and, near 90 deg of pitch, meets the Euler angles' singularity. A BlueROV2
    # pilot docks within 15-20 deg; results/montecarlo.md has the peak angles on the true plant.
    # Where the docked pose itself (the station) rolls or pitches beyond a limit, the envelope at
    # that step widens to it (reference_margin_deg), so that a tilted station can still be docked.
    attitude:
      enabled: true
      # Limits [deg], in (0, 90).
      max_roll_deg: 15.0
      max_pitch_deg: 15.0
      # L1 penalty of the slacks [1/rad^2], > 0.
      penalty: 1000.0
      # Where the station tilts, the envelope at a step is max(limit, |docked pose's angle| +
      # reference_margin_deg) [deg], in [0, 45): room to align with the station's tilt and
      # follow it, instead of an envelope that ends exactly at the angle docking needs.
      reference_margin_deg: 5.0
      # The widest the envelope widens to follow the station [deg], in [the larger limit, 90).
      # A station tilted further (knocked, tipped by a hard contact) is not followed: the
      # envelope and the recovery hold the AUV within this angle, and docking waits for the
      # station to right itself (station.r_b in the vehicle file).
      follow_limit_deg: 25.0
      # Attitude recovery (docs/ocp.md#attitude-recovery), on the state the command acts on: when
      # |roll| or |pitch| exceeds the envelope's bound at the first step by more than
      # recovery_margin_deg [deg, in [0, 45)], the stabilising law (degradation) levels and brakes
      # the AUV until both angles are back within the bound, whatever the solver returned; the
      # solves go on meanwhile. It catches what the soft envelope cannot: an interrupted iterate
      # under compute pressure, a plan flown open loop, a disturbance. Needs enabled.
      recovery: true
      recovery_margin_deg: 3.0

  # Delay compensation (docs/ocp.md#delay-compensation): before each solve the measured AUV state
  # is predicted forward from its stamp to the time the command takes effect, on the MPC model
  # under the commands applied in between, and the DS state with the DS predictor. Through ROS
  # that time is the node's clock at the solve's start plus extra_latency_ms; in-process it is the
  # control instant (the loop's odometry delay) plus extra_latency_ms.
  delay_compensation:
    enabled: true
    # Latency from the solve's start to the command acting, beyond the odometry's age [ms], in
    # [0, 10000].
    extra_latency_ms: 0.0

  # Compute pressure (docs/ocp.md#compute-pressure): a solve that does not converge within
  # time_budget_ms is interrupted; its command is used when the iterate is consistent and near
  # enough to converged (max_interrupted_error), else the period is a fallback (so is a solve
  # stopped before its first iteration). The next solve starts from the interrupted iterate
  # (primal and dual, shifted), so that the optimiser goes on where it stopped. A fallback flies
  # the last usable plan for at most max_plan_age periods; past that a stabilising law levels the
  # AUV and brakes it, and mpc/docking_status reports degraded. While budget hits persist, the
  # horizon is shortened.
  degradation:
    # Consecutive fallbacks that may fly the last plan [periods], >= 0; never more than
    # control_horizon - 1 (a plan is not flown past its control horizon).
    max_plan_age: 5
    # An interrupted solve's command is used only if its iterate's scaled NLP error (what tol
    # measures) is at most this; a less converged iterate only seeds the next solve. > 0.
    max_interrupted_error: 100.0
    # The horizon while the budget is tight [steps], >= 0 (0, or not below horizon: never): after
    # reduce_after consecutive budget hits the same OCP is solved over reduced_horizon steps (the
    # control horizon scaled alike), less work per iteration, until restore_after consecutive
    # reduced solves converged within half the budget. Each switch warm-starts the other horizon
    # from the current plan. A shorter reduced horizon fits a tighter budget but sees less of the
    # approach and docks more slowly (results/budget8/montecarlo.md runs the default).
    reduced_horizon: 18
    reduce_after: 3
    restore_after: 25
    # The stabilising law: roll/pitch PD toward level [N m/rad, N m s/rad] and a brake on the body
    # velocities [N s/m, N m s/rad], mapped to the thrusters by the TCM's least-squares inverse;
    # each >= 0.
    attitude_gain: 40.0
    attitude_damping: 10.0
    velocity_damping: 40.0

  # DS motion prediction (3.2)-(3.3), docs/ocp.md#pipeline step 3.
  prediction:
    # true: dynamic goal (the DS predicted over the horizon); false: fixed goal (3.2).
    predict: true
    # Predictor when predict is true: free_drift (the thesis's (3.3), zero input) or
    # disturbance_aware (the wrench estimated from recent DS odometry); fixed = repeat the state.
    predictor: disturbance_aware
    # RK4 sub-steps per MPC step of the DS prediction. >= 1.
    substeps: 1
    # Window of DS odometry used to estimate the disturbance wrench [s].
    estimation_window: 0.5
    # Tikhonov regularisation of the wrench least squares (pulls the estimate toward 0). >= 0.
    estimation_regularisation: 1.0e-6

  # Ipopt 3.11 (options set once; the same TNLP object is re-solved every period).
  solver:
    # exact: the hand-written Hessian of the Lagrangian (a Newton step per iteration, ~5 iterations
    # from a warm start); lbfgs: Ipopt's limited-memory approximation (cheaper iterations, many
    # more of them, and poor after a shift because the memory is lost every solve).
    hessian: exact
    # Convergence tolerance of the scaled NLP error. 1e-6 is far below what moves the first input
    # (the loop re-solves 50 times a second and only u_0 is applied); 1e-8 (Ipopt's default) costs
    # 1-2 more iterations for no change in the command. > 0.
    tol: 1.0e-6
    # "Acceptable" tolerance: a solve that stalls just above tol but is this close is used.
    acceptable_tol: 1.0e-4
    # Consecutive acceptable iterations before stopping at the acceptable level.
    acceptable_iter: 3
    # Iteration limit per solve: a warm-started solve needs ~5-10; beyond 50 something is wrong and
    # the fallback command is safer than waiting.
    max_iter: 50
    # Barrier update. adaptive (Mehrotra-type oracle: mu from the current complementarity) with
    # the primal-dual warm start below converges in ~2 iterations, because the shifted solution
    # is already nearly complementary; monotone (Fiacco-McCormick) from the same start needed 3
    # with the same accuracy (cost within 1e-8 of a tol = 1e-8 solve either way).
    mu_strategy: adaptive
    # Initial barrier parameter. Ipopt's default 0.1 is for cold starts; 1e-3 keeps a warm start
    # near its (nearly complementary) point on the first iteration. > 0.
    mu_init: 1.0e-3
    # primal_dual: also shift the multipliers of the previous solution (warm_start_init_point =
    # yes); primal: shift only the primal solution.
    warm_start: primal_dual
    # true: the warm start's states are re-simulated from the measured x_0 under the shifted
    # inputs (the MPC model), so the guess meets every dynamics row despite model mismatch; false:
    # the previous plan's states, shifted. On the ODE plant it shortens the slow solves of the
    # approach phase at the same docking times (results/bench.md, "Iterations").
    warm_start_rollout: true
    # bound_push / bound_frac (and the warm-start versions): how far the initial point is moved
    # into the interior of the bounds. Ipopt's 1e-2 would move saturated thrusts by 0.4 N every
    # solve; 1e-4 keeps the warm start where it was. In (0, 0.5].
    bound_push: 1.0e-4
    # Lower limit of the initial bound multipliers in a primal-dual warm start. The shifted
    # multipliers of inactive bounds (thrusts inside their limits, slacks of inactive rows) are
    # far smaller than Ipopt's 1e-3; raised to it, or to 1e-4, they cost the solves
    # iterations, most where the approach corridor's rows are active. 1e-6 keeps them
    # (docs/physical_docking.md#approach-corridor). With hessian: lbfgs use
    # 1e-4: at 1e-6 more of its solves fell back in the static test loop. In [1e-12, 1e3].
    mult_bound_push: 1.0e-6
    # Sparse symmetric indefinite solver of the KKT systems. ldl: ours (docs/kkt_solver.md), an
    # LDLᵀ with 2×2 primal-dual pivots, a minimum-fill (Riccati-like) ordering analysed once,
    # and exact inertia, installed as Ipopt's MA27 through Ipopt's HSL loader (Ipopt <= 3.12);
    # mumps: the solver built into Ipopt, whose solves are dominated by per-front overhead and a
    # symbolic analysis redone every solve. Both give the same iterations and commands
    # (results/kkt_crosscheck.md); the speeds are in results/bench.md (tables 2 and 3).
    # auto: ldl where the package was built with it, else mumps (the build says which). ldl in a
    # build without it is a configuration error, not a quiet switch.
    # The mumps_* options below apply only to mumps (and to the CasADi comparator, which has
    # MUMPS).
    linear_solver: auto
    # Fill-reducing ordering of the KKT matrix in MUMPS (ICNTL(7)): 2 = AMF. On this OCP's
    # block-banded KKT matrix the automatic choice (7) is slower than AMD (0) and AMF; AMF is
    # AMD's equal at ph = 25 and better at ph = 50 (the sweep: results/bench.md at commit
    # aef0c28). 0, 2, 4, 5, 6 or 7.
    mumps_pivot_order: 2
    # MUMPS scaling (ICNTL(8)): 0 = none. The OCP is already well scaled (metres, radians,
    # newtons) and the automatic scaling (77) is recomputed at every factorisation.
    mumps_scaling: 0
    # MUMPS workspace over its own estimate (ICNTL(14)) [%]. Ipopt's default 1000 allocates many
    # times the estimate at every factorisation; 10 is as fast with a fraction of the memory.
    # >= 0. No other MUMPS/Ipopt option changed its speed much: MUMPS's per-front overhead on
    # this OCP's many tiny fronts, not flops or options, dominates (the option sweep:
    # results/bench.md at commit aef0c28).
    mumps_mem_percent: 10
    # Relative relaxation of the variable bounds inside Ipopt (its default 1e-8). 0: the thrust
    # bounds and slacks >= 0 are exact, so a returned slack is never below 0 (the same iterations
    # and instruction count as 1e-8 here). The comparator gets the same value.
    bound_relax_factor: 0.0
    # Ipopt fast_step_computation: true = Ipopt computes no residual of the full KKT system and
    # no iterative refinement on it after each solve. Safe with ldl only because ldl checks
    # itself: each solve is refined against the factorised matrix and each factorisation is
    # verified by a solve of a known right-hand side (a wrong one is repaired or reported
    # singular, never used; docs/kkt_solver.md, tested with corrupted factorisations). With
    # mumps nothing replaces Ipopt's check, so it applies to ldl only. What it buys and what the
    # verification costs: results/kkt_solver.md; costs equal to the comparator's (which
    # gets the same option) at tol 1e-8: results/bench.md, dJ columns.
    fast_step_computation: true
    # With linear_solver ldl: true = the OCP's KKT matrices are factorised stage by stage (the
    # inequality rows condensed into each step's state block, then a Riccati recursion on the
    # dense stage blocks; docs/kkt_solver.md#stage-wise-factorisation); what that method does not
    # take (the restoration phase's matrices, a regularised Jacobian, an indefinite reduced
    # Hessian, the held-input copies' layout) SparseLdl factorises. false = SparseLdl for all.
    # The same solves to rounding (test_kkt: StageKkt); the speed: results/bench.md.
    stage_kkt: true
    # Clock of Ipopt 3.11's timing statistics, which it keeps for many sections of every
    # iteration whether printed or not (Ipopt 3.14, the comparator's, made them optional and off
    # by default). wall: the monotonic clock (no system call); Ipopt's CPU-time statistics and
    # max_cpu_time then mean elapsed time. process: Ipopt's own getrusage calls (two system
    # calls per timed section). Not an Ipopt option and process-wide: mpc_node and the tools
    # (bench_nmpc, evaluate, montecarlo) apply it; a program that only links the library keeps
    # Ipopt's own clock (include/auv_docking/mpc/ipopt_clock.h). The difference in speed:
    # results/bench.md, table 4.
    ipopt_clock: wall
    # Held inputs u_i = u_{ch-1}, i >= ch (4.5), as tied copies (true: one input per step plus
    # the linear equalities u_i - u_{i-1} = 0) or eliminated (false: steps >= ch use u_{ch-1}).
    # The same problem, solved in the same iterations. With linear_solver ldl eliminated takes
    # fewer instructions per solve (results/bench.md#held-inputs-tied-copies-or-eliminated); the
    # copies were chosen for MUMPS, whose fronts grow when u_{ch-1} couples every later step.
    held_input_copies: false
    # Ipopt's console output: 0 = silent (libraries do not print).
    print_level: 0
    # Wall-clock budget of one solve [ms]: Ipopt does not start an iteration that, as long as the
    # last one, would end after it, and the solve reports budget_hit. 0 = no budget. It must leave
    # room in the 20 ms control period for the last iteration's overrun, the prediction,
    # publishing and transport through ROS; and it must let the full model's harder solves (the
    # lateral push) converge, or their unusable iterates chain into fallbacks. How often it is
    # hit, and the deadline misses through ROS: results/realtime.md and results/sil.md. mpc_node
    # counts it from the arrival of the period's AUV odometry: what the node waited for (the DS
    # estimator's answer with localization camera, the thrust feedback) comes out of the solve's
    # share.
    time_budget_ms: 16.0
