/* Determinism through the C API: the same calls give the same air, to the
 * bit, across two runs, between 1 and 2 threads, and between
 * wsph_domain_step and wsph_domain_simulate with a blocking
 * wsph_domain_fetch_results (background stepping), for each solver. Each
 * run takes at least 500 substeps over the ridge scene (ridge_scene.h),
 * with a move of the centre halfway; then every sample of a grid through the footprint (wind,
 * density, source) and the statistics are compared. */
#include <string.h>

#include "ridge_scene.h"

#define NX 51
#define NZ 40
#define SUBSTEPS 500

static void fail(const char *what) { ridge_fail("determinism_test", what); }

/* The air after the run, as the C API shows it, and the calls that made it. */
struct Air {
  WsphSample samples[NX * NX * NZ];
  WsphStats stats;
  unsigned calls, move_at;
};

/* Steps of 1/30 s: with `ref` NULL until SUBSTEPS substeps have been taken,
 * moving the centre at the first call that reaches SUBSTEPS / 2 (the calls
 * are recorded); otherwise the calls of `ref`. With `background` each step
 * is a simulate and a blocking fetch_results, and a sample taken while the
 * work is in flight must read as one taken before the simulate. */
static void run(uint32_t solver, uint32_t threads, int background, const struct Air *ref,
                struct Air *air) {
  const double probe[3] = {-120.0, 10.0, 60.0};
  static double points[NX * NX * NZ * 3];
  WsphDomain *d = ridge_domain("determinism_test", solver, threads);
  unsigned i, j, k, n = 0, done = 0;
  memset(&air->stats, 0, sizeof air->stats);
  air->move_at = ref ? ref->move_at : 0;
  while (ref ? done < ref->calls : air->stats.substeps_total < SUBSTEPS) {
    if (background) {
      WsphSample before, during;
      int finished = 0;
      if (wsph_domain_sample_wind(d, probe, &before) != WSPH_OK) fail("sample_wind");
      if (wsph_domain_simulate(d, 1.0 / 30.0) != WSPH_OK) fail("simulate");
      if (wsph_domain_simulate(d, 1.0 / 30.0) != WSPH_ERR_BUSY) fail("simulate in flight is not BUSY");
      if (wsph_domain_sample_wind(d, probe, &during) != WSPH_OK) fail("sample_wind in flight");
      if (memcmp(&before, &during, sizeof before) != 0) fail("a sample in flight differs from the published state");
      if (wsph_domain_fetch_results(d, 1, &finished) != WSPH_OK || !finished) fail("fetch_results");
      if (wsph_domain_fetch_results(d, 1, &finished) != WSPH_OK || finished) fail("fetch_results twice");
    } else if (wsph_domain_step(d, 1.0 / 30.0) != WSPH_OK)
      fail("step");
    done++;
    if (wsph_domain_stats(d, &air->stats) != WSPH_OK) fail("stats");
    if (!ref && air->move_at == 0 && air->stats.substeps_total >= SUBSTEPS / 2) air->move_at = done;
    if (done == air->move_at)
      if (wsph_domain_set_center(d, -50.0, 20.0) != WSPH_OK) fail("set_center");
  }
  air->calls = done;
  for (k = 0; k < NZ; k++)
    for (j = 0; j < NX; j++)
      for (i = 0; i < NX; i++) {
        points[3 * n] = -300.0 + 10.0 * i;
        points[3 * n + 1] = -250.0 + 10.0 * j;
        points[3 * n + 2] = 5.0 + 10.0 * k;
        n++;
      }
  if (wsph_domain_sample_wind_batch(d, points, n, air->samples) != WSPH_OK) fail("sample_wind_batch");
  wsph_domain_destroy(d);
}

static int same(const struct Air *a, const struct Air *b, const char *what) {
  size_t i, differing = 0;
  for (i = 0; i < (size_t)NX * NX * NZ; i++)
    differing += memcmp(&a->samples[i], &b->samples[i], sizeof(WsphSample)) != 0;
  if (differing || a->stats.substeps_total != b->stats.substeps_total ||
      a->stats.sim_time_s != b->stats.sim_time_s || a->stats.density_min != b->stats.density_min ||
      a->stats.density_mean != b->stats.density_mean || a->stats.density_max != b->stats.density_max ||
      a->stats.max_speed_mps != b->stats.max_speed_mps ||
      a->stats.total_mass_kg != b->stats.total_mass_kg) {
    fprintf(stderr, "determinism_test: %s: %zu of %d samples differ; substeps %llu / %llu\n", what,
            differing, NX * NX * NZ, (unsigned long long)a->stats.substeps_total,
            (unsigned long long)b->stats.substeps_total);
    return 0;
  }
  return 1;
}

int main(void) {
  static struct Air one, two, again, background;
  const uint32_t solvers[2] = {WSPH_SOLVER_WCSPH, WSPH_SOLVER_DFSPH};
  const char *names[2] = {"WCSPH", "DFSPH"};
  int s, ok = 1;
  for (s = 0; s < 2; s++) {
    size_t i, moving = 0;
    run(solvers[s], 1, 0, NULL, &one);
    run(solvers[s], 2, 0, &one, &two);
    run(solvers[s], 2, 0, &one, &again);
    run(solvers[s], 2, 1, &one, &background);
    for (i = 0; i < (size_t)NX * NX * NZ; i++)
      moving += one.samples[i].source == WSPH_SOURCE_SPH && one.samples[i].wind_mps[0] != 0.0f;
    printf("%s: %u steps of 1/30 s, %llu substeps (%.1f s); %zu of %d samples in the SPH region with wind\n",
           names[s], one.calls, (unsigned long long)one.stats.substeps_total, one.stats.sim_time_s,
           moving, NX * NX * NZ);
    if (moving == 0) {
      fprintf(stderr, "determinism_test: %s: no sample reads the SPH region\n", names[s]);
      ok = 0;
    }
    ok &= same(&one, &two, "1 against 2 threads");
    ok &= same(&two, &again, "two runs with 2 threads");
    ok &= same(&two, &background, "simulate and fetch_results against step");
  }
  if (ok) printf("determinism_test: identical to the bit\n");
  return ok ? 0 : 1;
}
