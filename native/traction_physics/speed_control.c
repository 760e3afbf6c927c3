#include "unfused.h" /* first: no fused multiply-add in this file */

#include "speed_control.h"

#include "pyfloat.h"

void tp_speed_controller_init(SpeedController* s, const SpeedLoopParams* params)
{
    s->params = *params;
    s->integ = 0.0;
    s->unlimited = 0.0;
}

double tp_speed_controller_sample(SpeedController* s, double omega_ref, double omega_motor, double braking,
                                  double driving)
{
    const SpeedLoopParams* p = &s->params;
    const double low = -braking, high = driving;
    const double error = omega_ref - omega_motor;
    const double unlimited = p->K_p * error + s->integ;
    s->unlimited = unlimited;
    const double limited = py_max(low, py_min(high, unlimited));
    s->integ += p->K_i * p->sample_time * (error + (limited - unlimited) / p->K_p);
    return limited;
}
