/* Reading a plugin instance's config attributes: a missing, non-numeric or out-of-range value is reported with
   mju_warning, naming the plugin and the attribute, and the reader returns 0 (the caller's init then fails, so the
   model does not compile). */
#ifndef INCHWORM_CONFIG_H_
#define INCHWORM_CONFIG_H_

#include <mujoco/mujoco.h>

/* One number in [lo, hi] into *out; returns 1, or 0 after a warning. */
int config_number(const mjModel* m, int instance, const char* plugin, const char* attribute, double lo, double hi,
                  double* out);

/* Numbers (whitespace-separated), each in [lo, hi], into out (at most max; exactly count if count > 0); returns how
   many, or 0 after a warning. With out NULL, only counts (no warning). */
int config_numbers(const mjModel* m, int instance, const char* plugin, const char* attribute, double lo, double hi,
                   int count, int max, double* out);

/* The index of the attribute's word in the NULL-terminated words, or -1 after a warning. */
int config_choice(const mjModel* m, int instance, const char* plugin, const char* attribute,
                  const char* const* words);

/* The id of the named object of type obj, or -1 after a warning. */
int config_object(const mjModel* m, int instance, const char* plugin, const char* attribute, mjtObj obj);

#endif  /* INCHWORM_CONFIG_H_ */
