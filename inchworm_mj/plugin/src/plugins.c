/* The library's registration (when MuJoCo loads it: mj_loadPluginLibrary) and the functions the Python package
   calls through ctypes: the laws on plain arrays (the fits and the tests) and the robot's rest (no physics step). */
#include "plugins.h"

#include "sma_law.h"
#include "sole_law.h"

mjPLUGIN_LIB_INIT(inchworm) {
  sole_register();
  sma_register();
}

INCHWORM_API int inchworm_abi(void) {
  return 1;  /* bumped when a ctypes signature or a state layout changes */
}

INCHWORM_API int inchworm_sma_constant_count(void) {
  return sma_constant_count();
}

INCHWORM_API const char* inchworm_sma_constant_name(int i) {
  return i >= 0 && i < sma_constant_count() ? sma_constant_names[i] : 0;
}

INCHWORM_API void inchworm_sma_tension_line(const double* constants, double length_m, double temp_k, double xi,
                                            double* out) {
  sma_tension_line((const SmaConstants*)constants, length_m, temp_k, xi, out);
}

INCHWORM_API void inchworm_sma_step_at_stress(const double* constants, const double* state, double current_a,
                                              double stress_pa, double dt_s, double* out) {
  sma_step_at_stress((const SmaConstants*)constants, state, current_a, stress_pa, dt_s, out);
}

/* the state after dt_s at constant current and length (the stress of the tension there) */
INCHWORM_API void inchworm_sma_step(const double* constants, const double* state, double current_a, double length_m,
                                    double dt_s, double* out) {
  sma_step((const SmaConstants*)constants, state, current_a, length_m, dt_s, out);
}

/* out: (xi, heating front, cooling front) after the state moves to (temp_k, stress_pa) (the fits' kinetics) */
INCHWORM_API void inchworm_sma_transform(const double* constants, double xi, double heat_front, double cool_front,
                                         double temp_k, double stress_pa, double* out) {
  sma_transform((const SmaConstants*)constants, xi, heat_front, cool_front, temp_k, stress_pa, out);
}

/* rule: rate, ref_speed_m_s, dwell, heal_s, memory_m, held_slip_m_s, damping_time_s */
static SoleRule rule_of(const double* r) {
  SoleRule rule = {r[0], r[1], r[2], r[3], r[4], r[5], r[6]};
  return rule;
}

INCHWORM_API int inchworm_sole_rows_step(double* z, double* age, const double* k, const double* w, int rows, int n,
                                         const double* static_mu, const double* kinetic_mu, const double* moves,
                                         const double* shares, double normal_n, double dt, const double* rule,
                                         double* forces) {
  SoleRule r = rule_of(rule);
  return sole_rows_step(z, age, k, w, rows, n, static_mu, kinetic_mu, moves, shares, normal_n, dt, &r, forces);
}

INCHWORM_API int inchworm_sole_row_shares(const double* heights_m, int rows, double length_m, double* shares) {
  return sole_row_shares(heights_m, rows, length_m, shares);
}

INCHWORM_API double inchworm_sole_slip_speed(double deflection_m, double stiffness_n_m, double scale_n,
                                             double ratio, double dt, double ref_speed_m_s) {
  return sole_slip_speed(deflection_m, stiffness_n_m, scale_n, ratio, dt, ref_speed_m_s);
}

INCHWORM_API double inchworm_sole_contact_age(double age_s, double slip_m, double dt, double memory_m) {
  return sole_contact_age(age_s, slip_m, dt, memory_m);
}

INCHWORM_API double inchworm_sole_directional_coefficient(const double* coeffs, double ux, double uy) {
  return sole_directional_coefficient(coeffs, ux, uy);
}

/* nsteps physics steps' time with the robot still: every sole creeps over them at once, every spring takes them
   step by step at its length and heater current; the time advances. */
INCHWORM_API void inchworm_rest(const mjModel* m, mjData* d, int nsteps) {
  for (int i = 0; i < m->nplugin; i++) {
    if (sole_instance(m, i)) {
      sole_rest(m, d, i, nsteps * m->opt.timestep);
    } else if (sma_instance(m, i)) {
      sma_rest(m, d, i, nsteps);
    }
  }
  for (int i = 0; i < nsteps; i++) {
    d->time += m->opt.timestep;
  }
}
