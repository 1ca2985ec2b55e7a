#pragma once
// Settings of the docking NMPC (docs/model.md#co-visibility, docs/ocp.md,
// docs/scenarios.md#targets) and their checks. The strict loader of config/mpc.yaml is
// loaders/mpc_settings_loader.h.
#include <cmath>
#include <string>
#include <vector>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/approach_corridor.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/mpc_model.h"
#include "auv_docking/model/types.h"
#include "auv_docking/estimation/ds_predictor.h"

namespace auv_docking {

/** Hessian of the Lagrangian given to Ipopt. */
enum class HessianMode {
  kExact,  ///< hand-written exact Hessian (cost + dynamics + AUV-FOV second derivatives)
  kLbfgs,  ///< Ipopt's limited-memory quasi-Newton approximation
};

/** The KKT solver of settings that do not name one: "ldl" where it is built in
 *  (sparseLdlAvailable(), ipopt_ldl.h), else "mumps". */
std::string defaultLinearSolver();

/** Why solver.linear_solver `ldl` is refused where it is not built in (cmake/ipopt_kkt.cmake):
 *  the text of the ConfigError of the parser, validateMpcSettings and ipoptOptions. */
const char* ldlNotBuiltInReason();

/** What Ipopt's initial point contains when the previous solution is reused. */
enum class WarmStart {
  kPrimal,      ///< shifted primal solution only; Ipopt initialises the duals itself
  kPrimalDual,  ///< shifted primal and dual solution (Ipopt warm_start_init_point = yes)
};

/** Offset-free MPC: τ̂, the AUV's unmodelled body wrench, estimated from its odometry and the
 *  thrust it was commanded (WrenchEstimator, body frame) and held over the horizon. */
struct OffsetFreeSettings {
  bool enabled = false;
  /** History window of the estimate [s]. */
  double estimation_window = 0.5;
  /** Relative Tikhonov regularisation of the estimate (pulls it toward 0). */
  double estimation_regularisation = 1e-6;
};

/** The attitude envelope (docs/ocp.md#attitude-envelope): soft limits on the planned roll and
 *  pitch at every step, φ_i² − φ_max² ≤ s and θ_i² − θ_max² ≤ s with an L1 penalty on s ≥ 0. */
struct AttitudeEnvelopeSettings {
  bool enabled = true;
  /** φ_max [rad], in (0, π/2). */
  double max_roll = 15.0 * M_PI / 180.0;
  /** θ_max [rad], in (0, π/2). */
  double max_pitch = 15.0 * M_PI / 180.0;
  /** L1 penalty of the slacks [1/rad²], > 0. */
  double penalty = 1000.0;
  /** Room beyond the docked pose's own roll and pitch where the station tilts [rad], in
   *  [0, π/4): the envelope at a step is max(limit, |reference| + margin) per angle. */
  double reference_margin = 5.0 * M_PI / 180.0;
  /** The widest the envelope widens to follow a tilted station [rad], in [max(max_roll,
   *  max_pitch), π/2): a station tilted further (knocked over, tipped by a hard contact) is not
   *  followed, and the envelope and the recovery hold the AUV within this angle. */
  double follow_limit = 25.0 * M_PI / 180.0;
  /** Attitude recovery on the measured state (docs/ocp.md#attitude-recovery): when |roll| or
   *  |pitch| of the state the command acts on exceeds the envelope's bound at the first step by
   *  more than recovery_margin, the stabilising law (degradation.*) flies the AUV back until both
   *  are within the bound again, whatever the solver returned. Needs enabled. */
  bool recovery = true;
  /** [rad], in [0, π/4). */
  double recovery_margin = 3.0 * M_PI / 180.0;
};

/** Delay compensation (docs/ocp.md#delay-compensation): before each solve the measured AUV state
 *  is predicted forward from its stamp to the time the command takes effect, on the MPC model
 *  under the commands applied in between, and the DS state with the DS predictor. */
struct DelayCompensationSettings {
  bool enabled = true;
  /** Expected latency from the solve's start to the command acting on the thrusters, beyond the
   *  odometry's age [s], >= 0: the command's transport and the thrusters' response. */
  double extra_latency = 0.0;
};

/** What the controller does when solves stop converging within the budget
 *  (docs/ocp.md#compute-pressure). */
struct DegradationSettings {
  /** A plan is flown open loop (its next input after each fallback) for at most this many
   *  consecutive fallbacks, and never past its control horizon (ch − 1) [periods], >= 0. Past
   *  that the stabilising law takes over. */
  int max_plan_age = 5;
  /** An interrupted solve's command is used only if its iterate's scaled NLP error (Ipopt's
   *  convergence measure) is at most this, > 0; a less converged iterate only seeds the next
   *  solve, and the period is a fallback. */
  double max_interrupted_error = 100.0;
  /** The horizon while the budget is tight [steps], >= 0 (0 or >= horizon: never): after reduce_after
   *  consecutive wall-clock budget hits the controller solves the same OCP over this many steps
   *  (the control horizon scaled alike), and returns to the full horizon after restore_after
   *  consecutive reduced solves that converged within half the budget. 0: never. */
  int reduced_horizon = 18;
  int reduce_after = 3;
  int restore_after = 25;
  /** The stabilising law: PD gains on roll and pitch toward level [N·m/rad, N·m·s/rad] and a
   *  brake on the body velocity [N·s/m, N·m·s/rad], mapped to the thrusters by the TCM's
   *  least-squares inverse and clamped. */
  double attitude_gain = 40.0;
  double attitude_damping = 10.0;
  double velocity_damping = 40.0;
};

struct MpcSettings;

/** The camera the MPC constrains with: `camera` with both half-angles narrowed by
 *  settings.fov_margin. */
CameraParams mpcCamera(const CameraParams& camera, const MpcSettings& settings);

struct MpcSettings {
  /** Prediction horizon ph, in steps. */
  int horizon = 25;
  /** Control horizon ch, in steps (1 ≤ ch ≤ ph); u_i ≡ u_{ch−1} for i ≥ ch (4.5). */
  int control_horizon = 15;
  /** MPC time step [s]. */
  double dt = 0.02;
  /** Discretisation of the MPC model over one step (4.4): explicit Euler or classic RK4. */
  Integrator integrator = Integrator::kEuler;
  /** The prediction model: fossen (the full (2.5), default) or thesis ((4.2)). */
  MpcModelOptions model;
  /** τ̂ of the fossen model (offset-free MPC). */
  OffsetFreeSettings offset_free;
  /** How the held inputs u_i = u_{ch−1}, i ≥ ch (4.5), enter the NLP: false = eliminated (steps
   *  i ≥ ch use the variable u_{ch−1} directly); true = one copy per held step tied by the linear
   *  equalities u_i − u_{i−1} = 0. Same problem and solution. With SparseLdl (linear_solver
   *  ldl) eliminated takes fewer instructions per solve; the copies were chosen for MUMPS (an
   *  eliminated u_{ch−1} couples every later step and MUMPS's fronts grow). config/mpc.yaml. */
  bool held_input_copies = false;

  /** Q of (4.3) B: stage state weights [1/m², 1/rad², s²/m², s²/rad²];
   *  docs/decisions.md#optimal-control-problem. */
  Vec12 q_diag = (Vec12() << 1, 1, 1, 3, 8, 4, 0, 0, 0, 0, 0, 0).finished();
  /** Q_t of (4.3) A: terminal state weights (same units as q_diag). */
  Vec12 qt_diag = (Vec12() << 0, 0, 0, 0, 0, 0, 1.4, 1.4, 1.4, 1.4, 1.4, 1.4).finished();
  /** S of (4.3) C: weights of the input increments u_{i+1} − u_i [1/N²]. */
  Vec8 s_diag = Vec8::Ones();
  /** ε of the regulariser ε Σ u_iᵀu_i over all ph steps (docs/decisions.md#optimal-control-problem)
   *  [1/N²]. */
  double input_weight = 1e-6;

  /** DS-FOV constraint: the AUV centre inside the DS camera pyramid at every step (4.9). */
  bool ds_fov = true;
  /** AUV-FOV constraint: the DS centre inside the AUV camera pyramid at every step (4.9). */
  bool auv_fov = true;
  /** Soft FOV constraints: one slack ≥ 0 per FOV row, penalised ρ Σ s (exact L1 penalty). */
  bool soft = true;
  /** Margin by which the MPC narrows both camera pyramids' half-angles [rad], >= 0: the plan
   *  keeps the other vehicle this far inside, so that the true states, which the plan only
   *  approximates, stay inside the real pyramids. */
  double fov_margin = 3.0 * M_PI / 180.0;
  /** ρ, the L1 penalty of the FOV rows' slacks [1/m]; must exceed the rows' multipliers to be
   *  exact (the corridor's slacks have approach_corridor.penalty). */
  double soft_penalty = 1000.0;
  /** Approach corridor: the AUV connector inside a pyramid on the DS's funnel axis at every step
   *  (approach_corridor.h), soft or hard like the FOV rows. */
  ApproachCorridorSettings approach_corridor;
  /** The attitude envelope: soft limits on the planned roll and pitch. */
  AttitudeEnvelopeSettings attitude;
  /** The odometry's age and the command's latency predicted out of the initial state. */
  DelayCompensationSettings delay_compensation;
  /** Fallbacks under compute pressure. */
  DegradationSettings degradation;

  /** Dynamic goal (true: the DS is predicted over the horizon) or fixed goal (false: the current
   *  DS state repeated, (3.2)). */
  bool predict = true;
  /** DS predictor used when predict is true (its type is ignored when predict is false). */
  PredictorSettings predictor;

  /** Hessian of the Lagrangian: exact or L-BFGS. */
  HessianMode hessian = HessianMode::kExact;
  /** Ipopt tol: desired convergence tolerance (scaled NLP error). */
  double tol = 1e-6;
  /** Ipopt acceptable_tol: "acceptable" convergence tolerance. */
  double acceptable_tol = 1e-4;
  /** Ipopt acceptable_iter: consecutive acceptable iterations before stopping. */
  int acceptable_iter = 3;
  /** Ipopt max_iter: iteration limit per solve. */
  int max_iter = 50;
  /** Ipopt mu_strategy: "monotone" or "adaptive". */
  std::string mu_strategy = "adaptive";
  /** Ipopt mu_init: initial barrier parameter. */
  double mu_init = 1e-3;
  /** Warm start content (primal or primal + dual). */
  WarmStart warm_start = WarmStart::kPrimalDual;
  /** The warm start's states re-simulated from the measured x_0 under the shifted inputs (MPC
   *  model), instead of the previous plan's states shifted: the guess then satisfies the dynamics
   *  rows exactly despite model mismatch. */
  bool warm_start_rollout = true;
  /** Ipopt bound_push and bound_frac (and their warm-start versions): how far the initial point
   *  is pushed into the interior of the bounds. */
  double bound_push = 1e-4;
  /** Ipopt warm_start_mult_bound_push: minimum of the initial bound multipliers. */
  double mult_bound_push = 1e-6;
  /** KKT solver: "ldl" (SparseLdl, sparse_ldl.h, installed as Ipopt's MA27; only where Ipopt
   *  has the HSL loader, ipopt_ldl.h) or "mumps" (the one built into Ipopt). The default is
   *  defaultLinearSolver(); config/mpc.yaml's "auto" means the same. */
  std::string linear_solver = defaultLinearSolver();
  /** Ipopt mumps_pivot_order (MUMPS ICNTL(7)): fill-reducing ordering of the KKT matrix,
   *  0 = AMD, 2 = AMF, 4 = PORD, 5 = METIS, 6 = QAMD, 7 = automatic. */
  int mumps_pivot_order = 2;
  /** Ipopt mumps_scaling (MUMPS ICNTL(8)): 0 = none, 77 = automatic (recomputed every
   *  factorisation). */
  int mumps_scaling = 0;
  /** Ipopt mumps_mem_percent (MUMPS ICNTL(14)): extra workspace of each factorisation over
   *  MUMPS's estimate [%]. Ipopt's default is 1000. */
  int mumps_mem_percent = 10;
  /** Ipopt bound_relax_factor: relative relaxation of the variable bounds (thrusts, slacks ≥ 0)
   *  inside the interior-point method. 0 = the bounds are exact (slacks never below 0). */
  double bound_relax_factor = 0.0;
  /** Ipopt fast_step_computation: trust the KKT solve (no residual check, no iterative
   *  refinement of the search direction). Applies with linear_solver "ldl" only, which verifies
   *  its factorisations and refines its solves itself; with "mumps" Ipopt keeps its check. */
  bool fast_step_computation = true;
  /** With linear_solver "ldl": the OCP's KKT matrices are factorised stage-wise (StageKkt,
   *  include/auv_docking/kkt/stage_kkt.h: the inequality rows condensed, a Riccati recursion on
   *  the stage blocks); matrices outside that method (the restoration phase's, a regularised
   *  Jacobian, an indefinite reduced Hessian) and the held-input copies' layout go to SparseLdl.
   *  false: SparseLdl factorises everything. */
  bool stage_kkt = true;
  /** Clock behind Ipopt 3.11's always-on timing statistics (ipopt_clock.h): "wall" (monotonic,
   *  no system call) or "process" (Ipopt's own: two getrusage calls per timed section). Not an
   *  Ipopt option and process-wide: the programs that honour it call setIpoptClock(). */
  std::string ipopt_clock = "wall";
  /** Ipopt print_level (0 = silent; the library never prints otherwise). */
  int print_level = 0;
  /** Wall-clock budget per solve [ms]; Ipopt does not start an iteration that (as long as the
   *  last one) would end after it, and the solve reports kBudgetHit. 0 disables the budget. */
  double time_budget_ms = 16.0;
};

/** One Ipopt option (name and value) as MpcController sets it on its IpoptApplication. */
struct IpoptOption {
  enum class Type { kString, kNumber, kInteger };
  std::string name;
  Type type = Type::kString;
  std::string text;    ///< value of a string option
  double number = 0.0; ///< value of a numeric or integer option
};

/** Every Ipopt option the controller sets from `settings` before its first solve (the same list
 *  that bench_nmpc dumps for the CasADi comparator, so both sides run Ipopt identically).
 *  warm_start_init_point and warm_start_same_structure are switched per solve and not listed. */
std::vector<IpoptOption> ipoptOptions(const MpcSettings& settings);

/** The one range check of every setting (the ranges config/mpc.yaml documents) and the checks
 *  between them (ch ≤ ph, mode strings); throws ConfigError "mpc.<key>: must be ..., got ...".
 *  Called by the parsers, applyMpcOverrides and MpcController's constructor. */
void validateMpcSettings(const MpcSettings& settings);

/** The settings of an MPC whose DS state is the camera's estimate (localization camera):
 *  `settings` with the approach corridor's throat at approach_corridor.camera_throat_radius.
 *  The evaluate and montecarlo tools and mpc_node apply it in camera mode. */
MpcSettings withCameraEstimate(MpcSettings settings);

const char* toString(HessianMode mode);
const char* toString(WarmStart mode);
const char* integratorName(Integrator integrator);

}  // namespace auv_docking
