/* The SMA spring as one lumped element (pure functions, no MuJoCo): thermal balance with Joule heating, latent heat
   and the assembly's heat path; Tanaka or Liang-Rogers phase kinetics with stress-shifted bands; the one-way spring
   law or the paper's eq. 7 (docs/architecture.md, "SMA"). SI units throughout. */
#ifndef INCHWORM_SMA_LAW_H_
#define INCHWORM_SMA_LAW_H_

/* The constants of one spring in its surroundings, in the order of the plugin's config attributes
   (sma_attributes); codes are whole numbers. */
#define SMA_CONSTANTS(X)                                                                                        \
  X(heat_capacity_j_k) X(latent_j) X(conductance_w_k) X(surface_m2) X(emissivity) X(ambient_k)                  \
  X(resistance_martensite_ohm) X(resistance_austenite_ohm) X(phase_change) X(kinetics)                          \
  X(austenite_start_k) X(austenite_finish_k) X(martensite_start_k) X(martensite_finish_k)                       \
  X(stress_coeff_austenite_pa_k) X(stress_coeff_martensite_pa_k) X(stress_per_force_pa_n)                       \
  X(embedded) X(sleeve_heat_capacity_j_k) X(sleeve_wire_conductance_w_k) X(sleeve_air_conductance_w_k)          \
  X(sleeve_surface_m2) X(sleeve_emissivity)                                                                     \
  X(force_law) X(rate_martensite_n_m) X(rate_austenite_n_m) X(austenite_length_m) X(martensite_set_m)           \
  X(paper_a1) X(paper_a2) X(paper_a3) X(paper_b1) X(paper_b2) X(paper_b3) X(wire_area_m2) X(reference_length_m)

#define SMA_FIELD(name) double name;
typedef struct { SMA_CONSTANTS(SMA_FIELD) } SmaConstants;
#undef SMA_FIELD

enum { SMA_TANAKA = 0, SMA_LIANG_ROGERS = 1 };  /* kinetics */
enum { SMA_SPRING_LAW = 0, SMA_PAPER_LAW = 1 };  /* force_law */
enum { SMA_STATE = 5 };  /* T (K), xi, heating front, cooling front, T_sleeve (K; ambient-free when external) */

/* The names of the constants, in order (NULL-terminated), and how many there are. */
extern const char* const sma_constant_names[];
int sma_constant_count(void);

/* (tension N, d tension / d length N/m) at this length, temperature and phase, before clamping to tension. */
void sma_tension_line(const SmaConstants* c, double length_m, double temp_k, double xi, double out[2]);

/* The part u in [0, 1] of the heating (cooling) band crossed at this temperature and stress. */
double sma_heating_progress(const SmaConstants* c, double temp_k, double stress_pa);
double sma_cooling_progress(const SmaConstants* c, double temp_k, double stress_pa);

/* (xi, heating front, cooling front) after the state moves to (temp_k, stress_pa). */
void sma_transform(const SmaConstants* c, double xi, double heat_front, double cool_front, double temp_k,
                   double stress_pa, double out[3]);

/* The state after dt_s at heater current current_a with the wire stress stress_pa (Pa): state and out may alias. */
void sma_step_at_stress(const SmaConstants* c, const double state[SMA_STATE], double current_a, double stress_pa,
                        double dt_s, double out[SMA_STATE]);

/* The state after dt_s at constant current and length (the wire's stress: the tension at that length). */
void sma_step(const SmaConstants* c, const double state[SMA_STATE], double current_a, double length_m, double dt_s,
              double out[SMA_STATE]);

#endif  /* INCHWORM_SMA_LAW_H_ */
