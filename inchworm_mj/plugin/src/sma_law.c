/* The SMA spring's law: see sma_law.h. Reference: tests/reference/sma.py (the Python it was ported from). */
#include "sma_law.h"

#include <math.h>

#define SMA_NAME(name) #name,
const char* const sma_constant_names[] = {SMA_CONSTANTS(SMA_NAME) 0};
#undef SMA_NAME

int sma_constant_count(void) {
  return (int)(sizeof(SmaConstants) / sizeof(double));
}

static const double STEFAN_BOLTZMANN_W_M2K4 = 5.670374419e-8;
static const double ZERO_C_IN_K = 273.15;
static const double PERCENT = 100.0;
static const int LATENT_ITERATIONS = 60;
static const double LATENT_TOLERANCE_K = 1e-6;

void sma_tension_line(const SmaConstants* c, double length_m, double temp_k, double xi, double out[2]) {
  if (c->force_law == SMA_SPRING_LAW) {
    /* tension = k(xi) (L - L_A - xi delta_L), k mixing the phases' rates by xi */
    double rate = xi * c->rate_martensite_n_m + (1.0 - xi) * c->rate_austenite_n_m;
    double free = c->austenite_length_m + xi * c->martensite_set_m;
    out[0] = rate * (length_m - free);
    out[1] = rate;
    return;
  }
  /* eq. 7: sigma = A1 e + B1 T + A2 e^2 + B2 T e + A3 e^3 + B3 T e^2, e = 100 (L_ref - L) / L_ref (percent) */
  double e = PERCENT * (c->reference_length_m - length_m) / c->reference_length_m;
  double t = temp_k - ZERO_C_IN_K;
  double stress = e * (c->paper_a1 + e * (c->paper_a2 + e * c->paper_a3))
                  + t * (c->paper_b1 + e * (c->paper_b2 + e * c->paper_b3));
  double slope = c->paper_a1 + e * (2.0 * c->paper_a2 + 3.0 * c->paper_a3 * e) + t * (c->paper_b2 + 2.0 * c->paper_b3 * e);
  out[0] = c->wire_area_m2 * stress;
  out[1] = -c->wire_area_m2 * slope * PERCENT / c->reference_length_m;
}

static double branch_shape(const SmaConstants* c, double u) {
  if (c->kinetics == SMA_TANAKA) {
    return exp(log(0.01) * u);
  }
  return 0.5 * (1.0 + cos(3.14159265358979323846 * u));
}

static double clip01(double u) {
  return u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
}

double sma_heating_progress(const SmaConstants* c, double temp_k, double stress_pa) {
  double t_eff = temp_k - stress_pa / c->stress_coeff_austenite_pa_k;
  return clip01((t_eff - c->austenite_start_k) / (c->austenite_finish_k - c->austenite_start_k));
}

double sma_cooling_progress(const SmaConstants* c, double temp_k, double stress_pa) {
  double t_eff = temp_k - stress_pa / c->stress_coeff_martensite_pa_k;
  return clip01((c->martensite_start_k - t_eff) / (c->martensite_start_k - c->martensite_finish_k));
}

void sma_transform(const SmaConstants* c, double xi, double heat_front, double cool_front, double temp_k,
                   double stress_pa, double out[3]) {
  double u = sma_heating_progress(c, temp_k, stress_pa);
  if (u > heat_front) {
    out[0] = xi * branch_shape(c, u) / branch_shape(c, heat_front);
    out[1] = u;
    out[2] = sma_cooling_progress(c, temp_k, stress_pa);
    return;
  }
  u = sma_cooling_progress(c, temp_k, stress_pa);
  if (u > cool_front) {
    out[0] = 1.0 - (1.0 - xi) * branch_shape(c, u) / branch_shape(c, cool_front);
    out[1] = sma_heating_progress(c, temp_k, stress_pa);
    out[2] = u;
    return;
  }
  out[0] = xi;
  out[1] = heat_front;
  out[2] = cool_front;
}

static double loss_to_air(double temp_k, double ambient_k, double conductance_w_k, double area_m2,
                          double emissivity) {
  double radiation = emissivity * STEFAN_BOLTZMANN_W_M2K4 * area_m2 * (temp_k * temp_k * temp_k * temp_k - ambient_k * ambient_k * ambient_k * ambient_k);
  return conductance_w_k * (temp_k - ambient_k) + radiation;
}

/* f(d) = d - d_sensible - ratio (xi(T + d) - xi) and the kinetic state at T + d */
static double latent_residual(const SmaConstants* c, const double s[SMA_STATE], double stress_pa, double d_sensible,
                              double ratio, double d, double kin[3]) {
  sma_transform(c, s[1], s[2], s[3], s[0] + d, stress_pa, kin);
  return d - d_sensible - ratio * (kin[0] - s[1]);
}

/* The kinetic state at the root of f (increasing in d): the linearised guess, then Illinois regula falsi. */
static void latent_solve(const SmaConstants* c, const double s[SMA_STATE], double stress_pa, double d_sensible,
                         double kin[3]) {
  double ratio = c->latent_j / c->heat_capacity_j_k, xi = s[1];
  double a = d_sensible, fa = -ratio * (kin[0] - xi);
  double b = d_sensible + ratio * (kin[0] - xi);
  double guess = d_sensible / (1.0 - ratio * (kin[0] - xi) / d_sensible);
  double kin_g[3], kin_b[3];
  double fg = latent_residual(c, s, stress_pa, d_sensible, ratio, guess, kin_g);
  if (fabs(fg) < LATENT_TOLERANCE_K) {
    kin[0] = kin_g[0]; kin[1] = kin_g[1]; kin[2] = kin_g[2];
    return;
  }
  double fb = latent_residual(c, s, stress_pa, d_sensible, ratio, b, kin_b);
  if (fb == 0.0 || fa * fb > 0.0) {  /* the latent step is already consistent */
    kin[0] = kin_b[0]; kin[1] = kin_b[1]; kin[2] = kin_b[2];
    return;
  }
  if (fg * fa > 0.0) {  /* narrow the bracket to the guess */
    a = guess; fa = fg;
  } else {
    b = guess; fb = fg;
  }
  int side = 0;
  for (int i = 0; i < LATENT_ITERATIONS; i++) {
    double cc = (a * fb - b * fa) / (fb - fa);
    double fc = latent_residual(c, s, stress_pa, d_sensible, ratio, cc, kin);
    if (fabs(fc) < LATENT_TOLERANCE_K || fabs(b - a) < LATENT_TOLERANCE_K) {
      return;
    }
    if (fc * fb > 0.0) {
      b = cc; fb = fc;
      if (side == -1) fa *= 0.5;
      side = -1;
    } else {
      a = cc; fa = fc;
      if (side == 1) fb *= 0.5;
      side = 1;
    }
  }
}

void sma_step_at_stress(const SmaConstants* c, const double state[SMA_STATE], double current_a, double stress_pa,
                        double dt_s, double out[SMA_STATE]) {
  double s[SMA_STATE];
  for (int i = 0; i < SMA_STATE; i++) s[i] = state[i];
  double xi = s[1];
  double joule = current_a * current_a * (xi * c->resistance_martensite_ohm + (1.0 - xi) * c->resistance_austenite_ohm);
  double power, sleeve = s[4];
  if (c->embedded == 0.0) {
    power = joule - loss_to_air(s[0], c->ambient_k, c->conductance_w_k, c->surface_m2, c->emissivity);
  } else {
    double to_sleeve = c->sleeve_wire_conductance_w_k * (s[0] - s[4]);
    double to_air = loss_to_air(s[4], c->ambient_k, c->sleeve_air_conductance_w_k, c->sleeve_surface_m2,
                                c->sleeve_emissivity);
    power = joule - to_sleeve;
    sleeve = s[4] + (to_sleeve - to_air) * dt_s / c->sleeve_heat_capacity_j_k;
  }
  double d_sensible = power * dt_s / c->heat_capacity_j_k;
  out[4] = sleeve;
  if (c->phase_change == 0.0) {
    out[0] = s[0] + d_sensible;
    out[1] = s[1]; out[2] = s[2]; out[3] = s[3];
    return;
  }
  double kin[3];
  sma_transform(c, xi, s[2], s[3], s[0] + d_sensible, stress_pa, kin);
  if (kin[0] != xi && c->latent_j != 0.0) {
    latent_solve(c, s, stress_pa, d_sensible, kin);
  }
  out[0] = s[0] + d_sensible + c->latent_j * (kin[0] - xi) / c->heat_capacity_j_k;
  out[1] = kin[0]; out[2] = kin[1]; out[3] = kin[2];
}

void sma_step(const SmaConstants* c, const double state[SMA_STATE], double current_a, double length_m, double dt_s,
              double out[SMA_STATE]) {
  double line[2];
  sma_tension_line(c, length_m, state[0], state[1], line);
  double tension = line[0] > 0.0 ? line[0] : 0.0;
  sma_step_at_stress(c, state, current_a, c->stress_per_force_pa_n * tension, dt_s, out);
}
