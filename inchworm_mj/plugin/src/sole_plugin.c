/* "inchworm.sole": a foot's bristled sole as a passive-force plugin on the foot's body.

   compute (mj_passive, every step and every mj_forward): each row's point is placed by the foot's pose; its height
   over the floor against the bristle length gives its share of the load (sole_row_shares); it moves with the foot's
   material point, v + w x r, over one step; the rows' elements take that move under their share of the tips' load
   (sole_rows_step, into scratch: the state is not touched), and the rows' forces act on the foot (qfrc_passive).
   advance (end of mj_step): the scratch becomes the state, and the tips' load follows this step's contact normal
   force on the foot's geom through a first-order lag of the bristles' retardation time. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "plugins.h"
#include "sole_law.h"

static const char* const NAME = "inchworm.sole";
#define MAX_ROWS 64
#define MAX_ELEMENTS 64

static const char* const ATTRIBUTES[] = {
  "geom", "site", "floor", "rows_x_m", "k_n_m", "w", "static", "kinetic", "length_m", "damping_time_s", "rate",
  "ref_speed_m_s", "dwell", "heal_s", "memory_m", "held_slip_m_s", "settled_age_s",
};
static int slot = -1;

typedef struct {
  const mjModel* model;  /* the model the config was read from (a host may step this data on another of its kind) */
  int body, geom, rows, n;
  double rows_local[MAX_ROWS][3];  /* the rows' points in the foot's frame (m) */
  double k[MAX_ELEMENTS], w[MAX_ELEMENTS];
  double static_mu[3], kinetic_mu[3];
  double length_m, floor_z_m, load_gain, settled_age_s;
  SoleRule rule;
  /* scratch of the last compute, committed by advance */
  int computed;
  double *z, *age, shares[MAX_ROWS], tail[SOLE_TAIL];
} Sole;

static int rows_of(const mjModel* m, int instance) {
  return config_numbers(m, instance, NAME, "rows_x_m", -1.0, 1.0, 0, MAX_ROWS, NULL);
}

static int elements_of(const mjModel* m, int instance) {
  return config_numbers(m, instance, NAME, "k_n_m", 0.0, 1e9, 0, MAX_ELEMENTS, NULL);
}

static int nstate(const mjModel* m, int instance) {
  int rows = rows_of(m, instance), n = elements_of(m, instance);
  return 3 * rows * n + rows + SOLE_TAIL;
}

static int read_config(const mjModel* m, int instance, Sole* s) {
  double rows_x[MAX_ROWS];
  int site;
  if (!(s->rows = config_numbers(m, instance, NAME, "rows_x_m", -1.0, 1.0, 0, MAX_ROWS, rows_x)) ||
      !(s->n = config_numbers(m, instance, NAME, "k_n_m", 0.0, 1e9, 0, MAX_ELEMENTS, s->k)) ||
      !config_numbers(m, instance, NAME, "w", 0.0, 1.0, s->n, MAX_ELEMENTS, s->w) ||
      !config_numbers(m, instance, NAME, "static", 1e-6, 100.0, 3, 3, s->static_mu) ||
      !config_numbers(m, instance, NAME, "kinetic", 1e-6, 100.0, 3, 3, s->kinetic_mu) ||
      !config_number(m, instance, NAME, "length_m", 1e-9, 1.0, &s->length_m) ||
      !config_number(m, instance, NAME, "damping_time_s", 0.0, 1e3, &s->rule.damping_time_s) ||
      !config_number(m, instance, NAME, "rate", 1e-6, 10.0, &s->rule.rate) ||
      !config_number(m, instance, NAME, "ref_speed_m_s", 1e-12, 1e3, &s->rule.ref_speed_m_s) ||
      !config_number(m, instance, NAME, "dwell", 0.0, 1.0, &s->rule.dwell) ||
      !config_number(m, instance, NAME, "heal_s", 1e-12, 1e9, &s->rule.heal_s) ||
      !config_number(m, instance, NAME, "memory_m", 1e-15, 1.0, &s->rule.memory_m) ||
      !config_number(m, instance, NAME, "held_slip_m_s", 0.0, 1e3, &s->rule.held_slip_m_s) ||
      !config_number(m, instance, NAME, "settled_age_s", 0.0, 1e12, &s->settled_age_s)) {
    return 0;
  }
  if ((s->geom = config_object(m, instance, NAME, "geom", mjOBJ_GEOM)) < 0 ||
      (site = config_object(m, instance, NAME, "site", mjOBJ_SITE)) < 0) {
    return 0;
  }
  int floor = config_object(m, instance, NAME, "floor", mjOBJ_GEOM);
  if (floor < 0) {
    return 0;
  }
  if (m->geom_type[floor] != mjGEOM_PLANE || m->geom_bodyid[floor] != 0) {
    mju_warning("%s: config attribute 'floor' names geom %d; allowed: a plane of the world body", NAME, floor);
    return 0;
  }
  s->body = m->geom_bodyid[s->geom];
  if (m->body_plugin[s->body] != instance || m->site_bodyid[site] != s->body) {
    mju_warning("%s: config attributes 'geom' and 'site' must belong to the body the plugin is declared in", NAME);
    return 0;
  }
  s->floor_z_m = m->geom_pos[3*floor + 2];
  for (int r = 0; r < s->rows; r++) {
    for (int j = 0; j < 3; j++) s->rows_local[r][j] = m->site_pos[3*site + j];
    s->rows_local[r][0] += rows_x[r];
  }
  /* the tips' share of the normal load follows the foot's through the bristles' own viscoelastic response */
  s->load_gain = m->opt.timestep / (m->opt.timestep + s->rule.damping_time_s);
  return 1;
}

static void reset(const mjModel* m, mjtNum* state, void* data, int instance) {
  int rows = rows_of(m, instance), n = elements_of(m, instance);
  double age = 0.0;
  if (data) {
    age = ((Sole*)data)->settled_age_s;
  } else if (!config_number(m, instance, NAME, "settled_age_s", 0.0, 1e12, &age)) {
    age = 0.0;
  }
  memset(state, 0, sizeof(mjtNum) * nstate(m, instance));
  for (int i = 0; i < rows * n; i++) state[2*rows*n + i] = age;
  state[3*rows*n + rows + SOLE_LOAD] = NAN;  /* no step yet: the first contact sets it */
}

static int init(const mjModel* m, mjData* d, int instance) {
  Sole* s = calloc(1, sizeof(Sole));
  if (!s || !read_config(m, instance, s)) {
    free(s);
    return -1;
  }
  s->z = calloc(3 * s->rows * s->n, sizeof(double));
  if (!s->z) {
    free(s);
    return -1;
  }
  s->age = s->z + 2 * s->rows * s->n;
  s->model = m;
  d->plugin_data[instance] = (uintptr_t)s;
  return 0;
}

/* the instance's data, its config read again from m if the data is stepped on another model than the one it was
   made for (mujoco.batch's set_models: models of one layout, other parameters) */
static Sole* sole_data(const mjModel* m, mjData* d, int instance) {
  Sole* s = (Sole*)d->plugin_data[instance];
  if (s->model != m) {
    Sole fresh = *s;
    if (read_config(m, instance, &fresh) && fresh.rows == s->rows && fresh.n == s->n) {
      fresh.model = m;
      *s = fresh;
    }
  }
  return s;
}

static void destroy(mjData* d, int instance) {
  Sole* s = (Sole*)d->plugin_data[instance];
  if (s) {
    free(s->z);
    free(s);
  }
  d->plugin_data[instance] = 0;
}

static void copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  const Sole* from = (const Sole*)src->plugin_data[instance];
  if ((dest->plugin_data[instance] || init(m, dest, instance) == 0) && from) {
    Sole* to = (Sole*)dest->plugin_data[instance];
    to->computed = from->computed;
    memcpy(to->z, from->z, sizeof(double) * 3 * from->rows * from->n);
    memcpy(to->shares, from->shares, sizeof(to->shares));
    memcpy(to->tail, from->tail, sizeof(to->tail));
  }
}

static void compute(const mjModel* m, mjData* d, int instance, int capability) {
  Sole* s = sole_data(m, d, instance);
  const mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  int rows = s->rows, n = s->n, b = s->body;
  const mjtNum *pos = d->xpos + 3*b, *mat = d->xmat + 9*b, *com = d->xipos + 3*b, *cvel = d->cvel + 6*b;
  const mjtNum* root = d->subtree_com + 3*m->body_rootid[b];
  double dt = m->opt.timestep;
  double offsets[MAX_ROWS][3], heights[MAX_ROWS], moves[2*MAX_ROWS], forces[2*MAX_ROWS];
  double wx = cvel[0], wy = cvel[1], wz = cvel[2];
  /* the foot's linear velocity at its centre of mass (cvel is about the subtree centre of mass of its root) */
  double cx = com[0] - root[0], cy = com[1] - root[1], cz = com[2] - root[2];
  double ux = cvel[3] - (cy * wz - cz * wy), uy = cvel[4] - (cz * wx - cx * wz);
  for (int r = 0; r < rows; r++) {
    const double* l = s->rows_local[r];
    double rx = mat[0]*l[0] + mat[1]*l[1] + mat[2]*l[2] + pos[0] - com[0];
    double ry = mat[3]*l[0] + mat[4]*l[1] + mat[5]*l[2] + pos[1] - com[1];
    double rz = mat[6]*l[0] + mat[7]*l[1] + mat[8]*l[2] + pos[2] - com[2];
    offsets[r][0] = rx; offsets[r][1] = ry; offsets[r][2] = rz;
    heights[r] = com[2] + rz - s->floor_z_m;
    moves[2*r] = (ux + wy * rz - wz * ry) * dt;
    moves[2*r + 1] = (uy + wz * rx - wx * rz) * dt;
  }
  memcpy(s->z, state, sizeof(double) * 3 * rows * n);  /* z and age */
  const mjtNum* tail = state + 3*rows*n + rows;
  double load = isnan(tail[SOLE_LOAD]) ? 0.0 : tail[SOLE_LOAD];
  int touching = sole_row_shares(heights, rows, s->length_m, s->shares);
  int sliding = sole_rows_step(s->z, s->age, s->k, s->w, rows, n, s->static_mu, s->kinetic_mu, moves, s->shares,
                               load, dt, &s->rule, forces);
  mjtNum force[3] = {0, 0, 0}, torque[3] = {0, 0, 0};
  for (int r = 0; r < rows; r++) {
    double fx = forces[2*r], fy = forces[2*r + 1];
    double rx = offsets[r][0], ry = offsets[r][1], rz = offsets[r][2];
    force[0] += fx;
    force[1] += fy;
    torque[0] -= rz * fy;
    torque[1] += rz * fx;
    torque[2] += rx * fy - ry * fx;
  }
  mj_applyFT(m, d, force, torque, com, b, d->qfrc_passive);
  s->tail[SOLE_LOAD] = tail[SOLE_LOAD];
  s->tail[SOLE_SLIDING] = sliding;
  s->tail[SOLE_TOUCHING] = touching;
  s->tail[SOLE_FORCE_X] = force[0];
  s->tail[SOLE_FORCE_Y] = force[1];
  s->computed = 1;
}

/* the normal force (N) of the foot geom's contacts at the last solve */
static double contact_normal(const mjModel* m, const mjData* d, int geom) {
  double normal = 0.0;
  mjtNum f[6];
  for (int i = 0; i < d->ncon; i++) {
    const mjContact* c = d->contact + i;
    if ((c->geom[0] == geom || c->geom[1] == geom) && c->efc_address >= 0) {
      mj_contactForce(m, d, i, f);
      normal += f[0];
    }
  }
  return normal;
}

static void advance(const mjModel* m, mjData* d, int instance) {
  Sole* s = sole_data(m, d, instance);
  if (!s->computed) {
    return;
  }
  s->computed = 0;
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  int rows = s->rows, n = s->n;
  memcpy(state, s->z, sizeof(double) * 3 * rows * n);
  memcpy(state + 3*rows*n, s->shares, sizeof(double) * rows);
  mjtNum* tail = state + 3*rows*n + rows;
  memcpy(tail, s->tail, sizeof(s->tail));
  double normal = contact_normal(m, d, s->geom);
  tail[SOLE_LOAD] = isnan(tail[SOLE_LOAD]) ? normal : tail[SOLE_LOAD] + s->load_gain * (normal - tail[SOLE_LOAD]);
}

void sole_rest(const mjModel* m, mjData* d, int instance, double duration_s) {
  Sole* s = sole_data(m, d, instance);
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  int rows = s->rows, n = s->n;
  double moves[2*MAX_ROWS] = {0}, forces[2*MAX_ROWS];
  mjtNum* tail = state + 3*rows*n + rows;
  double load = isnan(tail[SOLE_LOAD]) ? 0.0 : tail[SOLE_LOAD];
  tail[SOLE_SLIDING] = sole_rows_step(state, state + 2*rows*n, s->k, s->w, rows, n, s->static_mu, s->kinetic_mu,
                                      moves, state + 3*rows*n, load, duration_s, &s->rule, forces);
  double fx = 0.0, fy = 0.0;
  for (int r = 0; r < rows; r++) {
    fx += forces[2*r];
    fy += forces[2*r + 1];
  }
  tail[SOLE_FORCE_X] = fx;
  tail[SOLE_FORCE_Y] = fy;
}

int sole_instance(const mjModel* m, int instance) {
  return slot >= 0 && m->plugin[instance] == slot;
}

void sole_register(void) {
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = NAME;
  p.capabilityflags = mjPLUGIN_PASSIVE;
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
