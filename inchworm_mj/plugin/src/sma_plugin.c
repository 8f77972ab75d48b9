/* "inchworm.sma": the SMA spring as an actuator plugin on its tendon, heated by ctrl (A).

   compute (mj_fwdActuation, every step and every mj_forward): the spring's tension at the tendon's length from the
   state (sma_tension_line), with the spring's damping while taut, is the actuator's force (a tension only).
   advance (end of mj_step): the wire's temperature, phase and kinetic fronts move over the step at the heater current
   and the stress of that tension (sma_step). With drive_current_a > 0 the plugin switches the heater itself, the
   paper's square wave (drive_current_a for drive_on_s of every drive_period_s from drive_start_s), and ctrl is not
   read: a plain MuJoCo host runs the paper's drive. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "plugins.h"
#include "sma_law.h"

static const char* const NAME = "inchworm.sma";
static const char* const KINETICS[] = {"tanaka", "liang_rogers", NULL};
static const char* const FORCE_LAWS[] = {"spring", "paper", NULL};
static const char* const ASSEMBLIES[] = {"external", "embedded", NULL};

#define SMA_ATTRIBUTE(name) #name,
static const char* const ATTRIBUTES[] = {
  SMA_CONSTANTS(SMA_ATTRIBUTE)
  "damping_n_s_m", "initial_martensite", "drive_current_a", "drive_period_s", "drive_on_s", "drive_start_s",
};
#undef SMA_ATTRIBUTE
static int slot = -1;

typedef struct {
  const mjModel* model;  /* the model the config was read from (a host may step this data on another of its kind) */
  SmaConstants c;
  int actuator;
  double damping_n_s_m, initial_martensite, drive_current_a, drive_period_s, drive_on_s, drive_start_s;
  /* the last compute's inputs, for advance */
  int computed;
  double current_a, stress_pa;
} Sma;

static int nstate(const mjModel* m, int instance) {
  return SMA_NSTATE;
}

/* a constant's allowed range: codes are read as words; temperatures, positive quantities and coefficients */
static int read_constant(const mjModel* m, int instance, const char* name, double* out) {
  int choice = -2;
  if (!strcmp(name, "kinetics")) choice = config_choice(m, instance, NAME, name, KINETICS);
  if (!strcmp(name, "force_law")) choice = config_choice(m, instance, NAME, name, FORCE_LAWS);
  if (!strcmp(name, "embedded")) choice = config_choice(m, instance, NAME, name, ASSEMBLIES);
  if (choice != -2) {
    *out = choice;
    return choice >= 0;
  }
  if (!strcmp(name, "phase_change")) return config_number(m, instance, NAME, name, 0.0, 1.0, out);
  if (!strncmp(name, "paper_", 6)) return config_number(m, instance, NAME, name, -1e12, 1e12, out);
  if (!strcmp(name, "emissivity") || !strcmp(name, "sleeve_emissivity"))
    return config_number(m, instance, NAME, name, 0.0, 1.0, out);
  if (!strcmp(name, "latent_j") || !strncmp(name, "sleeve_", 7))
    return config_number(m, instance, NAME, name, 0.0, 1e12, out);
  return config_number(m, instance, NAME, name, 1e-30, 1e30, out);  /* strictly positive */
}

static int read_config(const mjModel* m, int instance, Sma* s) {
  double* c = (double*)&s->c;
  for (int i = 0; sma_constant_names[i]; i++) {
    if (!read_constant(m, instance, sma_constant_names[i], c + i)) return 0;
  }
  if (!(s->c.austenite_finish_k > s->c.austenite_start_k && s->c.martensite_start_k > s->c.martensite_finish_k)) {
    mju_warning("%s: config attributes 'austenite_finish_k' > 'austenite_start_k' and 'martensite_start_k' > "
                "'martensite_finish_k' are required", NAME);
    return 0;
  }
  if (s->c.embedded && !(s->c.sleeve_heat_capacity_j_k > 0.0)) {
    mju_warning("%s: config attribute 'sleeve_heat_capacity_j_k' must be positive for an embedded spring", NAME);
    return 0;
  }
  if (!config_number(m, instance, NAME, "damping_n_s_m", 0.0, 1e6, &s->damping_n_s_m) ||
      !config_number(m, instance, NAME, "initial_martensite", 0.0, 1.0, &s->initial_martensite) ||
      !config_number(m, instance, NAME, "drive_current_a", 0.0, 100.0, &s->drive_current_a) ||
      !config_number(m, instance, NAME, "drive_period_s", 0.0, 1e9, &s->drive_period_s) ||
      !config_number(m, instance, NAME, "drive_on_s", 0.0, 1e9, &s->drive_on_s) ||
      !config_number(m, instance, NAME, "drive_start_s", 0.0, 1e9, &s->drive_start_s)) {
    return 0;
  }
  if (s->drive_current_a > 0.0 && !(s->drive_period_s > 0.0 && s->drive_on_s <= s->drive_period_s)) {
    mju_warning("%s: config attributes 'drive_period_s' > 0 and 'drive_on_s' <= 'drive_period_s' are required "
                "with 'drive_current_a' > 0", NAME);
    return 0;
  }
  s->actuator = -1;
  for (int i = 0; i < m->nu; i++) {
    if (m->actuator_plugin[i] == instance) s->actuator = i;
  }
  if (s->actuator < 0 || m->actuator_trntype[s->actuator] != mjTRN_TENDON) {
    mju_warning("%s: the plugin must back an actuator on a tendon (the spring)", NAME);
    return 0;
  }
  return 1;
}

/* the initial state: the wire at ambient, unloaded, martensite fraction initial_martensite */
static void initial_state(const Sma* s, mjtNum* state) {
  memset(state, 0, sizeof(mjtNum) * SMA_NSTATE);
  state[0] = s->c.ambient_k;
  state[1] = s->initial_martensite;
  state[2] = sma_heating_progress(&s->c, s->c.ambient_k, 0.0);
  state[3] = sma_cooling_progress(&s->c, s->c.ambient_k, 0.0);
  state[4] = s->c.ambient_k;
}

static void reset(const mjModel* m, mjtNum* state, void* data, int instance) {
  Sma scratch;
  const Sma* s = data;
  if (!s) {
    if (!read_config(m, instance, &scratch)) {
      memset(state, 0, sizeof(mjtNum) * SMA_NSTATE);
      return;
    }
    s = &scratch;
  }
  initial_state(s, state);
}

static int init(const mjModel* m, mjData* d, int instance) {
  Sma* s = calloc(1, sizeof(Sma));
  if (!s || !read_config(m, instance, s)) {
    free(s);
    return -1;
  }
  s->model = m;
  d->plugin_data[instance] = (uintptr_t)s;
  return 0;
}

/* the instance's data, its config read again from m if the data is stepped on another model than the one it was
   made for (mujoco.batch's set_models: models of one layout, other parameters) */
static Sma* sma_data(const mjModel* m, mjData* d, int instance) {
  Sma* s = (Sma*)d->plugin_data[instance];
  if (s->model != m) {
    Sma fresh = *s;
    if (read_config(m, instance, &fresh)) {
      fresh.model = m;
      *s = fresh;
    }
  }
  return s;
}

static void destroy(mjData* d, int instance) {
  free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  const Sma* from = (const Sma*)src->plugin_data[instance];
  if ((dest->plugin_data[instance] || init(m, dest, instance) == 0) && from) {
    *(Sma*)dest->plugin_data[instance] = *from;
  }
}

/* the heater current (A) at time t: the plugin's own square wave, or ctrl (clamped to its range, never below 0) */
static double heater_current(const mjModel* m, const mjData* d, const Sma* s) {
  if (s->drive_current_a > 0.0) {
    double t = d->time - s->drive_start_s;
    return t >= 0.0 && fmod(t, s->drive_period_s) < s->drive_on_s ? s->drive_current_a : 0.0;
  }
  double current = d->ctrl[s->actuator];
  if (m->actuator_ctrllimited[s->actuator]) {
    const mjtNum* range = m->actuator_ctrlrange + 2*s->actuator;
    current = current < range[0] ? range[0] : (current > range[1] ? range[1] : current);
  }
  return current > 0.0 && isfinite(current) ? current : 0.0;
}

static void compute(const mjModel* m, mjData* d, int instance, int capability) {
  Sma* s = sma_data(m, d, instance);
  const mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  int a = s->actuator;
  double length = d->actuator_length[a], line[2];
  sma_tension_line(&s->c, length, state[0], state[1], line);
  double force = -line[0] - s->damping_n_s_m * d->actuator_velocity[a];  /* connectors cannot push */
  d->actuator_force[m->actuator_outadr[a]] = force < 0.0 ? force : 0.0;
  s->current_a = heater_current(m, d, s);
  s->stress_pa = s->c.stress_per_force_pa_n * (line[0] > 0.0 ? line[0] : 0.0);  /* the wire's, at this tension */
  s->computed = 1;
}

static void advance(const mjModel* m, mjData* d, int instance) {
  Sma* s = sma_data(m, d, instance);
  if (!s->computed) {
    return;
  }
  s->computed = 0;
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  sma_step_at_stress(&s->c, state, s->current_a, s->stress_pa, m->opt.timestep, state);
  state[SMA_CURRENT] = s->current_a;
}

void sma_rest(const mjModel* m, mjData* d, int instance, int nsteps) {
  Sma* s = sma_data(m, d, instance);
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  double length = d->actuator_length[s->actuator], dt = m->opt.timestep, time = d->time;
  for (int i = 0; i < nsteps; i++) {
    double current = heater_current(m, d, s);
    sma_step(&s->c, state, current, length, dt, state);
    state[SMA_CURRENT] = current;
    d->time += dt;
  }
  d->time = time;
}

int sma_instance(const mjModel* m, int instance) {
  return slot >= 0 && m->plugin[instance] == slot;
}

void sma_register(void) {
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = NAME;
  p.capabilityflags = mjPLUGIN_ACTUATOR;
  p.nattribute = sizeof(ATTRIBUTES) / sizeof(ATTRIBUTES[0]);
  p.attributes = ATTRIBUTES;
  p.nstate = nstate;
  p.init = init;
  p.destroy = destroy;
  p.copy = copy;
  p.reset = reset;
  p.compute = compute;
  p.advance = advance;
  slot = mjp_registerPlugin(&p);
}
