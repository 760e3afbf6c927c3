/* Discrete speed PI that turns the speed error into the torque command T_e* (Fig. 8):
 * speed_control.py's SpeedController. */
#ifndef TRACTION_PHYSICS_SPEED_CONTROL_H
#define TRACTION_PHYSICS_SPEED_CONTROL_H

#include "parameters.h"

/* T_e* = K_p e + K_i sum(e T_s), limited, e = omega* - omega_motor; anti-windup by
 * back-calculation with gain 1/K_p. unlimited: the last sample's command before the limit. */
typedef struct {
    SpeedLoopParams params;
    double integ, unlimited;
} SpeedController;

void tp_speed_controller_init(SpeedController* s, const SpeedLoopParams* params);
/* one sample, limited to [-braking, driving] (SpeedController.sample with limit=(braking, driving);
 * pass T_max twice for no re-adhesion limit) */
double tp_speed_controller_sample(SpeedController* s, double omega_ref, double omega_motor, double braking,
                                  double driving);

#endif
