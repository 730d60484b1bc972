/* Several threads sampling one domain at once, between steps, get the same
 * air as one thread does, to the bit: wsph_domain_sample_wind,
 * wsph_domain_sample_wind_batch and wsph_domain_sample_force take a const
 * domain and may run concurrently (never concurrently with a step on the
 * same domain). Then background stepping: while wsph_domain_simulate's work
 * runs and the main thread calls wsph_domain_fetch_results (blocking) at the
 * same time, every sample the threads take reads either the state before
 * the simulate or the one published after it, whole: a batch all one or
 * all the other. Built twice: under ASan+UBSan, and under ThreadSanitizer
 * where the compiler has it (ctest entries threads_asan_ubsan and
 * threads_tsan). */
#include <pthread.h>
#include <string.h>

#include "ridge_scene.h"

#define THREADS 4
#define ROUNDS 3
#define NX 41
#define NZ 25
#define POINTS (NX * NX * NZ)

static double points[POINTS * 3];
static WsphSample reference[POINTS], published[POINTS];
static WsphForce reference_force, published_force;
static const WsphProbe probes[2] = {{{-40.0, 0.0, 180.0}, 6.0f, 1.0f}, {{-40.0, 12.0, 180.0}, 6.0f, 1.0f}};
static const float aircraft_velocity[3] = {30.0f, 0.0f, 0.0f};
static const double reference_point[3] = {-40.0, 6.0, 180.0};

struct Job {
  const WsphDomain *d;
  int index;
  WsphSample samples[POINTS];
  WsphForce force;
  int failed;
};

static void fail(const char *what) { ridge_fail("threads_test", what); }

/* Even threads sample point by point, odd ones in one batch; every thread
 * also takes the force on the probes. */
static void *sample_all(void *arg) {
  struct Job *job = arg;
  size_t i;
  if (job->index % 2 == 0) {
    for (i = 0; i < POINTS; i++)
      if (wsph_domain_sample_wind(job->d, &points[3 * i], &job->samples[i]) != WSPH_OK) job->failed = 1;
  } else if (wsph_domain_sample_wind_batch(job->d, points, POINTS, job->samples) != WSPH_OK) {
    job->failed = 1;
  }
  if (wsph_domain_sample_force(job->d, probes, 2, aircraft_velocity, reference_point, &job->force) != WSPH_OK)
    job->failed = 1;
  return NULL;
}

int main(void) {
  static struct Job jobs[THREADS];
  pthread_t threads[THREADS];
  WsphDomain *d;
  size_t i, j, k, n = 0, in_region = 0;
  size_t read_before = 0, read_after = 0;
  int round, t, ok = 1;
  for (k = 0; k < NZ; k++)
    for (j = 0; j < NX; j++)
      for (i = 0; i < NX; i++) {
        points[3 * n] = -300.0 + 15.0 * i;
        points[3 * n + 1] = -300.0 + 15.0 * j;
        points[3 * n + 2] = 5.0 + 12.0 * k;
        n++;
      }
  d = ridge_domain("threads_test", WSPH_SOLVER_WCSPH, 2);
  for (round = 0; round < ROUNDS; round++) {
    if (wsph_domain_step(d, 1.0) != WSPH_OK) fail("step");
    for (i = 0; i < POINTS; i++)
      if (wsph_domain_sample_wind(d, &points[3 * i], &reference[i]) != WSPH_OK) fail("sample_wind");
    if (wsph_domain_sample_force(d, probes, 2, aircraft_velocity, reference_point, &reference_force) != WSPH_OK)
      fail("sample_force");
    for (t = 0; t < THREADS; t++) {
      jobs[t].d = d;
      jobs[t].index = t;
      jobs[t].failed = 0;
      if (pthread_create(&threads[t], NULL, sample_all, &jobs[t]) != 0) fail("pthread_create");
    }
    for (t = 0; t < THREADS; t++) pthread_join(threads[t], NULL);
    for (t = 0; t < THREADS; t++) {
      size_t differing = 0;
      for (i = 0; i < POINTS; i++) differing += memcmp(&jobs[t].samples[i], &reference[i], sizeof(WsphSample)) != 0;
      if (jobs[t].failed || differing || memcmp(&jobs[t].force, &reference_force, sizeof(WsphForce)) != 0) {
        fprintf(stderr, "threads_test: round %d, thread %d: %s, %zu of %d samples differ from one thread's\n",
                round, t, jobs[t].failed ? "a call failed" : "calls ok", differing, POINTS);
        ok = 0;
      }
    }
  }
  for (round = 0; round < ROUNDS; round++) {
    int finished = 0;
    for (i = 0; i < POINTS; i++)
      if (wsph_domain_sample_wind(d, &points[3 * i], &reference[i]) != WSPH_OK) fail("sample_wind");
    if (wsph_domain_sample_force(d, probes, 2, aircraft_velocity, reference_point, &reference_force) != WSPH_OK)
      fail("sample_force");
    if (wsph_domain_simulate(d, 1.0 / 30.0) != WSPH_OK) fail("simulate");
    for (t = 0; t < THREADS; t++) {
      jobs[t].d = d;
      jobs[t].index = t;
      jobs[t].failed = 0;
      if (pthread_create(&threads[t], NULL, sample_all, &jobs[t]) != 0) fail("pthread_create");
    }
    if (wsph_domain_fetch_results(d, 1, &finished) != WSPH_OK || !finished) fail("fetch_results");
    for (t = 0; t < THREADS; t++) pthread_join(threads[t], NULL);
    for (i = 0; i < POINTS; i++)
      if (wsph_domain_sample_wind(d, &points[3 * i], &published[i]) != WSPH_OK) fail("sample_wind");
    if (wsph_domain_sample_force(d, probes, 2, aircraft_velocity, reference_point, &published_force) != WSPH_OK)
      fail("sample_force");
    for (t = 0; t < THREADS; t++) {
      size_t before = 0, after = 0, neither = 0;
      for (i = 0; i < POINTS; i++) {
        int b = memcmp(&jobs[t].samples[i], &reference[i], sizeof(WsphSample)) == 0;
        int a = memcmp(&jobs[t].samples[i], &published[i], sizeof(WsphSample)) == 0;
        before += b && !a;
        after += a && !b;
        neither += !a && !b;
      }
      read_before += before;
      read_after += after;
      /* A batch is one read: all of it from one state. */
      if (jobs[t].index % 2 == 1 && before && after) neither = 1;
      if (jobs[t].failed || neither ||
          (memcmp(&jobs[t].force, &reference_force, sizeof(WsphForce)) != 0 &&
           memcmp(&jobs[t].force, &published_force, sizeof(WsphForce)) != 0)) {
        fprintf(stderr,
                "threads_test: background round %d, thread %d: %s; %zu samples of the state before, %zu of the "
                "one after, %zu of neither (or a batch of both)\n",
                round, t, jobs[t].failed ? "a call failed" : "calls ok", before, after, neither);
        ok = 0;
      }
    }
  }
  for (i = 0; i < POINTS; i++) in_region += reference[i].source == WSPH_SOURCE_SPH;
  wsph_domain_destroy(d);
  if (in_region == 0) {
    fprintf(stderr, "threads_test: no sample in the SPH region\n");
    return 1;
  }
  if (ok)
    printf("threads_test: %d threads, %d rounds of %d samples (%zu in the SPH region) and a force: identical to one thread's; "
           "in flight and fetching: %zu samples read the state before, %zu the one after, none another\n",
           THREADS, ROUNDS, POINTS, in_region, read_before, read_after);
  return ok ? 0 : 1;
}
