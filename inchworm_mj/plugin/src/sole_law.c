/* The bristled sole's law: see sole_law.h and docs/friction.md. Reference: tests/reference/friction.py. */
#include "sole_law.h"

#include <math.h>

double sole_directional_coefficient(const double coeffs[3], double ux, double uy) {
  double along = ux >= 0.0 ? coeffs[SOLE_FORWARD] : coeffs[SOLE_BACKWARD];
  if (uy == 0.0) {
    return along;
  }
  /* 1 / mu^2 = cos^2 / mu_along^2 + sin^2 / mu_side^2 (sqrt, not hypot: no overflow at these sizes, and faster) */
  double ax = ux / along, ay = uy / coeffs[SOLE_SIDEWAYS];
  return sqrt(ux * ux + uy * uy) / sqrt(ax * ax + ay * ay);
}

double sole_reference_coefficient(const double static_mu[3], double mu_k, double ux, double uy, double age_s,
                                  double dwell, double heal_s) {
  if (dwell == 0.0) {
    return mu_k;
  }
  return mu_k + dwell * (sole_directional_coefficient(static_mu, ux, uy) - mu_k) * age_s / (age_s + heal_s);
}

double sole_slip_speed(double deflection_m, double stiffness_n_m, double scale_n, double ratio, double dt,
                       double ref_speed_m_s) {
  if (deflection_m <= 0.0) {
    return 0.0;
  }
  if (scale_n <= 0.0) {
    return deflection_m / dt;
  }
  double kx = stiffness_n_m * deflection_m;
  /* upper bounds of the root: the spring alone at its force (s = 0), and the whole deflection slid (s = x / dt) */
  double y = kx / scale_n;
  double log_arg = log(0.5 * deflection_m / (ref_speed_m_s * dt)) + ratio;
  if (y >= log_arg) {  /* below it the second bound, asinh(e^log_arg) > log_arg + ln 2, cannot be the smaller */
    double bound = log_arg > 20.0 ? log_arg + log(2.0) : asinh(exp(log_arg));
    if (bound < y) {
      y = bound;
    }
  }
  double kdv = stiffness_n_m * dt * ref_speed_m_s;
  for (int i = 0; i < 100; i++) {
    double up = exp(y - ratio), down = exp(-y - ratio);
    double step = (scale_n * y + kdv * (up - down) - kx) / (scale_n + kdv * (up + down));
    y -= step;
    if (fabs(step) <= 1e-12 * (1.0 + y)) {  /* converged: e^(+-(y - step)) to first order in the last step */
      return y > 0.0 ? ref_speed_m_s * (up * (1.0 - step) - down * (1.0 + step)) : 0.0;
    }
  }
  if (y < 0.0) {
    y = 0.0;
  }
  return ref_speed_m_s * (exp(y - ratio) - exp(-y - ratio));
}

double sole_contact_age(double age_s, double slip_m, double dt, double memory_m) {
  double decay = slip_m / memory_m;
  if (decay < 1e-12) {
    return age_s + dt;
  }
  double fade = exp(-decay);
  return age_s * fade + dt * (1.0 - fade) / decay;
}

int sole_step(double* z, double* age, const double* k, const double* w, int n, const double static_mu[3],
              const double kinetic_mu[3], double dx, double dy, double normal_n, double dt, const SoleRule* rule,
              double force[2]) {
  double fx = 0.0, fy = 0.0;
  double damping_rate = rule->damping_time_s / dt;
  double load = normal_n > 0.0 ? normal_n : 0.0;
  int sliding = 0;
  for (int i = 0; i < n; i++) {
    double zx = z[2*i] + dx, zy = z[2*i + 1] + dy;
    double size = sqrt(zx * zx + zy * zy);
    double mu_k = sole_directional_coefficient(kinetic_mu, zx, zy);
    double mu_ref = sole_reference_coefficient(static_mu, mu_k, zx, zy, age[i], rule->dwell, rule->heal_s);
    double scale_n = w[i] * load * rule->rate * mu_k;
    double speed = sole_slip_speed(size, k[i], scale_n, mu_ref / (rule->rate * mu_k), dt, rule->ref_speed_m_s);
    double slid = speed * dt;
    if (slid > 0.0) {
      double keep = (size - slid) / size;
      zx *= keep;
      zy *= keep;
    }
    age[i] = sole_contact_age(age[i], slid, dt, rule->memory_m);
    if (speed > rule->held_slip_m_s) {
      sliding++;
    }
    fx -= k[i] * (zx + damping_rate * (zx - z[2*i]));
    fy -= k[i] * (zy + damping_rate * (zy - z[2*i + 1]));
    z[2*i] = zx;
    z[2*i + 1] = zy;
  }
  force[0] = fx;
  force[1] = fy;
  return sliding;
}

int sole_row_shares(const double* heights_m, int rows, double length_m, double* shares) {
  double total = 0.0;
  int touching = 0;
  for (int r = 0; r < rows; r++) {
    double pressed = length_m - heights_m[r];
    if (pressed > 0.0) {
      shares[r] = pressed;
      total += pressed;
      touching++;
    } else {
      shares[r] = 0.0;
    }
  }
  if (touching) {
    for (int r = 0; r < rows; r++) {
      shares[r] /= total;
    }
  }
  return touching;
}

int sole_rows_step(double* z, double* age, const double* k, const double* w, int rows, int n,
                   const double static_mu[3], const double kinetic_mu[3], const double* moves, const double* shares,
                   double normal_n, double dt, const SoleRule* rule, double* forces) {
  int sliding = 0;
  for (int r = 0; r < rows; r++) {
    double* zr = z + 2*n*r;
    double* ager = age + n*r;
    if (shares[r] > 0.0) {
      sliding += sole_step(zr, ager, k, w, n, static_mu, kinetic_mu, moves[2*r], moves[2*r + 1],
                           shares[r] * normal_n, dt, rule, forces + 2*r);
    } else {
      for (int i = 0; i < n; i++) {
        zr[2*i] = zr[2*i + 1] = 0.0;
        ager[i] = 0.0;
      }
      forces[2*r] = forces[2*r + 1] = 0.0;
    }
  }
  return sliding;
}
