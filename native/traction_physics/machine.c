#include "unfused.h" /* first: no fused multiply-add in this file */

#include "machine.h"

MachineCoefficients tp_machine_coefficients(const MachineParams* p)
{
    const double sigma = tp_machine_sigma(p), tau_r = tp_machine_tau_r(p);
    MachineCoefficients k;
    k.a = p->R_s / (sigma * p->L_s) + (1.0 - sigma) / (sigma * tau_r);
    k.c = p->L_m / (sigma * p->L_s * p->L_r);
    k.b = 1.0 / (sigma * p->L_s);
    k.g = p->L_m / tau_r;
    k.inv_tau_r = 1.0 / tau_r;
    k.k_T = tp_machine_torque_constant(p);
    k.pole_pairs = p->pole_pairs;
    return k;
}

/* e^{Mh} in closed form from the eigenvalues of M (Sylvester's formula):
 * e^{Mh} = f0 I + f1 M, f1 = (e1 - e2)/(l1 - l2), f0 = (l1 e2 - l2 e1)/(l1 - l2). */
ZohPropagator tp_zoh_propagator(const MachineCoefficients* k, double omega_r, double h)
{
    const cplx rot = cplx_of(k->inv_tau_r, -omega_r); /* 1/t_r - j omega_r */
    const double m11 = -k->a;
    const cplx m12 = cplx_mul(cplx_real(k->c), rot);
    const double m21 = k->g;
    const cplx m22 = cplx_neg(rot);
    const cplx det = cplx_sub(cplx_mul(cplx_real(m11), m22), cplx_mul(m12, cplx_real(m21)));
    /* eigenvalues of M */
    const cplx half_tr = cplx_mul(cplx_real(0.5), cplx_add(cplx_real(m11), m22));
    const cplx root = cplx_sqrt(cplx_sub(cplx_mul(half_tr, half_tr), det));
    const cplx lam1 = cplx_add(half_tr, root), lam2 = cplx_sub(half_tr, root);
    const cplx exp1 = cplx_exp(cplx_mul(lam1, cplx_real(h))), exp2 = cplx_exp(cplx_mul(lam2, cplx_real(h)));
    const cplx diff = cplx_sub(lam1, lam2);
    const cplx f1 = cplx_div(cplx_sub(exp1, exp2), diff);
    const cplx f0 = cplx_div(cplx_sub(cplx_mul(lam1, exp2), cplx_mul(lam2, exp1)), diff);
    ZohPropagator pr;
    pr.m21 = cplx_real(m21);
    pr.m22 = m22;
    pr.det = det;
    pr.a11 = cplx_add(f0, cplx_mul(f1, cplx_real(m11)));
    pr.a12 = cplx_mul(f1, m12);
    pr.a21 = cplx_mul(f1, cplx_real(m21));
    pr.a22 = cplx_add(f0, cplx_mul(f1, m22));
    return pr;
}

void tp_steady_state(const MachineCoefficients* k, const ZohPropagator* pr, double u_alpha, double u_beta,
                     cplx* i_ss, cplx* psi_ss)
{
    const cplx bu = cplx_mul(cplx_real(k->b), cplx_of(u_alpha, u_beta));
    *i_ss = cplx_div(cplx_mul(cplx_neg(bu), pr->m22), pr->det);
    *psi_ss = cplx_div(cplx_mul(bu, pr->m21), pr->det);
}

void tp_relax(const ZohPropagator* pr, cplx i_ss, cplx psi_ss, cplx* i, cplx* psi)
{
    const cplx e_i = cplx_sub(*i, i_ss), e_psi = cplx_sub(*psi, psi_ss);
    *i = cplx_add(cplx_add(i_ss, cplx_mul(pr->a11, e_i)), cplx_mul(pr->a12, e_psi));
    *psi = cplx_add(cplx_add(psi_ss, cplx_mul(pr->a21, e_i)), cplx_mul(pr->a22, e_psi));
}

double tp_torque(const MachineCoefficients* k, double i_alpha, double i_beta, double psi_alpha, double psi_beta)
{
    return k->k_T * (psi_alpha * i_beta - psi_beta * i_alpha); /* eq. 3-12 */
}
