/* The project's MuJoCo engine plugins: "inchworm.sole" (passive: a foot's bristled sole) and "inchworm.sma"
   (actuator: the SMA spring heated by ctrl amperes), and the functions the package calls through ctypes. */
#ifndef INCHWORM_PLUGINS_H_
#define INCHWORM_PLUGINS_H_

#include <mujoco/mujoco.h>

#if defined(__GNUC__)
#define INCHWORM_API __attribute__((visibility("default")))
#else
#define INCHWORM_API
#endif

/* The sole plugin's state layout for rows R and elements n: z (R n 2), age (R n), shares (R), then these. */
enum { SOLE_LOAD = 0, SOLE_SLIDING, SOLE_TOUCHING, SOLE_FORCE_X, SOLE_FORCE_Y, SOLE_TAIL };
/* The SMA plugin's state: the law's five (sma_law.h), then the heater current of the last step. */
enum { SMA_CURRENT = 5, SMA_NSTATE = 6 };

void sole_register(void);
void sma_register(void);

/* Whether instance is one of this library's sole / SMA instances. */
int sole_instance(const mjModel* m, int instance);
int sma_instance(const mjModel* m, int instance);

/* A still sole over duration_s: its tips creep and age at the last step's load and shares (no physics step). */
void sole_rest(const mjModel* m, mjData* d, int instance, double duration_s);
/* nsteps SMA steps at the present length and current, the robot still. */
void sma_rest(const mjModel* m, mjData* d, int instance, int nsteps);

#endif  /* INCHWORM_PLUGINS_H_ */
