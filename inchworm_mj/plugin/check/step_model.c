// step_model: the plugin library's sanitizer check (inchworm_mj/plugin/sanitize.sh builds and runs it).
// usage: step_model MODEL.xml STEPS LIBRARY.so
// Loads the plugin library (mj_loadPluginLibrary), then the model, steps it STEPS times and prints the final time
// and qpos[0]; exits 1 on any MuJoCo error or warning (a bad qacc, an unstable step), a non-finite state, or bad
// arguments. Everything it made is freed before it exits, so that LeakSanitizer sees only what the plugins leak.
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <mujoco/mujoco.h>

static int warned = 0;

static void on_error(const char* msg) {
  fprintf(stderr, "step_model: MuJoCo error: %s\n", msg);
  exit(1);
}

static void on_warning(const char* msg) {
  fprintf(stderr, "step_model: MuJoCo warning: %s\n", msg);
  warned = 1;
}

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: %s MODEL.xml STEPS LIBRARY.so\n", argv[0]);
    return 2;
  }
  char* end = NULL;
  long steps = strtol(argv[2], &end, 10);
  if (*argv[2] == '\0' || *end != '\0' || steps < 0) {
    fprintf(stderr, "step_model: STEPS: got %s; allowed: an integer >= 0\n", argv[2]);
    return 2;
  }
  mju_user_error = on_error;
  mju_user_warning = on_warning;
  mj_loadPluginLibrary(argv[3]);

  char error[1000] = "";
  mjModel* m = mj_loadXML(argv[1], NULL, error, sizeof(error));
  if (!m) {
    fprintf(stderr, "step_model: cannot load %s: %s\n", argv[1], error);
    return 1;
  }
  mjData* d = mj_makeData(m);
  if (!d) {
    fprintf(stderr, "step_model: mj_makeData failed\n");
    mj_deleteModel(m);
    return 1;
  }
  int status = 0;
  for (long i = 0; i < steps; i++) {
    mj_step(m, d);
    for (int w = 0; w < mjNWARNING; w++) {
      if (d->warning[w].number > 0) {
        fprintf(stderr, "step_model: warning %d at step %ld (t = %g s, info %d)\n", w, i, d->time,
                d->warning[w].lastinfo);
        status = 1;
      }
    }
    if (status) break;
  }
  for (long i = 0; i < (long)m->nq && !status; i++) {
    if (!isfinite(d->qpos[i])) {
      fprintf(stderr, "step_model: qpos[%ld] is not finite\n", i);
      status = 1;
    }
  }
  printf("nplugin %ld steps %ld time %.6f qpos0 %.9g\n", (long)m->nplugin, steps, d->time, m->nq ? d->qpos[0] : 0.0);
  mj_deleteData(d);
  mj_deleteModel(m);
  return status || warned;
}
