#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char* value_of(const mjModel* m, int instance, const char* attribute) {
  const char* value = mj_getPluginConfig(m, instance, attribute);
  return value && value[0] ? value : NULL;
}

/* the next number of text at *cursor: 1 and *out, 0 at the end, -1 where the text is not a number */
static int next_number(const char** cursor, double* out) {
  const char* s = *cursor;
  while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
  if (!*s) {
    *cursor = s;
    return 0;
  }
  char* end;
  errno = 0;
  double x = strtod(s, &end);
  if (end == s || errno == ERANGE || !isfinite(x) ||
      (*end && *end != ' ' && *end != '\t' && *end != '\n' && *end != '\r')) {
    return -1;
  }
  *out = x;
  *cursor = end;
  return 1;
}

int config_numbers(const mjModel* m, int instance, const char* plugin, const char* attribute, double lo, double hi,
                   int count, int max, double* out) {
  const char* value = value_of(m, instance, attribute);
  if (!value) {
    if (out) mju_warning("%s: config attribute '%s' is missing", plugin, attribute);
    return 0;
  }
  const char* cursor = value;
  int n = 0;
  double x;
  int got;
  while ((got = next_number(&cursor, &x)) == 1) {
    if (out) {
      if (n >= max) {
        mju_warning("%s: config attribute '%s' has more than %d numbers", plugin, attribute, max);
        return 0;
      }
      if (!(x >= lo && x <= hi)) {
        mju_warning("%s: config attribute '%s' is %g; allowed: %g to %g", plugin, attribute, x, lo, hi);
        return 0;
      }
      out[n] = x;
    }
    n++;
  }
  if (got < 0 || n == 0) {
    if (out) mju_warning("%s: config attribute '%s' is '%s'; allowed: numbers", plugin, attribute, value);
    return 0;
  }
  if (out && count > 0 && n != count) {
    mju_warning("%s: config attribute '%s' has %d numbers; allowed: %d", plugin, attribute, n, count);
    return 0;
  }
  return n;
}

int config_number(const mjModel* m, int instance, const char* plugin, const char* attribute, double lo, double hi,
                  double* out) {
  return config_numbers(m, instance, plugin, attribute, lo, hi, 1, 1, out) == 1;
}

int config_choice(const mjModel* m, int instance, const char* plugin, const char* attribute,
                  const char* const* words) {
  const char* value = value_of(m, instance, attribute);
  if (value) {
    for (int i = 0; words[i]; i++) {
      if (strcmp(value, words[i]) == 0) return i;
    }
  }
  char allowed[256] = "";
  for (int i = 0; words[i]; i++) {
    if (i) strncat(allowed, ", ", sizeof(allowed) - strlen(allowed) - 1);
    strncat(allowed, words[i], sizeof(allowed) - strlen(allowed) - 1);
  }
  mju_warning("%s: config attribute '%s' is '%s'; allowed: %s", plugin, attribute, value ? value : "missing",
              allowed);
  return -1;
}

int config_object(const mjModel* m, int instance, const char* plugin, const char* attribute, mjtObj obj) {
  const char* value = value_of(m, instance, attribute);
  int id = value ? mj_name2id(m, obj, value) : -1;
  if (id < 0) {
    mju_warning("%s: config attribute '%s' is '%s'; allowed: the name of a %s of the model", plugin, attribute,
                value ? value : "missing", mju_type2Str(obj));
  }
  return id;
}
