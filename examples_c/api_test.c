/* Every implemented function on its normal path and on its error paths,
 * checking the status and that the message names the argument. Built with
 * -Wall -Wextra -Werror -pedantic, run under ASan+UBSan and valgrind. */
#define _POSIX_C_SOURCE 200809L /* opendir, for the count of threads */
#include "windsph.h"

#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int failures = 0;

static void check(int ok, const char *what, int line) {
  if (!ok) {
    char msg[512];
    wsph_last_error_message(msg, sizeof msg);
    fprintf(stderr, "api_test.c:%d: FAILED %s (last error: %s)\n", line, what, msg);
    failures++;
  }
}
#define CHECK(cond) check((cond), #cond, __LINE__)

/* The call returned `want` and the last message contains `words`. */
static void expect(WsphStatus got, WsphStatus want, const char *words, int line) {
  char msg[512];
  wsph_last_error_message(msg, sizeof msg);
  if (got != want || strstr(msg, words) == NULL) {
    fprintf(stderr, "api_test.c:%d: got %s, want %s; message \"%s\" should contain \"%s\"\n", line,
            wsph_status_name(got), wsph_status_name(want), msg, words);
    failures++;
  }
}
#define EXPECT(call, want, words) expect((call), (want), (words), __LINE__)

#ifndef WINDSPH_DEFAULT_DEM
#define WINDSPH_DEFAULT_DEM "data/jacksboro_fault_dem.asc"
#endif

static int write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) return 0;
  fputs(text, f);
  return fclose(f) == 0;
}

/* Presets: every field written, nothing on error. */
static void presets(void) {
  WsphConfig cfg, before;
  wsph_config_default(&cfg);
  CHECK(wsph_config_preset(&cfg, WSPH_PRESET_FAST) == WSPH_OK);
  CHECK(cfg.struct_size == sizeof(WsphConfig) && cfg.particle_spacing_m == 30.0);
  CHECK(wsph_config_preset(&cfg, WSPH_PRESET_ACCURATE) == WSPH_OK && cfg.particle_spacing_m == 10.0 &&
        cfg.smoothing_ratio == 2.5);
  CHECK(wsph_config_preset(&cfg, WSPH_PRESET_BALANCED) == WSPH_OK);
  wsph_config_default(&before);
  CHECK(memcmp(&cfg, &before, sizeof cfg) == 0);
  EXPECT(wsph_config_preset(NULL, WSPH_PRESET_FAST), WSPH_ERR_NULL_POINTER, "cfg is NULL");
  EXPECT(wsph_config_preset(&cfg, 99), WSPH_ERR_INVALID_ARGUMENT, "p is 99");
  CHECK(memcmp(&cfg, &before, sizeof cfg) == 0);
}

/* Files and geodesy: the bundled DEM through the C API, and each error. */
static void files_and_geo(void) {
  WsphConfig cfg;
  WsphDomain *d = NULL;
  double xyz[3] = {-1.0, -1.0, -1.0}, crest[3], z = -1.0, lat = 0.0, lon = 0.0;
  wsph_config_preset(&cfg, WSPH_PRESET_FAST);
  cfg.half_extent_x_m = cfg.half_extent_y_m = 150.0;
  cfg.height_m = 150.0;
  CHECK(wsph_domain_create(&cfg, &d) == WSPH_OK);
  EXPECT(wsph_domain_geo_to_local(d, 36.6, -84.2, 0.0, xyz), WSPH_ERR_INVALID_ARGUMENT, "geodetic origin");
  CHECK(xyz[0] == -1.0);
  EXPECT(wsph_domain_load_heightmap_file(NULL, "x.asc"), WSPH_ERR_NULL_POINTER, "d is NULL");
  EXPECT(wsph_domain_load_heightmap_file(d, NULL), WSPH_ERR_NULL_POINTER, "path is NULL");
  EXPECT(wsph_domain_load_heightmap_file(d, "no/such/N36W085.hgt"), WSPH_ERR_IO, "no/such/N36W085.hgt");
  EXPECT(wsph_domain_load_heightmap_file(d, "terrain.tif"), WSPH_ERR_INVALID_ARGUMENT, "extension");
  CHECK(write_file("api_test_bad.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n1 2 3\n4 x 6\n"));
  EXPECT(wsph_domain_load_heightmap_file(d, "api_test_bad.asc"), WSPH_ERR_FORMAT, "line 7");
  CHECK(write_file("api_test_huge.asc", "ncols 10000\nnrows 10000\nxllcorner 0\nyllcorner 0\ncellsize 10\n1 2 3\n"));
  EXPECT(wsph_domain_load_heightmap_file(d, "api_test_huge.asc"), WSPH_ERR_FORMAT, "claims 100000000 cells");
  CHECK(write_file("api_test_short.hgt", "\x01\x02\x03"));
  EXPECT(wsph_domain_load_heightmap_file(d, "api_test_short.hgt"), WSPH_ERR_FORMAT, "this one is 3 bytes");
  EXPECT(wsph_domain_terrain_height(d, 0.0, 0.0, &z), WSPH_ERR_NO_TERRAIN, "heightmap");
  remove("api_test_bad.asc");
  remove("api_test_huge.asc");
  remove("api_test_short.hgt");

  /* The crest of Pine Mountain, and the valley 500 m north-west of it. */
  CHECK(wsph_domain_load_heightmap_file(d, WINDSPH_DEFAULT_DEM) == WSPH_OK);
  CHECK(wsph_domain_geo_to_local(d, 36.652, -84.166, 700.0, crest) == WSPH_OK && crest[2] == 700.0);
  CHECK(wsph_domain_terrain_height(d, crest[0], crest[1], &z) == WSPH_OK && fabs(z - 600.0) <= 10.0);
  CHECK(wsph_domain_terrain_height(d, crest[0] - 500.0 * sqrt(0.5), crest[1] + 500.0 * sqrt(0.5), &z) ==
            WSPH_OK &&
        fabs(z - 421.0) <= 15.0);
  CHECK(wsph_domain_local_to_geo(d, crest[0], crest[1], &lat, &lon) == WSPH_OK && fabs(lat - 36.652) < 1e-9 &&
        fabs(lon + 84.166) < 1e-9);
  EXPECT(wsph_domain_geo_to_local(d, 95.0, 0.0, 0.0, xyz), WSPH_ERR_INVALID_ARGUMENT, "lat_deg is 95");
  EXPECT(wsph_domain_geo_to_local(d, 36.0, nan(""), 0.0, xyz), WSPH_ERR_INVALID_ARGUMENT, "lon_deg is NaN");
  EXPECT(wsph_domain_geo_to_local(d, 36.0, -84.0, (double)INFINITY, xyz), WSPH_ERR_INVALID_ARGUMENT,
         "alt_m is inf");
  EXPECT(wsph_domain_geo_to_local(d, 36.0, -84.0, 0.0, NULL), WSPH_ERR_NULL_POINTER, "out_xyz is NULL");
  EXPECT(wsph_domain_local_to_geo(d, 0.0, 0.0, NULL, &lon), WSPH_ERR_NULL_POINTER, "out_lat_deg is NULL");
  EXPECT(wsph_domain_set_geo_origin(d, 91.0, 0.0), WSPH_ERR_INVALID_ARGUMENT, "lat_deg is 91");
  EXPECT(wsph_domain_set_geo_origin(NULL, 36.0, -84.0), WSPH_ERR_NULL_POINTER, "d is NULL");
  /* A new origin places the grid again: the crest keeps its height. */
  CHECK(wsph_domain_set_geo_origin(d, 36.652, -84.166) == WSPH_OK);
  CHECK(wsph_domain_geo_to_local(d, 36.652, -84.166, 0.0, xyz) == WSPH_OK && fabs(xyz[0]) < 1e-6 &&
        fabs(xyz[1]) < 1e-6);
  CHECK(wsph_domain_terrain_height(d, 0.0, 0.0, &z) == WSPH_OK && fabs(z - 600.0) <= 10.0);
  CHECK(wsph_domain_set_center(d, 0.0, 0.0) == WSPH_OK && wsph_domain_step(d, 0.1) == WSPH_OK);
  wsph_domain_destroy(d);
}

/* The DFSPH solver through the same calls: its substeps are bound by the
 * wind (12 m/s), not the sound speed, so one second takes a few of them. */
static void dfsph(void) {
  WsphConfig cfg;
  WsphDomain *d = NULL;
  WsphStats st;
  WsphSample s;
  const float wind[3] = {12.0f, 0.0f, 0.0f};
  const float flat[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const double at[3] = {0.0, 0.0, 50.0};
  wsph_config_default(&cfg);
  cfg.solver = WSPH_SOLVER_DFSPH;
  cfg.half_extent_x_m = 100.0;
  cfg.half_extent_y_m = 100.0;
  cfg.height_m = 100.0;
  CHECK(wsph_domain_create(&cfg, &d) == WSPH_OK);
  CHECK(wsph_domain_load_heightmap(d, flat, 2, 2, 10000.0, 10000.0, -5000.0, -5000.0) == WSPH_OK);
  CHECK(wsph_domain_set_global_wind(d, wind) == WSPH_OK);
  CHECK(wsph_domain_step(d, 1.0) == WSPH_OK);
  CHECK(wsph_domain_stats(d, &st) == WSPH_OK && st.substeps_last > 0 && st.substeps_last < 10);
  CHECK(wsph_domain_sample_wind(d, at, &s) == WSPH_OK && fabsf(s.wind_mps[0] - 12.0f) < 0.5f);
  cfg.solver = 5;
  EXPECT(wsph_domain_create(&cfg, &d), WSPH_ERR_INVALID_ARGUMENT, "solver is 5");
  wsph_domain_destroy(d);
}

/* Threads of this process (Linux: /proc/self/task), or -1 where unknown. */
static int threads_now(void) {
  int n = 0;
  struct dirent *e;
  DIR *dir = opendir("/proc/self/task");
  if (!dir) return -1;
  while ((e = readdir(dir)) != NULL) n += e->d_name[0] != '.';
  closedir(dir);
  return n;
}

/* Background stepping: errors, what each call does while work is in
 * flight, and a domain destroyed with work in flight (valgrind sees no
 * leak; the worker and the pool's threads have ended when destroy
 * returns). */
static void background(void) {
  const int threads_before = threads_now();
  WsphConfig cfg;
  WsphDomain *d = NULL;
  WsphStats st;
  WsphSample before, during;
  int done = 7;
  const float wind[3] = {10.0f, 3.0f, 0.0f};
  const float flat[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const double at[3] = {10.0, -5.0, 40.0};
  wsph_config_default(&cfg);
  cfg.half_extent_x_m = 100.0;
  cfg.half_extent_y_m = 100.0;
  cfg.height_m = 100.0;
  CHECK(wsph_domain_create(&cfg, &d) == WSPH_OK);
  EXPECT(wsph_domain_simulate(d, 0.1), WSPH_ERR_NO_TERRAIN, "heightmap");
  CHECK(wsph_domain_fetch_results(d, 1, &done) == WSPH_OK && done == 0);
  CHECK(wsph_domain_load_heightmap(d, flat, 2, 2, 10000.0, 10000.0, -5000.0, -5000.0) == WSPH_OK);
  CHECK(wsph_domain_set_global_wind(d, wind) == WSPH_OK);
  EXPECT(wsph_domain_simulate(NULL, 0.1), WSPH_ERR_NULL_POINTER, "d is NULL");
  EXPECT(wsph_domain_simulate(d, 0.0), WSPH_ERR_INVALID_ARGUMENT, "dt_s is 0");
  EXPECT(wsph_domain_simulate(d, nan("")), WSPH_ERR_INVALID_ARGUMENT, "dt_s is NaN");
  EXPECT(wsph_domain_fetch_results(NULL, 1, &done), WSPH_ERR_NULL_POINTER, "d is NULL");
  EXPECT(wsph_domain_fetch_results(d, 1, NULL), WSPH_ERR_NULL_POINTER, "done is NULL");
  CHECK(wsph_domain_sample_wind(d, at, &before) == WSPH_OK);
  CHECK(wsph_domain_simulate(d, 0.5) == WSPH_OK);
  EXPECT(wsph_domain_simulate(d, 0.1), WSPH_ERR_BUSY, "fetch_results first");
  CHECK(strcmp(wsph_status_name(WSPH_ERR_BUSY), "WSPH_ERR_BUSY") == 0);
  CHECK(wsph_domain_sample_wind(d, at, &during) == WSPH_OK && memcmp(&before, &during, sizeof before) == 0);
  CHECK(wsph_domain_stats(d, &st) == WSPH_OK && st.substeps_total == 0);
  EXPECT(wsph_domain_set_center(d, nan(""), 0.0), WSPH_ERR_INVALID_ARGUMENT, "x is NaN");
  CHECK(wsph_domain_set_center(d, 4.0, 0.0) == WSPH_OK); /* recorded for the next simulate */
  CHECK(wsph_domain_fetch_results(d, 1, &done) == WSPH_OK && done == 1);
  CHECK(wsph_domain_stats(d, &st) == WSPH_OK && st.substeps_total > 0 && st.sim_time_s > 0.4);
  CHECK(wsph_domain_fetch_results(d, 0, &done) == WSPH_OK && done == 0);
  /* step waits for work in flight, then steps. */
  CHECK(wsph_domain_simulate(d, 0.2) == WSPH_OK);
  CHECK(wsph_domain_step(d, 0.2) == WSPH_OK);
  CHECK(wsph_domain_fetch_results(d, 0, &done) == WSPH_OK && done == 0);
  CHECK(wsph_domain_stats(d, &st) == WSPH_OK && st.sim_time_s > 0.85);
  /* A load waits for the work in flight and drops its status. */
  CHECK(wsph_domain_simulate(d, 0.2) == WSPH_OK);
  CHECK(wsph_domain_load_heightmap(d, flat, 2, 2, 10000.0, 10000.0, -5000.0, -5000.0) == WSPH_OK);
  CHECK(wsph_domain_fetch_results(d, 1, &done) == WSPH_OK && done == 0);
  CHECK(wsph_domain_stats(d, &st) == WSPH_OK && st.substeps_total == 0 && st.sim_time_s == 0.0);
  /* The work's own errors come from fetch_results, with their message. */
  {
    WsphDomain *tight = NULL;
    cfg.max_substeps = 2;
    CHECK(wsph_domain_create(&cfg, &tight) == WSPH_OK);
    CHECK(wsph_domain_load_heightmap(tight, flat, 2, 2, 10000.0, 10000.0, -5000.0, -5000.0) == WSPH_OK);
    CHECK(wsph_domain_set_global_wind(tight, wind) == WSPH_OK);
    CHECK(wsph_domain_simulate(tight, 2.0) == WSPH_OK);
    EXPECT(wsph_domain_fetch_results(tight, 1, &done), WSPH_ERR_BUDGET, "max_substeps = 2");
    CHECK(done == 1);
    CHECK(wsph_domain_stats(tight, &st) == WSPH_OK && st.substeps_last == 2);
    wsph_domain_destroy(tight);
  }
  /* Destroyed with work in flight: waits for it and joins the worker. */
  CHECK(wsph_domain_simulate(d, 1.0) == WSPH_OK);
  CHECK(threads_before < 0 || threads_now() > threads_before);
  wsph_domain_destroy(d);
  /* The pool's threads have run their last code when destroy returns; the
   * system reaps each a moment later. */
  {
    int tries = 0;
    struct timespec ms = {0, 1000000};
    while (threads_now() != threads_before && tries++ < 100) nanosleep(&ms, NULL);
  }
  CHECK(threads_now() == threads_before);
}

static WsphDomain *small_domain(void) {
  WsphConfig cfg;
  WsphDomain *d = NULL;
  wsph_config_default(&cfg);
  cfg.half_extent_x_m = 60.0;
  cfg.half_extent_y_m = 60.0;
  cfg.height_m = 100.0;
  CHECK(wsph_domain_create(&cfg, &d) == WSPH_OK);
  return d;
}

int main(void) {
  WsphConfig cfg;
  WsphDomain *d = NULL;
  WsphDomain *sentinel = (WsphDomain *)&cfg;
  float heights[4] = {100.0f, 100.0f, 100.0f, 100.0f};
  float bad_heights[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const float wind[3] = {6.0f, -8.0f, 0.0f};
  float bad_wind[3] = {1.0f, 0.0f, 0.0f};
  const double pos[3] = {30.0, -20.0, 150.0};
  double z = -1.0;
  char small[4];
  size_t n;
  WsphSample s;
  WsphStats st;
  WsphForce f;
  WsphProbe probe;
  const float still[3] = {0.0f, 0.0f, 0.0f};
  const double ref[3] = {30.0, -20.0, 140.0};
  double pts[9] = {30.0, -20.0, 150.0, 30.0, -20.0, 50.0, 30.0, -20.0, 1000.0};
  WsphSample batch[3];
  WsphSample wind_only[3];
  int i, k;

  /* Names and version. */
  CHECK(strcmp(wsph_status_name(WSPH_ERR_IO), "WSPH_ERR_IO") == 0);
  CHECK(strcmp(wsph_status_name(9999), "WSPH_ERR_UNKNOWN") == 0);
  CHECK(strlen(wsph_version()) >= 5);

  /* Create: NULLs, struct_size, enum-like fields, NaN. */
  wsph_config_default(&cfg);
  CHECK(cfg.struct_size == sizeof(WsphConfig));
  CHECK(cfg.dimensions == 3);
  wsph_config_default(NULL);
  d = sentinel;
  EXPECT(wsph_domain_create(NULL, &d), WSPH_ERR_NULL_POINTER, "cfg is NULL");
  EXPECT(wsph_domain_create(&cfg, NULL), WSPH_ERR_NULL_POINTER, "out is NULL");
  cfg.struct_size = 12;
  EXPECT(wsph_domain_create(&cfg, &d), WSPH_ERR_STRUCT_SIZE, "struct_size is 12");
  wsph_config_default(&cfg);
  cfg.wall = 77;
  EXPECT(wsph_domain_create(&cfg, &d), WSPH_ERR_INVALID_ARGUMENT, "wall is 77");
  wsph_config_default(&cfg);
  cfg.particle_spacing_m = nan("");
  EXPECT(wsph_domain_create(&cfg, &d), WSPH_ERR_INVALID_ARGUMENT, "particle_spacing_m is NaN");
  CHECK(d == sentinel); /* out written only on success */

  /* last_error_message: snprintf semantics. */
  n = wsph_last_error_message(NULL, 0);
  CHECK(n == strlen("cfg: particle_spacing_m is NaN; it must be finite"));
  memset(small, 'x', sizeof small);
  CHECK(wsph_last_error_message(small, 0) == n && small[0] == 'x');
  CHECK(wsph_last_error_message(small, sizeof small) == n && strcmp(small, "cfg") == 0);

  d = small_domain();
  /* Before any terrain. */
  EXPECT(wsph_domain_step(d, 0.1), WSPH_ERR_NO_TERRAIN, "heightmap");
  EXPECT(wsph_domain_sample_wind(d, pos, &s), WSPH_ERR_NO_TERRAIN, "heightmap");
  EXPECT(wsph_domain_terrain_height(d, 0.0, 0.0, &z), WSPH_ERR_NO_TERRAIN, "heightmap");
  CHECK(z == -1.0);

  /* Heightmap arguments: NULL, zero, overflow, NaN and inf. */
  EXPECT(wsph_domain_load_heightmap(NULL, heights, 2, 2, 1, 1, 0, 0), WSPH_ERR_NULL_POINTER, "d is NULL");
  EXPECT(wsph_domain_load_heightmap(d, NULL, 2, 2, 1, 1, 0, 0), WSPH_ERR_NULL_POINTER, "heights is NULL");
  EXPECT(wsph_domain_load_heightmap(d, heights, 0, 2, 1, 1, 0, 0), WSPH_ERR_INVALID_ARGUMENT, "cols is 0");
  EXPECT(wsph_domain_load_heightmap(d, heights, UINT32_MAX, UINT32_MAX, 1, 1, 0, 0), WSPH_ERR_INVALID_ARGUMENT,
         "cols * rows");
  EXPECT(wsph_domain_load_heightmap(d, heights, 65536, 65537, 1, 1, 0, 0), WSPH_ERR_INVALID_ARGUMENT, "cols * rows");
  bad_heights[2] = nanf("");
  EXPECT(wsph_domain_load_heightmap(d, bad_heights, 2, 2, 1, 1, 0, 0), WSPH_ERR_INVALID_ARGUMENT, "heights[2] is NaN");
  bad_heights[2] = (float)INFINITY;
  EXPECT(wsph_domain_load_heightmap(d, bad_heights, 2, 2, 1, 1, 0, 0), WSPH_ERR_INVALID_ARGUMENT, "heights[2] is inf");
  EXPECT(wsph_domain_load_heightmap(d, heights, 2, 2, -1.0, 1, 0, 0), WSPH_ERR_INVALID_ARGUMENT, "cell_size_x_m is -1");

  /* Normal path. */
  CHECK(wsph_domain_load_heightmap(d, heights, 2, 2, 2000.0, 2000.0, -1000.0, -1000.0) == WSPH_OK);
  CHECK(wsph_domain_terrain_height(d, 5.0, 5.0, &z) == WSPH_OK && z == 100.0);
  CHECK(wsph_domain_set_global_wind(d, wind) == WSPH_OK);
  CHECK(wsph_domain_set_center(d, 30.0, -20.0) == WSPH_OK);
  CHECK(wsph_domain_step(d, 1.0 / 30.0) == WSPH_OK);
  CHECK(wsph_domain_sample_wind(d, pos, &s) == WSPH_OK);
  CHECK(s.source == WSPH_SOURCE_SPH);
  CHECK(fabsf(s.wind_mps[0] - 6.0f) < 0.2f && fabsf(s.wind_mps[1] + 8.0f) < 0.2f);
  CHECK(wsph_domain_sample_wind_batch(d, pts, 3, batch) == WSPH_OK);
  CHECK(batch[0].source == WSPH_SOURCE_SPH && batch[1].source == WSPH_SOURCE_BELOW_GROUND &&
        batch[2].source == WSPH_SOURCE_GLOBAL);
  /* The wind alone: the same wind, density and source to the bit, no gradient, no turbulence. */
  CHECK(wsph_domain_sample_wind_batch_fields(d, pts, 3, 0, wind_only) == WSPH_OK);
  for (i = 0; i < 3; i++) {
    CHECK(memcmp(wind_only[i].wind_mps, batch[i].wind_mps, sizeof batch[i].wind_mps) == 0);
    CHECK(wind_only[i].density_kgm3 == batch[i].density_kgm3 && wind_only[i].source == batch[i].source);
    CHECK(wind_only[i].turbulence_mps == 0.0f);
    for (k = 0; k < 9; k++) CHECK(wind_only[i].gradient[k] == 0.0f);
  }
  CHECK(batch[0].gradient[0] != 0.0f || batch[0].gradient[4] != 0.0f || batch[0].gradient[8] != 0.0f);
  CHECK(wsph_domain_sample_wind_batch_fields(d, pts, 3, WSPH_FIELDS_ALL, wind_only) == WSPH_OK);
  CHECK(memcmp(wind_only, batch, sizeof batch) == 0);
  wind_only[0].source = 77;
  EXPECT(wsph_domain_sample_wind_batch_fields(d, pts, 3, 0x10, wind_only), WSPH_ERR_INVALID_ARGUMENT,
         "fields is 0x10");
  CHECK(wind_only[0].source == 77);
  probe.position[0] = 30.0;
  probe.position[1] = -20.0;
  probe.position[2] = 150.0;
  probe.area_m2 = 2.0f;
  probe.drag_coefficient = 1.0f;
  CHECK(wsph_domain_sample_force(d, &probe, 1, still, ref, &f) == WSPH_OK);
  CHECK(f.force_n[0] > 0.0f && f.force_n[1] < 0.0f);
  CHECK(wsph_domain_stats(d, &st) == WSPH_OK);
  /* The fluid keeps pace within one substep (at most 1/30 s here). */
  CHECK(st.sph_particles > 0 && st.ghost_particles > 0 && st.sim_time_s > 0.0 &&
        st.sim_time_s <= 1.0 / 30.0 + 1e-12);

  /* Bad values after terrain. */
  EXPECT(wsph_domain_step(d, nan("")), WSPH_ERR_INVALID_ARGUMENT, "dt_s is NaN");
  EXPECT(wsph_domain_step(d, -1.0), WSPH_ERR_INVALID_ARGUMENT, "dt_s is -1");
  EXPECT(wsph_domain_step(NULL, 0.1), WSPH_ERR_NULL_POINTER, "d is NULL");
  bad_wind[1] = (float)INFINITY;
  EXPECT(wsph_domain_set_global_wind(d, bad_wind), WSPH_ERR_INVALID_ARGUMENT, "wind_mps[1] is inf");
  EXPECT(wsph_domain_set_global_wind(d, NULL), WSPH_ERR_NULL_POINTER, "wind_mps is NULL");
  EXPECT(wsph_domain_set_center(d, nan(""), 0.0), WSPH_ERR_INVALID_ARGUMENT, "x is NaN");
  EXPECT(wsph_domain_sample_wind(d, pos, NULL), WSPH_ERR_NULL_POINTER, "out is NULL");
  pts[4] = (double)INFINITY;
  batch[0].source = 77;
  EXPECT(wsph_domain_sample_wind_batch(d, pts, 3, batch), WSPH_ERR_INVALID_ARGUMENT, "positions[1][1] is inf");
  CHECK(batch[0].source == 77);
  EXPECT(wsph_domain_sample_wind_batch(d, pts, SIZE_MAX, batch), WSPH_ERR_INVALID_ARGUMENT, "count is");
  probe.area_m2 = -1.0f;
  EXPECT(wsph_domain_sample_force(d, &probe, 1, still, ref, &f), WSPH_ERR_INVALID_ARGUMENT, "probes[0].area_m2 is -1");
  EXPECT(wsph_domain_stats(d, NULL), WSPH_ERR_NULL_POINTER, "out is NULL");

  wsph_domain_destroy(d);
  wsph_domain_destroy(NULL);

  presets();
  dfsph();
  background();
  files_and_geo();

  if (failures) {
    fprintf(stderr, "%d failed\n", failures);
    return 1;
  }
  printf("api_test: all checks passed\n");
  return 0;
}
