/* The robust re-adhesion controller, one sample at a time (robust_controller.py,
 * docs/estimator.md): the speed PI's torque command T_e* passes a command saturator whose
 * limits come from the estimates (Fig. 8, 9):
 * 1. torque: the rotor flux by the current model (flux_observer), T_e by eq. 3-12;
 * 2. the rig as a rigid body, its inertia and the torque's timing learnt from what cannot
 *    be a slip (rigid_body);
 * 3. slip, creepage, creep force, friction: the momentum-coordinate EKF (slip_observer);
 * 4. the limit: eq. 4-1 and 4-2 at a creepage target read off the creep curve at the
 *    current speed, less a creepage feedback past it (adhesion_limit).
 * A sample whose inputs are exactly the previous sample's is a repeat (fresh = 0): the
 * estimator waits, its next prediction spanning the time since its last fresh measurement;
 * the speed loop samples every time.
 *
 * RobustController is plain data without pointers: a byte copy of it is a copy of the
 * controller (the FMU state). */
#ifndef TRACTION_PHYSICS_ROBUST_CONTROLLER_H
#define TRACTION_PHYSICS_ROBUST_CONTROLLER_H

#include "adhesion_limit.h"
#include "flux_observer.h"
#include "parameters.h"
#include "rigid_body.h"
#include "slip_observer.h"
#include "speed_control.h"

/* the estimated creepage below which the wheel counts as settled for the rigid body's learning */
#define TP_SETTLED_CREEPAGE 0.003
/* RobustController.STATE_SIZE: the length of tp_robust_controller_get_state's values */
#define TP_ROBUST_CONTROLLER_STATE_SIZE (11 + TP_RIGID_BODY_STATE_SIZE + TP_SLIP_OBSERVER_STATE_SIZE)

/* One sample's command and why (Decision) */
typedef struct {
    double command; /* T_e* to the drive [N.m] */
    double torque;  /* estimated T_e, eq. 3-12 [N.m] */
    SlipEstimates estimates;
    Limit limit;
    int limited; /* the limit cut the speed loop's command */
} Decision;

/* Speed PI, flux and slip observers, and the adhesion limit, for one drive (RobustController) */
typedef struct {
    SpeedController speed;
    FluxObserver flux;
    TorqueScale scale;
    RigidBodyModel rigid;
    SlipObserver observer;
    AdhesionLimit limiter;
    double T_max, h;
    int started;
    double waited;     /* time since the last fresh measurement [s] */
    int limited;       /* the last command was held by the adhesion limit */
    double last_omega; /* the speed at the last fresh measurement */
} RobustController;

/* RobustController(machine, rig, contact, speed, tuning, limit, rigid): the parameters checked
 * with the Python's ParameterError messages (machine, rig, contact, tuning, limit, rigid tuning,
 * the sample time); rigid NULL: RigidBodyTuning's defaults with speed_variance = tuning->r_speed.
 * Returns 0, or -1 with err set. */
int tp_robust_controller_init(RobustController* c, const MachineParams* machine, const RigParams* rig,
                              const ContactParams* contact, const SpeedLoopParams* speed,
                              const SlipObserverTuning* tuning, const AdhesionLimitParams* limit,
                              const RigidBodyTuning* rigid, tp_error* err);
/* One sample: fresh, the inputs are a new measurement (not a repeat), the voltage the mean over
 * the interval since the last one; enabled: re-adhesion control on (off: the plain speed PI, the
 * estimates still run) */
Decision tp_robust_controller_sample(RobustController* c, double omega_ref, double omega_motor, double i_alpha,
                                     double i_beta, double u_alpha, double u_beta, int fresh, int enabled);
/* The same with a speed reference (RobustController.sample's reference): reference NULL, none (as
 * tp_robust_controller_sample); else {omega_roller, r_roller}, a measured roller (vehicle) speed
 * [rad/s] and its variance [(rad/s)^2], corrected after the motor speed in a fresh sample
 * (tp_slip_observer_update_reference); the momentum speed's gain then known to no better than
 * the rigid body's inertia_sigma of it (the inertia may be wrong: the reference corrects it) */
Decision tp_robust_controller_sample_with_reference(RobustController* c, double omega_ref, double omega_motor,
                                                    double i_alpha, double i_beta, double u_alpha, double u_beta,
                                                    int fresh, int enabled, const double* reference);
/* the creepage target before the first sample (the FMU's initial creepage_opt):
 * limiter.target(V, mu0)[0]; the initial mu0_std is c->observer.tuning.mu0_std */
double tp_robust_controller_initial_target(RobustController* c, double V, double mu0);
/* RobustController.get_state: TP_ROBUST_CONTROLLER_STATE_SIZE values (the FMU's robust_<k>) */
void tp_robust_controller_get_state(const RobustController* c, double* values);
/* RobustController.is_finite */
int tp_robust_controller_is_finite(const RobustController* c);

#endif
