/* The C boundary under attack: 100 000 calls of random API functions with
 * random arguments (NULL, NaN, ±inf, 0, negative and huge values and sizes,
 * a wrong struct_size), from a fixed seed, on up to four live domains (never
 * one that was destroyed). Run under ASan+UBSan (ctest fuzz_asan_ubsan), it
 * passes when no sanitizer reports and every call keeps the contract:
 * - the status is a known one, and WSPH_ERR_INTERNAL (a caught panic) never
 *   comes;
 * - a failure leaves a message naming what was wrong;
 * - what a successful call writes is finite: no NaN reaches a sample, a
 *   force or the statistics;
 * - no step goes WSPH_ERR_UNSTABLE: whatever the library accepted, it can
 *   simulate;
 * - wsph_domain_simulate and wsph_domain_fetch_results are among the calls,
 *   so every other call also comes while background work is in flight.
 * A count of each status per function is printed at the end. The sequence
 * is fixed for a given compiler: C leaves the order in which a call's
 * arguments (and so their draws) are evaluated unspecified. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "windsph.h"

#define CALLS 100000
#define SLOTS 4
#define GRID 64
#define BATCH 64
#define FUNCTIONS 20

static uint64_t state = 0x9E3779B97F4A7C15u;

/* xorshift64*: a fixed sequence on every machine. */
static uint64_t next(void) {
  state ^= state >> 12;
  state ^= state << 25;
  state ^= state >> 27;
  return state * 2685821657736338717u;
}

#define PICK(pool) ((pool)[next() % (sizeof(pool) / sizeof((pool)[0]))])
#define CHANCE(n) (next() % (n) == 0)

static const char *names[FUNCTIONS] = {
    "config_default", "config_preset",   "domain_create",      "domain_destroy",
    "load_heightmap", "load_heightmap_file", "set_geo_origin", "geo_to_local",
    "local_to_geo",   "terrain_height",  "set_global_wind",    "set_center",
    "step",           "sample_wind",     "sample_wind_batch",  "sample_force",
    "stats",          "last_error_message", "simulate",        "fetch_results"};
static unsigned long counts[FUNCTIONS][12];
static WsphDomain *slots[SLOTS];
static int failures;

static void check(int function, WsphStatus s, unsigned long call) {
  char msg[256];
  if (s > WSPH_ERR_BUSY) {
    fprintf(stderr, "fuzz_test: call %lu, %s: unknown status %u\n", call, names[function], (unsigned)s);
    failures++;
    return;
  }
  counts[function][s]++;
  if (s == WSPH_ERR_INTERNAL) {
    wsph_last_error_message(msg, sizeof msg);
    fprintf(stderr, "fuzz_test: call %lu, %s: WSPH_ERR_INTERNAL (%s)\n", call, names[function], msg);
    failures++;
  } else if (s != WSPH_OK && wsph_last_error_message(msg, sizeof msg) == 0) {
    fprintf(stderr, "fuzz_test: call %lu, %s: status %u without a message\n", call, names[function], (unsigned)s);
    failures++;
  }
}

static void finite_or_fail(const float *v, size_t n, unsigned long call, const char *what) {
  size_t i;
  for (i = 0; i < n; i++)
    if (!isfinite(v[i])) {
      fprintf(stderr, "fuzz_test: call %lu: %s holds a non-finite value\n", call, what);
      failures++;
      return;
    }
}

/* A domain argument: NULL now and then, otherwise a live slot (NULL when
 * that slot is empty). */
static WsphDomain *some_domain(void) {
  int k;
  if (CHANCE(16)) return NULL;
  for (k = 0; k < SLOTS; k++) {
    WsphDomain *d = slots[next() % SLOTS];
    if (d) return d;
  }
  return NULL;
}

static const double anything[] = {NAN, INFINITY, -INFINITY, 0.0, -0.0, -1.0, 1e-300, 1e300,
                                  -1e9, 1e9, 0.5, 50.0, -120.0, 200.0, 1e6, 3600.0};
/* The same for float arguments (a double beyond a float's range does not
 * convert: undefined behaviour in C). */
static const float anything_f[] = {NAN, INFINITY, -INFINITY, 0.0f, -0.0f, -1.0f, 1e-38f, 3e38f,
                                   -1e9f, 1e9f, 0.5f, 50.0f, -120.0f, 200.0f, 1e6f, 3600.0f};

int main(void) {
  static float ridge[GRID * GRID], holey[GRID * GRID], flat[4];
  static double positions[BATCH * 3];
  static WsphSample samples[BATCH];
  static WsphProbe probes[BATCH];
  unsigned long call;
  int f, s, i, j;
  for (j = 0; j < GRID; j++)
    for (i = 0; i < GRID; i++) {
      double x = (i - GRID / 2) * 20.0;
      ridge[j * GRID + i] = (float)(150.0 * exp(-(x / 300.0) * (x / 300.0)));
      holey[j * GRID + i] = ridge[j * GRID + i];
    }
  holey[GRID * GRID / 2] = NAN;
  holey[7] = INFINITY;
  memset(flat, 0, sizeof flat);

  for (call = 0; call < CALLS; call++) {
    /* Creating and destroying less often than the rest, so that the
     * domains live long enough to be stepped and sampled. */
    int function = (int)(next() % (FUNCTIONS + 30));
    WsphConfig cfg;
    WsphStatus st = WSPH_OK;
    if (function >= FUNCTIONS) function = 4 + (function - FUNCTIONS) % (FUNCTIONS - 4);
    if ((function == 2 || function == 3) && CHANCE(3)) function = 12;
    switch (function) {
    case 0: /* config_default: a void function; NULL must be harmless. */
      wsph_config_default(CHANCE(4) ? NULL : &cfg);
      break;
    case 1: {
      static const WsphPreset presets[] = {WSPH_PRESET_FAST, WSPH_PRESET_BALANCED, WSPH_PRESET_ACCURATE, 3, 77,
                                           UINT32_MAX};
      wsph_config_default(&cfg);
      if (CHANCE(4)) cfg.struct_size = (uint32_t)next();
      st = wsph_config_preset(CHANCE(5) ? NULL : &cfg, PICK(presets));
      break;
    }
    case 2: {
      static const double spacings[] = {NAN, INFINITY, -1.0, 0.0, 1e-9, 20.0, 50.0, 1e12};
      static const double extents[] = {NAN, -1.0, 0.0, 100.0, 200.0, 1e9};
      static const double heights[] = {NAN, -5.0, 0.0, 100.0, 200.0, 1e9};
      static const uint32_t small[] = {0, 1, 2, 1025, UINT32_MAX};
      static const uint32_t substeps[] = {0, 1, 2, 64};
      static const double ratios[] = {NAN, 0.0, 1.0, 2.0, 2.5, 5.0};
      static const double winds[] = {NAN, -1.0, 0.0, 15.0, 30.0, 501.0};
      WsphDomain *d = NULL;
      int slot = (int)(next() % SLOTS);
      wsph_config_default(&cfg);
      if (CHANCE(3)) wsph_config_preset(&cfg, WSPH_PRESET_FAST);
      cfg.particle_spacing_m = CHANCE(8) ? PICK(spacings) : 50.0;
      cfg.half_extent_x_m = CHANCE(8) ? PICK(extents) : 200.0;
      cfg.half_extent_y_m = CHANCE(8) ? PICK(extents) : 100.0;
      cfg.height_m = CHANCE(8) ? PICK(heights) : 200.0;
      if (CHANCE(12)) cfg.dimensions = PICK(small);
      if (CHANCE(12)) cfg.threads = PICK(small);
      /* Few substeps per step, so that a step of up to an hour stays cheap. */
      cfg.max_substeps = CHANCE(12) ? PICK(substeps) : 8;
      if (CHANCE(12)) cfg.flags = (uint32_t)next();
      if (CHANCE(12)) cfg.solver = PICK(small);
      if (CHANCE(12)) cfg.wall = PICK(small);
      if (CHANCE(12)) cfg.smoothing_ratio = PICK(ratios);
      if (CHANCE(12)) cfg.max_wind_mps = PICK(winds);
      if (CHANCE(16)) cfg.viscosity_alpha = PICK(anything);
      if (CHANCE(16)) cfg.reynolds_number = PICK(anything);
      if (CHANCE(16)) cfg.cfl = PICK(anything);
      if (CHANCE(16)) cfg.rest_density_kgm3 = PICK(anything);
      if (CHANCE(16)) cfg.roughness_length_m = PICK(anything);
      if (CHANCE(16)) cfg.struct_size = (uint32_t)(next() % 1024);
      if (slots[slot]) {
        wsph_domain_destroy(slots[slot]);
        slots[slot] = NULL;
      }
      st = wsph_domain_create(CHANCE(20) ? NULL : &cfg, CHANCE(20) ? NULL : &d);
      if (st == WSPH_OK) slots[slot] = d;
      break;
    }
    case 3: {
      int slot = (int)(next() % SLOTS);
      if (CHANCE(5)) {
        wsph_domain_destroy(NULL);
      } else {
        wsph_domain_destroy(slots[slot]);
        slots[slot] = NULL;
      }
      break;
    }
    case 4: {
      /* Sizes that fit the buffers, or that the library must refuse
       * before reading (0, overflowing or beyond its grid limit). */
      static const uint32_t shapes[][2] = {{0, 5}, {5, 0}, {1, 1}, {2, 2}, {GRID, GRID}, {GRID, 32},
                                           {UINT32_MAX, 1}, {65536, 65536}, {UINT32_MAX, UINT32_MAX}};
      static const double cells[] = {NAN, -1.0, 0.0, 1e-9, 1e12};
      const float *h = CHANCE(16) ? NULL : (CHANCE(6) ? holey : ridge);
      int k = CHANCE(3) ? (int)(next() % (sizeof shapes / sizeof shapes[0])) : 4;
      if (shapes[k][0] == 2 && h) h = flat;
      st = wsph_domain_load_heightmap(some_domain(), h, shapes[k][0], shapes[k][1], CHANCE(8) ? PICK(cells) : 20.0,
                                      CHANCE(8) ? PICK(cells) : 20.0, CHANCE(8) ? PICK(anything) : -640.0,
                                      CHANCE(8) ? PICK(anything) : -640.0);
      break;
    }
    case 5: {
      static const char *paths[] = {NULL, "", "/nonexistent/dem.asc", "/", "/dev/null"};
      st = wsph_domain_load_heightmap_file(some_domain(), PICK(paths));
      break;
    }
    case 6:
      st = wsph_domain_set_geo_origin(some_domain(), CHANCE(3) ? PICK(anything) : 36.9,
                                      CHANCE(3) ? PICK(anything) : -84.2);
      break;
    case 7: {
      double xyz[3];
      st = wsph_domain_geo_to_local(some_domain(), CHANCE(3) ? PICK(anything) : 36.9,
                                    CHANCE(3) ? PICK(anything) : -84.2, CHANCE(3) ? PICK(anything) : 500.0,
                                    CHANCE(8) ? NULL : xyz);
      if (st == WSPH_OK && !(isfinite(xyz[0]) && isfinite(xyz[1]) && isfinite(xyz[2]))) {
        fprintf(stderr, "fuzz_test: call %lu: a non-finite local position\n", call);
        failures++;
      }
      break;
    }
    case 8: {
      double lat, lon;
      st = wsph_domain_local_to_geo(some_domain(), CHANCE(3) ? PICK(anything) : 100.0,
                                    CHANCE(3) ? PICK(anything) : -50.0, CHANCE(8) ? NULL : &lat,
                                    CHANCE(8) ? NULL : &lon);
      break;
    }
    case 9: {
      double z;
      st = wsph_domain_terrain_height(some_domain(), CHANCE(3) ? PICK(anything) : 10.0,
                                      CHANCE(3) ? PICK(anything) : -30.0, CHANCE(8) ? NULL : &z);
      if (st == WSPH_OK && !isfinite(z)) {
        fprintf(stderr, "fuzz_test: call %lu: terrain height %g\n", call, z);
        failures++;
      }
      break;
    }
    case 10: {
      static const float speeds[] = {NAN, INFINITY, -INFINITY, 0.0f, 1.0f, -15.0f, 30.0f, 60.0f, 250.0f, 1e9f};
      float wind[3];
      wind[0] = CHANCE(2) ? 12.0f : PICK(speeds);
      wind[1] = CHANCE(2) ? 0.0f : PICK(speeds);
      wind[2] = CHANCE(3) ? 0.0f : PICK(speeds);
      st = wsph_domain_set_global_wind(some_domain(), CHANCE(8) ? NULL : wind);
      break;
    }
    case 11:
      st = wsph_domain_set_center(some_domain(), CHANCE(4) ? PICK(anything) : (double)(next() % 400) - 200.0,
                                  CHANCE(4) ? PICK(anything) : (double)(next() % 400) - 200.0);
      break;
    case 12: {
      static const double dts[] = {NAN, INFINITY, -1.0, 0.0, -0.0, 1e-300, 4000.0, 3600.0};
      st = wsph_domain_step(some_domain(), CHANCE(4) ? PICK(dts) : (CHANCE(2) ? 1e-4 : 1.0 / 30.0));
      break;
    }
    case 13: {
      WsphSample out;
      double p[3];
      p[0] = CHANCE(3) ? PICK(anything) : (double)(next() % 600) - 300.0;
      p[1] = CHANCE(3) ? PICK(anything) : (double)(next() % 600) - 300.0;
      p[2] = CHANCE(3) ? PICK(anything) : (double)(next() % 400);
      st = wsph_domain_sample_wind(some_domain(), CHANCE(16) ? NULL : p, CHANCE(16) ? NULL : &out);
      if (st == WSPH_OK) finite_or_fail(out.wind_mps, 3, call, "a sample's wind");
      if (st == WSPH_OK) finite_or_fail(&out.density_kgm3, 1, call, "a sample's density");
      break;
    }
    case 14: {
      /* Counts within the buffers, or beyond the library's limit. */
      static const size_t batch_counts[] = {0, 1, 7, BATCH, ((size_t)1 << 24) + 1, SIZE_MAX / 2, SIZE_MAX};
      size_t n = CHANCE(3) ? PICK(batch_counts) : BATCH;
      for (i = 0; i < BATCH * 3; i++)
        positions[i] = CHANCE(16) ? PICK(anything) : (double)(next() % 600) - 300.0;
      /* Half the calls ask for some fields only, now and then with bits the library does not know. */
      uint32_t fields = CHANCE(2) ? WSPH_FIELDS_ALL : CHANCE(4) ? (uint32_t)next() : (uint32_t)(next() % 4);
      st = fields == WSPH_FIELDS_ALL && CHANCE(2)
               ? wsph_domain_sample_wind_batch(some_domain(), CHANCE(8) ? NULL : positions, n,
                                               CHANCE(8) ? NULL : samples)
               : wsph_domain_sample_wind_batch_fields(some_domain(), CHANCE(8) ? NULL : positions, n, fields,
                                                      CHANCE(8) ? NULL : samples);
      if (st == WSPH_OK && (fields & ~WSPH_FIELDS_ALL) != 0) {
        fprintf(stderr, "fuzz_test: call %lu: fields %#x accepted\n", call, (unsigned)fields);
        failures++;
      }
      if (st == WSPH_OK)
        for (i = 0; i < (int)n; i++) {
          int k;
          finite_or_fail(samples[i].wind_mps, 3, call, "a batch sample's wind");
          finite_or_fail(&samples[i].density_kgm3, 1, call, "a batch sample's density");
          for (k = 0; k < 9; k++)
            if (!(fields & WSPH_FIELD_GRADIENT) && samples[i].gradient[k] != 0.0f) {
              fprintf(stderr, "fuzz_test: call %lu: a gradient not asked for is %g\n", call, samples[i].gradient[k]);
              failures++;
            }
          if (!(fields & WSPH_FIELD_TURBULENCE) && samples[i].turbulence_mps != 0.0f) {
            fprintf(stderr, "fuzz_test: call %lu: a turbulence not asked for is %g\n", call, samples[i].turbulence_mps);
            failures++;
          }
        }
      break;
    }
    case 15: {
      static const size_t probe_counts[] = {0, 1, 5, BATCH, ((size_t)1 << 24) + 1, SIZE_MAX};
      size_t n = CHANCE(3) ? PICK(probe_counts) : 5;
      float v[3];
      double r[3];
      WsphForce force;
      for (i = 0; i < BATCH; i++) {
        probes[i].position[0] = CHANCE(16) ? PICK(anything) : (double)(next() % 400) - 200.0;
        probes[i].position[1] = CHANCE(16) ? PICK(anything) : (double)(next() % 400) - 200.0;
        probes[i].position[2] = CHANCE(16) ? PICK(anything) : (double)(next() % 300);
        probes[i].area_m2 = CHANCE(16) ? PICK(anything_f) : 2.0f;
        probes[i].drag_coefficient = CHANCE(16) ? PICK(anything_f) : 1.0f;
      }
      for (i = 0; i < 3; i++) {
        v[i] = CHANCE(8) ? PICK(anything_f) : 20.0f;
        r[i] = CHANCE(8) ? PICK(anything) : 0.0;
      }
      st = wsph_domain_sample_force(some_domain(), CHANCE(8) ? NULL : probes, n, CHANCE(8) ? NULL : v,
                                    CHANCE(8) ? NULL : r, CHANCE(8) ? NULL : &force);
      if (st == WSPH_OK) {
        finite_or_fail(force.force_n, 3, call, "a force");
        finite_or_fail(force.moment_nm, 3, call, "a moment");
        finite_or_fail(force.mean_wind_mps, 3, call, "a force's mean wind");
      }
      break;
    }
    case 16: {
      WsphStats stats;
      st = wsph_domain_stats(some_domain(), CHANCE(8) ? NULL : &stats);
      if (st == WSPH_OK && !(isfinite(stats.density_mean) && isfinite(stats.max_speed_mps) &&
                             isfinite(stats.sim_time_s) && isfinite(stats.total_mass_kg))) {
        fprintf(stderr, "fuzz_test: call %lu: non-finite statistics\n", call);
        failures++;
      }
      break;
    }
    case 17: {
      static const size_t lens[] = {0, 1, 2, 16, 256};
      char buf[256];
      wsph_last_error_message(CHANCE(4) ? NULL : buf, PICK(lens));
      break;
    }
    case 18: {
      static const double dts[] = {NAN, INFINITY, -1.0, 0.0, -0.0, 1e-300, 4000.0, 3600.0};
      st = wsph_domain_simulate(some_domain(), CHANCE(4) ? PICK(dts) : (CHANCE(2) ? 1e-4 : 1.0 / 30.0));
      break;
    }
    case 19: {
      int done = 7;
      st = wsph_domain_fetch_results(some_domain(), CHANCE(2) ? 0 : (int)(next() % 3), CHANCE(16) ? NULL : &done);
      if (st != WSPH_ERR_NULL_POINTER && done != 0 && done != 1) {
        fprintf(stderr, "fuzz_test: call %lu: fetch_results wrote done = %d\n", call, done);
        failures++;
      }
      break;
    }
    }
    if (function != 0 && function != 3 && function != 17) check(function, st, call);
    if ((function == 12 || function == 19) && st == WSPH_ERR_UNSTABLE) {
      char msg[256];
      wsph_last_error_message(msg, sizeof msg);
      fprintf(stderr, "fuzz_test: call %lu: a step went unstable (%s)\n", call, msg);
      failures++;
    }
  }
  for (s = 0; s < SLOTS; s++) wsph_domain_destroy(slots[s]);

  printf("fuzz_test: %d calls from a fixed seed; statuses per function (OK, NULL, INVALID, STRUCT_SIZE, "
         "NO_TERRAIN, IO, FORMAT, BUDGET, UNSTABLE, OUT_OF_MEMORY, INTERNAL, BUSY):\n",
         CALLS);
  for (f = 0; f < FUNCTIONS; f++) {
    printf("  %-20s", names[f]);
    for (s = 0; s <= WSPH_ERR_BUSY; s++) printf(" %6lu", counts[f][s]);
    printf("\n");
  }
  if (failures) fprintf(stderr, "fuzz_test: %d broken contracts\n", failures);
  return failures ? 1 : 0;
}
