/* The bristled sole's law (pure functions, no MuJoCo): generalised Maxwell-slip elements in rows of bristles,
   their tips sliding by a rate law with an optional dwell peak (docs/friction.md). SI units throughout. */
#ifndef INCHWORM_SOLE_LAW_H_
#define INCHWORM_SOLE_LAW_H_

enum { SOLE_FORWARD = 0, SOLE_BACKWARD = 1, SOLE_SIDEWAYS = 2 };

/* The tips' rate law and dwell peak, the same for every element of a sole. */
typedef struct {
  double rate;            /* relative rise of the coefficient per e-fold of slip speed */
  double ref_speed_m_s;   /* speed at which the coefficient is the surface's kinetic one */
  double dwell;           /* share of the static excess regained at rest (0: off) */
  double heal_s;          /* healing time of the dwell peak (s) */
  double memory_m;        /* slip that renews the tips' contacts (m) */
  double held_slip_m_s;   /* tips slipping slower than this count as held */
  double damping_time_s;  /* the elements' Kelvin-Voigt retardation time (s) */
} SoleRule;

/* Coefficient for sliding along (ux, uy) of a [forward, backward, sideways] triple (elliptic in between). */
double sole_directional_coefficient(const double coeffs[3], double ux, double uy);

/* The tips' coefficient at the reference speed, of contacts age_s old. */
double sole_reference_coefficient(const double static_mu[3], double mu_k, double ux, double uy, double age_s,
                                  double dwell, double heal_s);

/* Slip speed (m/s) of an element dragged to deflection_m this step: backward Euler of spring and rate law. */
double sole_slip_speed(double deflection_m, double stiffness_n_m, double scale_n, double ratio, double dt,
                       double ref_speed_m_s);

/* Age (s) of a tip's contacts after a step dt in which it slid slip_m (aging law, exact at constant speed). */
double sole_contact_age(double age_s, double slip_m, double dt, double memory_m);

/* One step of one sole's n elements moved by (dx, dy) under normal_n: z (n x 2) and age (n) in place; the force on
   the foot into force[2]; returns how many elements slip faster than the held slip speed. */
int sole_step(double* z, double* age, const double* k, const double* w, int n, const double static_mu[3],
              const double kinetic_mu[3], double dx, double dy, double normal_n, double dt, const SoleRule* rule,
              double force[2]);

/* The rows' shares of the normal load from their bases' heights over the surface; returns the rows touching. */
int sole_row_shares(const double* heights_m, int rows, double length_m, double* shares);

/* One step of a sole in rows (z: rows x n x 2, age: rows x n, moves and forces: rows x 2); returns the elements
   slipping. A lifted row (share 0) springs back straight on fresh contacts (z = 0, age = 0). */
int sole_rows_step(double* z, double* age, const double* k, const double* w, int rows, int n,
                   const double static_mu[3], const double kinetic_mu[3], const double* moves, const double* shares,
                   double normal_n, double dt, const SoleRule* rule, double* forces);

#endif  /* INCHWORM_SOLE_LAW_H_ */
