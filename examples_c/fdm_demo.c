/*
 * fdm_demo: a FlightGear-style flight-model hook flying a glider along Pine
 * Mountain (Tennessee) on the bundled real DEM, in wind simulated by windsph.
 *
 * The parts a simulator has are here in small:
 * - an environment with FlightGear's wind properties ("from" convention,
 *   feet per second: /environment/wind-from-north-fps, -east-fps, -down-fps),
 *   filled each frame from the library's ENU "toward" wind in m/s;
 * - a flight model with init and update(dt) callbacks, driven by a main loop
 *   at 120 Hz, that reads its wind from that environment: a 3-DOF point mass
 *   with the polar of an ASK 21-class two-seater (500 kg, 17.95 m², best
 *   glide about 34 at 27 m/s), flown by a simple ridge-soaring autopilot that
 *   holds a line on the windward side of the crest, starting 100 m above it
 *   and using the airbrakes to stay below 150 m above it.
 *
 * The fluid steps in the background, as a simulator's frame loop would have
 * it (after PhysX's simulate/fetchResults): each frame begins with a
 * non-blocking wsph_domain_fetch_results, which publishes the work of an
 * earlier frame once it has finished; the domain is moved to the aircraft
 * (wsph_domain_set_center) and sampled (the wind at the centre of gravity
 * and the force on probes along the wings and fuselage); and when no work
 * is in flight, wsph_domain_simulate starts the time owed since the last
 * one. Frames are paced at 120 Hz of wall clock, so the fluid's clock lags
 * the simulator's by what the worker has not yet covered. With --sync, each
 * frame calls wsph_domain_step instead and frames run as fast as the steps
 * allow. A log line is printed once a simulated second, and a summary at
 * the end (mean climb rate; the library's time on the simulator's thread
 * per frame: mean, 99th percentile and maximum; how far the fluid's clock
 * lagged; the worker's real-time factor).
 *
 *   fdm_demo [--dem PATH] [--wind MPS] [--from DEG] [--seconds S]
 *            [--spinup S] [--preset fast|balanced|accurate]
 *            [--threads N] [--expect climb|sink] [--sync] [--quiet]
 *
 * With --expect, the exit status says whether the mean climb rate had the
 * expected sign (ctest runs it so).
 */
#define _POSIX_C_SOURCE 199309L
#include "windsph.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef WINDSPH_DEFAULT_DEM
#define WINDSPH_DEFAULT_DEM "data/jacksboro_fault_dem.asc"
#endif

#define PI 3.14159265358979323846
#define G 9.80665
#define FT 0.3048 /* metres per foot */
#define FRAME_HZ 120

/* ------------------------------------------------------------------ */
/* The environment, with FlightGear's property semantics.              */

typedef struct Environment {
  double wind_from_north_fps; /* /environment/wind-from-north-fps */
  double wind_from_east_fps;  /* /environment/wind-from-east-fps */
  double wind_from_down_fps;  /* /environment/wind-from-down-fps (+ = updraft) */
  double density_kgm3;
} Environment;

/* The library gives where the air goes (ENU, m/s); FlightGear's properties
 * give where it comes from, north-east-down, in feet per second. */
static void environment_from_enu(Environment *env, const float wind_enu[3], float rho) {
  env->wind_from_north_fps = -wind_enu[1] / FT;
  env->wind_from_east_fps = -wind_enu[0] / FT;
  env->wind_from_down_fps = wind_enu[2] / FT;
  env->density_kgm3 = rho > 0.0f ? rho : 1.225;
}

/* And back, as a flight model reads them: toward, ENU, m/s. */
static void environment_to_enu(const Environment *env, double wind_enu[3]) {
  wind_enu[0] = -env->wind_from_east_fps * FT;
  wind_enu[1] = -env->wind_from_north_fps * FT;
  wind_enu[2] = env->wind_from_down_fps * FT;
}

/* ------------------------------------------------------------------ */
/* The flight model: a glider as a 3-DOF point mass.                   */

typedef struct Glider {
  double mass_kg, wing_area_m2, span_m;
  double cd0, k; /* polar: CD = cd0 + k CL^2 */
  double cd_airbrake; /* added with the airbrakes fully out */
  double cl_max;
} Glider;

/* The ridge the autopilot soars: a reference point on the crest, the axis
 * to fly along, and the side the wind comes from. */
typedef struct Ridge {
  double origin[2]; /* local ENU */
  double along[2];  /* unit, the direction of flight */
  double windward[2];
  double standoff_m; /* held this far windward of the crest */
  double crest_offset_m;
  double crest_z; /* height of the crest last found */
  double band_top_m; /* the autopilot's ceiling above the crest */
} Ridge;

typedef struct FlightModel FlightModel;
struct FlightModel {
  int (*init)(FlightModel *fm, const double pos[3], double heading_deg, double airspeed_mps);
  int (*update)(FlightModel *fm, double dt);
  /* state, local ENU */
  double pos[3], vel[3];
  double bank_rad, cl;
  double airspeed_mps, vario_mps, prev_airspeed;
  const Environment *env;
  const WsphDomain *domain;
  Glider glider;
  Ridge ridge;
  double cruise_mps; /* airspeed in the band */
  double target_airspeed_mps;
  double airbrake; /* 0 closed .. 1 fully out */
};

static double dot2(const double a[2], const double b[2]) { return a[0] * b[0] + a[1] * b[1]; }
static double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

static int glider_init(FlightModel *fm, const double pos[3], double heading_deg, double airspeed) {
  double wind[3];
  double h = heading_deg * PI / 180.0;
  const Glider *g = &fm->glider;
  environment_to_enu(fm->env, wind);
  memcpy(fm->pos, pos, sizeof fm->pos);
  fm->vel[0] = airspeed * sin(h) + wind[0];
  fm->vel[1] = airspeed * cos(h) + wind[1];
  fm->vel[2] = wind[2];
  fm->bank_rad = 0.0;
  fm->airspeed_mps = fm->prev_airspeed = airspeed;
  fm->cl = 2.0 * g->mass_kg * G / (fm->env->density_kgm3 * airspeed * airspeed * g->wing_area_m2);
  fm->vario_mps = 0.0;
  return 0;
}

/* Height of the crest across the ridge at `along` metres: the highest point
 * within 250 m of the last one found, so that a neighbouring ridge does not
 * capture the autopilot. */
static double crest_cross(FlightModel *fm, double along) {
  Ridge *r = &fm->ridge;
  double best = -1e9, best_c = r->crest_offset_m;
  double c;
  for (c = r->crest_offset_m - 250.0; c <= r->crest_offset_m + 250.0; c += 10.0) {
    double x = r->origin[0] + along * r->along[0] + c * r->windward[0];
    double y = r->origin[1] + along * r->along[1] + c * r->windward[1];
    double z;
    if (wsph_domain_terrain_height(fm->domain, x, y, &z) != WSPH_OK) continue;
    if (z > best) {
      best = z;
      best_c = c;
    }
  }
  r->crest_offset_m = best_c;
  r->crest_z = best;
  return best_c;
}

/* The autopilot: bank to track a line `standoff_m` windward of the crest,
 * 250 m ahead, correcting for the wind; lift coefficient to hold airspeed;
 * airbrakes out above the band, as a pilot holding a height would. */
static void autopilot(FlightModel *fm, const double wind[3]) {
  const double look = 250.0;
  Ridge *r = &fm->ridge;
  double rel[2], along, cross, target, d[2], n, w_cross, ratio, h_air[2];
  double heading_now, heading_want, err, v2;
  const Glider *g = &fm->glider;
  rel[0] = fm->pos[0] - r->origin[0];
  rel[1] = fm->pos[1] - r->origin[1];
  along = dot2(rel, r->along);
  cross = dot2(rel, r->windward);
  target = crest_cross(fm, along + look) + r->standoff_m;
  {
    /* Brakes out over the first 20 m above the band; beyond, faster too. */
    double over = fm->pos[2] - r->crest_z - r->band_top_m;
    fm->airbrake = clampd(over / 20.0, 0.0, 1.0);
    fm->target_airspeed_mps = fm->cruise_mps + clampd(0.5 * (over - 20.0), 0.0, 12.0);
  }
  /* The wanted ground track, and the air heading that makes it good. */
  d[0] = look * r->along[0] + (target - cross) * r->windward[0];
  d[1] = look * r->along[1] + (target - cross) * r->windward[1];
  n = sqrt(d[0] * d[0] + d[1] * d[1]);
  d[0] /= n;
  d[1] /= n;
  w_cross = wind[0] * (-d[1]) + wind[1] * d[0]; /* wind across the track (left +) */
  ratio = clampd(-w_cross / fm->target_airspeed_mps, -0.9, 0.9);
  h_air[0] = ratio * (-d[1]) + sqrt(1.0 - ratio * ratio) * d[0];
  h_air[1] = ratio * d[0] + sqrt(1.0 - ratio * ratio) * d[1];
  heading_want = atan2(h_air[0], h_air[1]);
  heading_now = atan2(fm->vel[0] - wind[0], fm->vel[1] - wind[1]);
  err = heading_want - heading_now;
  while (err > PI) err -= 2.0 * PI;
  while (err < -PI) err += 2.0 * PI;
  fm->bank_rad = clampd(1.5 * err, -35.0 * PI / 180.0, 35.0 * PI / 180.0);
  /* Lift for level flight in the bank, corrected for the speed error and
   * its rate (which damps the phugoid). */
  v2 = fm->target_airspeed_mps * fm->target_airspeed_mps;
  fm->cl = 2.0 * g->mass_kg * G / (fm->env->density_kgm3 * v2 * g->wing_area_m2 * cos(fm->bank_rad));
  fm->cl *= 1.0 + 2.0 * (fm->airspeed_mps - fm->target_airspeed_mps) / fm->target_airspeed_mps +
            4.0 * (fm->airspeed_mps - fm->prev_airspeed) * FRAME_HZ / fm->target_airspeed_mps;
  fm->cl = clampd(fm->cl, 0.1, g->cl_max);
}

static int glider_update(FlightModel *fm, double dt) {
  const Glider *g = &fm->glider;
  double wind[3], va[3], v, q, cd, lift0[3], side[3], lift[3], f[3], u[3], ln;
  int i;
  environment_to_enu(fm->env, wind);
  for (i = 0; i < 3; i++) va[i] = fm->vel[i] - wind[i];
  v = sqrt(va[0] * va[0] + va[1] * va[1] + va[2] * va[2]);
  if (!(v > 1.0)) return 1;
  fm->prev_airspeed = fm->airspeed_mps;
  fm->airspeed_mps = v;
  autopilot(fm, wind);
  for (i = 0; i < 3; i++) u[i] = va[i] / v;
  /* Lift is perpendicular to the air velocity, tilted by the bank. */
  lift0[0] = -u[2] * u[0];
  lift0[1] = -u[2] * u[1];
  lift0[2] = 1.0 - u[2] * u[2];
  ln = sqrt(lift0[0] * lift0[0] + lift0[1] * lift0[1] + lift0[2] * lift0[2]);
  for (i = 0; i < 3; i++) lift0[i] /= ln;
  side[0] = u[1] * lift0[2] - u[2] * lift0[1]; /* u x lift0: the right wing */
  side[1] = u[2] * lift0[0] - u[0] * lift0[2];
  side[2] = u[0] * lift0[1] - u[1] * lift0[0];
  for (i = 0; i < 3; i++) lift[i] = cos(fm->bank_rad) * lift0[i] + sin(fm->bank_rad) * side[i];
  q = 0.5 * fm->env->density_kgm3 * v * v * g->wing_area_m2;
  cd = g->cd0 + g->k * fm->cl * fm->cl + fm->airbrake * g->cd_airbrake;
  for (i = 0; i < 3; i++) f[i] = q * (fm->cl * lift[i] - cd * u[i]);
  f[2] -= g->mass_kg * G;
  /* Semi-implicit Euler. */
  for (i = 0; i < 3; i++) {
    fm->vel[i] += dt * f[i] / g->mass_kg;
    fm->pos[i] += dt * fm->vel[i];
  }
  fm->vario_mps = fm->vel[2];
  return 0;
}

/* ------------------------------------------------------------------ */
/* The simulator's side.                                               */

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int check(WsphStatus s, const char *what) {
  if (s != WSPH_OK && s != WSPH_ERR_BUDGET) {
    char msg[512];
    wsph_last_error_message(msg, sizeof msg);
    fprintf(stderr, "fdm_demo: %s: %s: %s\n", what, wsph_status_name(s), msg);
    return 1;
  }
  return 0;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

#define NPROBES 20

/* Probes along the wings (8 a side) and the fuselage (4), in body axes
 * (x forward, y right), turned into world positions with the heading. */
static void place_probes(WsphProbe *probes, const FlightModel *fm, const double wind[3]) {
  double hx = fm->vel[0] - wind[0], hy = fm->vel[1] - wind[1];
  double hn = sqrt(hx * hx + hy * hy);
  double fwd[2], right[2];
  int i;
  if (hn < 1e-6) hn = 1.0;
  fwd[0] = hx / hn;
  fwd[1] = hy / hn;
  right[0] = fwd[1];
  right[1] = -fwd[0];
  for (i = 0; i < NPROBES; i++) {
    double bx, by, bz = 0.0;
    float area, cd;
    if (i < 16) {
      int k = i < 8 ? i : i - 8;
      double s = (k + 0.5) / 8.0 * 0.5 * fm->glider.span_m;
      bx = 0.0;
      by = i < 8 ? s : -s;
      /* Each wing segment stands for its share of the plan area, with a
       * profile drag coefficient: the rolling moment of the differences
       * across the span shows the wind's gradient there. */
      area = (float)(fm->glider.wing_area_m2 / 16.0);
      cd = 0.05f;
    } else {
      bx = 3.0 - 2.0 * (i - 16);
      by = 0.0;
      area = 0.3f;
      cd = 0.1f;
    }
    probes[i].position[0] = fm->pos[0] + bx * fwd[0] + by * right[0];
    probes[i].position[1] = fm->pos[1] + bx * fwd[1] + by * right[1];
    probes[i].position[2] = fm->pos[2] + bz + (by * sin(fm->bank_rad) * -1.0);
    probes[i].area_m2 = area;
    probes[i].drag_coefficient = cd;
  }
}

typedef struct Options {
  const char *dem;
  double wind_mps, from_deg, seconds, spinup_s;
  WsphPreset preset;
  unsigned threads; /* 0: the preset's */
  int expect; /* +1 climb, -1 sink, 0 none */
  int quiet;
  int sync; /* wsph_domain_step in every frame, unpaced */
} Options;

static int parse(int argc, char **argv, Options *o) {
  int i;
  o->dem = WINDSPH_DEFAULT_DEM;
  o->wind_mps = 12.0;
  o->from_deg = 315.0;
  o->seconds = 120.0;
  o->spinup_s = 20.0;
  o->preset = WSPH_PRESET_FAST;
  o->expect = 0;
  o->quiet = 0;
  o->sync = 0;
  o->threads = 0;
  for (i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--quiet")) {
      o->quiet = 1;
      continue;
    }
    if (!strcmp(a, "--sync")) {
      o->sync = 1;
      continue;
    }
    if (!v) {
      fprintf(stderr, "fdm_demo: %s needs a value\n", a);
      return 1;
    }
    i++;
    if (!strcmp(a, "--dem")) o->dem = v;
    else if (!strcmp(a, "--wind")) o->wind_mps = atof(v);
    else if (!strcmp(a, "--from")) o->from_deg = atof(v);
    else if (!strcmp(a, "--seconds")) o->seconds = atof(v);
    else if (!strcmp(a, "--spinup")) o->spinup_s = atof(v);
    else if (!strcmp(a, "--threads")) o->threads = (unsigned)atoi(v);
    else if (!strcmp(a, "--preset")) {
      if (!strcmp(v, "fast")) o->preset = WSPH_PRESET_FAST;
      else if (!strcmp(v, "balanced")) o->preset = WSPH_PRESET_BALANCED;
      else if (!strcmp(v, "accurate")) o->preset = WSPH_PRESET_ACCURATE;
      else {
        fprintf(stderr, "fdm_demo: --preset is '%s'; fast, balanced or accurate\n", v);
        return 1;
      }
    } else if (!strcmp(a, "--expect")) {
      if (!strcmp(v, "climb")) o->expect = 1;
      else if (!strcmp(v, "sink")) o->expect = -1;
      else {
        fprintf(stderr, "fdm_demo: --expect is '%s'; climb or sink\n", v);
        return 1;
      }
    } else {
      fprintf(stderr, "fdm_demo: unknown option %s\n", a);
      return 1;
    }
  }
  if (!(o->wind_mps >= 0.0 && o->wind_mps <= 40.0) || !(o->seconds > 0.0 && o->seconds <= 3600.0) ||
      !(o->spinup_s >= 0.0 && o->spinup_s <= 600.0)) {
    fprintf(stderr, "fdm_demo: --wind must be within [0, 40], --seconds (0, 3600], --spinup [0, 600]\n");
    return 1;
  }
  return 0;
}

int main(int argc, char **argv) {
  /* Pine Mountain: a point on the crest, and the start 150 m windward of
   * it (north-west), 100 m above the crest, flying south-west along it;
   * the autopilot holds it at most 150 m above the crest. */
  const double crest_lat = 36.652, crest_lon = -84.166;
  const double start_lat = 36.65296, start_lon = -84.16719;
  Options o;
  WsphConfig cfg;
  WsphDomain *d = NULL;
  Environment env;
  FlightModel fm;
  WsphSample s;
  WsphForce force;
  WsphProbe probes[NPROBES];
  WsphStats st;
  double crest[3], start[3], crest_z, wind_dir[2];
  float wind[3];
  double *frame_cost;
  long frames, f;
  double t0_z, sum_cost = 0.0, wall0, min_agl = 1e9, max_later = 0.0;
  /* Background stepping: the time owed to the fluid, whether work is in
   * flight, and the fluid's lag behind the simulator's clock. */
  double owed = 0.0, fluid0 = 0.0, lag_sum = 0.0, lag_max = 0.0;
  long lag_n = 0;
  int in_flight = 0;
  int status = 0, landed = 0;

  if (parse(argc, argv, &o)) return 2;
  frames = (long)(o.seconds * FRAME_HZ + 0.5);
  frame_cost = calloc((size_t)frames, sizeof *frame_cost);
  if (!frame_cost) return 2;

  if (check(wsph_config_preset(&cfg, o.preset), "config_preset")) return 2;
  cfg.half_extent_x_m = 750.0; /* the pine scene: 1500 m x 1500 m x 300 m */
  cfg.half_extent_y_m = 750.0;
  cfg.height_m = 300.0;
  cfg.max_wind_mps = o.wind_mps > 8.0 ? 1.5 * o.wind_mps : 12.0;
  if (o.threads) cfg.threads = o.threads;
  if (check(wsph_domain_create(&cfg, &d), "domain_create")) return 2;
  if (check(wsph_domain_load_heightmap_file(d, o.dem), "load_heightmap_file")) {
    fprintf(stderr, "fdm_demo: pass the DEM with --dem PATH\n");
    wsph_domain_destroy(d);
    return 2;
  }
  /* Wind from `from_deg` (compass) toward the opposite direction. */
  wind_dir[0] = -sin(o.from_deg * PI / 180.0);
  wind_dir[1] = -cos(o.from_deg * PI / 180.0);
  wind[0] = (float)(o.wind_mps * wind_dir[0]);
  wind[1] = (float)(o.wind_mps * wind_dir[1]);
  wind[2] = 0.0f;
  if (check(wsph_domain_set_global_wind(d, wind), "set_global_wind")) return 2;

  if (check(wsph_domain_geo_to_local(d, crest_lat, crest_lon, 0.0, crest), "geo_to_local") ||
      check(wsph_domain_terrain_height(d, crest[0], crest[1], &crest_z), "terrain_height"))
    return 2;
  if (check(wsph_domain_geo_to_local(d, start_lat, start_lon, crest_z + 100.0, start), "geo_to_local"))
    return 2;

  memset(&fm, 0, sizeof fm);
  fm.init = glider_init;
  fm.update = glider_update;
  fm.env = &env;
  fm.domain = d;
  fm.glider.mass_kg = 500.0;
  fm.glider.wing_area_m2 = 17.95;
  fm.glider.span_m = 17.0;
  fm.glider.cd0 = 0.0090; /* with k: best glide 34 at CL 0.61, 27 m/s */
  fm.glider.k = 0.0240;
  fm.glider.cl_max = 1.3;
  fm.glider.cd_airbrake = 0.035; /* about 2 m/s of sink at 25 m/s */
  fm.cruise_mps = fm.target_airspeed_mps = 25.0;
  fm.ridge.origin[0] = crest[0];
  fm.ridge.origin[1] = crest[1];
  fm.ridge.along[0] = -sqrt(0.5); /* south-west along the ridge */
  fm.ridge.along[1] = -sqrt(0.5);
  fm.ridge.windward[0] = -sqrt(0.5); /* toward the north-west */
  fm.ridge.windward[1] = sqrt(0.5);
  fm.ridge.standoff_m = 60.0;
  fm.ridge.crest_offset_m = 0.0;
  fm.ridge.crest_z = crest_z;
  fm.ridge.band_top_m = 150.0;

  /* The scenario loads: the domain goes to the aircraft and the wind over
   * the ridge develops before the clock starts. */
  if (check(wsph_domain_set_center(d, start[0], start[1]), "set_center")) return 2;
  wall0 = now_s();
  if (o.spinup_s > 0.0 && check(wsph_domain_step(d, o.spinup_s), "step (spin-up)")) return 2;
  if (!o.quiet)
    printf("# windsph %s fdm_demo: DEM %s, wind %.1f m/s from %.0f deg, preset %u, spin-up %.0f s in %.1f s\n",
           wsph_version(), o.dem, o.wind_mps, o.from_deg, (unsigned)o.preset, o.spinup_s, now_s() - wall0);
  {
    double cg[3] = {start[0], start[1], start[2]};
    if (check(wsph_domain_sample_wind(d, cg, &s), "sample_wind")) return 2;
    environment_from_enu(&env, s.wind_mps, s.density_kgm3);
  }
  fm.init(&fm, start, 225.0, fm.target_airspeed_mps);
  t0_z = fm.pos[2];
  if (!o.quiet)
    printf("#  time        lat         lon    alt_m  agl_m crest+m  vario  from_N_fps from_E_fps from_D_fps  roll_Nm\n");

  if (check(wsph_domain_stats(d, &st), "stats")) return 2;
  fluid0 = st.sim_time_s;
  wall0 = now_s();
  for (f = 0; f < frames; f++) {
    const double dt = 1.0 / FRAME_HZ;
    double t_lib, ground, w[3];
    float v_air[3];
    WsphStatus rc = WSPH_OK;
    int published = 0;
    if (!o.sync) {
      /* A simulator's frame starts on its clock. */
      double wait = wall0 + (double)f / FRAME_HZ - now_s();
      if (wait > 0) {
        struct timespec ts;
        ts.tv_sec = (time_t)wait;
        ts.tv_nsec = (long)((wait - (double)ts.tv_sec) * 1e9);
        nanosleep(&ts, NULL);
      }
    }
    t_lib = now_s();
    /* The library's part of the frame. */
    if (o.sync) {
      rc = wsph_domain_set_center(d, fm.pos[0], fm.pos[1]);
      if (!rc) rc = wsph_domain_step(d, dt);
    } else {
      owed += dt;
      if (in_flight) {
        rc = wsph_domain_fetch_results(d, 0, &published);
        if (published) in_flight = 0;
      }
      if (!rc) rc = wsph_domain_set_center(d, fm.pos[0], fm.pos[1]);
    }
    if (check(rc, o.sync ? "step" : "fetch_results")) {
      status = 2;
      break;
    }
    if (check(wsph_domain_sample_wind(d, fm.pos, &s), "sample_wind")) {
      status = 2;
      break;
    }
    environment_from_enu(&env, s.wind_mps, s.density_kgm3);
    environment_to_enu(&env, w);
    place_probes(probes, &fm, w);
    for (int i = 0; i < 3; i++) v_air[i] = (float)fm.vel[i];
    if (check(wsph_domain_sample_force(d, probes, NPROBES, v_air, fm.pos, &force), "sample_force")) {
      status = 2;
      break;
    }
    if (!o.sync && !in_flight) {
      if (check(wsph_domain_simulate(d, owed), "simulate")) {
        status = 2;
        break;
      }
      owed = 0.0;
      in_flight = 1;
    }
    frame_cost[f] = now_s() - t_lib;
    sum_cost += frame_cost[f];
    if (f > 0 && frame_cost[f] > max_later) max_later = frame_cost[f];
    if (published || o.sync) {
      /* How far the published fluid lags the simulator's clock (outside
       * the frame's cost: the statistics read every particle). */
      double lag;
      if (check(wsph_domain_stats(d, &st), "stats")) {
        status = 2;
        break;
      }
      lag = (double)(f + 1) / FRAME_HZ - (st.sim_time_s - fluid0);
      lag_sum += lag;
      lag_n++;
      if (lag > lag_max) lag_max = lag;
    }
    /* The flight model's part. */
    if (fm.update(&fm, dt)) {
      fprintf(stderr, "fdm_demo: the flight model stalled at t = %.2f s\n", (double)f / FRAME_HZ);
      status = 2;
      break;
    }
    if (check(wsph_domain_terrain_height(d, fm.pos[0], fm.pos[1], &ground), "terrain_height")) {
      status = 2;
      break;
    }
    if (fm.pos[2] - ground < min_agl) min_agl = fm.pos[2] - ground;
    if (fm.pos[2] <= ground) {
      /* Out of lift, the glider meets the ridge: the flight ends there. */
      landed = 1;
      f++;
      printf("# the glider reached the terrain at t = %.2f s\n", (double)f / FRAME_HZ);
      break;
    }
    if (!o.quiet && (f + 1) % FRAME_HZ == 0) {
      double lat, lon, roll;
      if (check(wsph_domain_local_to_geo(d, fm.pos[0], fm.pos[1], &lat, &lon), "local_to_geo")) {
        status = 2;
        break;
      }
      /* The rolling moment of the probes about the forward axis. */
      {
        double hx = fm.vel[0] - w[0], hy = fm.vel[1] - w[1], hn = sqrt(hx * hx + hy * hy);
        roll = (force.moment_nm[0] * hx + force.moment_nm[1] * hy) / (hn > 0 ? hn : 1);
      }
      printf("%7.1f %10.5f %11.5f %8.1f %6.1f %7.1f %+6.2f %10.2f %10.2f %10.2f %8.1f\n", (double)(f + 1) / FRAME_HZ,
             lat, lon, fm.pos[2], fm.pos[2] - ground, fm.pos[2] - fm.ridge.crest_z, fm.vario_mps, env.wind_from_north_fps,
             env.wind_from_east_fps, env.wind_from_down_fps, roll);
    }
  }
  if (status == 0) {
    double flown = (double)f / FRAME_HZ;
    double wall = now_s() - wall0, climb = (fm.pos[2] - t0_z) / flown;
    frames = f;
    double energy_climb =
        (fm.pos[2] + fm.airspeed_mps * fm.airspeed_mps / (2 * G) - t0_z -
         fm.target_airspeed_mps * fm.target_airspeed_mps / (2 * G)) / flown;
    qsort(frame_cost, (size_t)frames, sizeof *frame_cost, cmp_double);
    if (in_flight) {
      int published = 0;
      /* The worker's rate: the fluid's time over the wall clock, counted
       * until the last work finishes. */
      if (check(wsph_domain_fetch_results(d, 1, &published), "fetch_results")) status = 2;
    }
    wsph_domain_stats(d, &st);
    printf("summary: mean climb rate %+.3f m/s over %.0f s (total energy %+.3f m/s), lowest %.1f m above ground\n",
           climb, flown, energy_climb, min_agl);
    printf("summary: %s; frame cost (library calls on the simulator's thread) mean %.3f ms, p99 %.3f ms, max %.3f ms "
           "(after the first frame %.3f ms) over %ld frames at %d Hz\n",
           o.sync ? "synchronous (wsph_domain_step)" : "background (simulate/fetch_results)", 1e3 * sum_cost / frames,
           1e3 * frame_cost[(size_t)(0.99 * (frames - 1))], 1e3 * frame_cost[frames - 1], 1e3 * max_later, frames,
           FRAME_HZ);
    printf("summary: the fluid's clock behind the simulator's: mean %.3f s, max %.3f s (at %ld publications); "
           "the fluid advanced %.1f s in %.1f s of wall clock (worker real-time factor %.2f)\n",
           lag_n ? lag_sum / lag_n : 0.0, lag_max, lag_n, st.sim_time_s - fluid0, now_s() - wall0,
           (st.sim_time_s - fluid0) / (now_s() - wall0));
    printf("summary: %.1f s simulated in %.1f s (real-time factor %.2f); %llu SPH + %llu inflow + %llu ghost particles\n",
           flown, wall, flown / wall, (unsigned long long)st.sph_particles,
           (unsigned long long)st.inflow_particles, (unsigned long long)st.ghost_particles);
    if (o.expect > 0 && (!(climb > 0.0) || landed)) {
      printf("FAIL: expected a positive mean climb rate (ridge lift) over the whole flight\n");
      status = 1;
    } else if (o.expect < 0 && !(climb < 0.0)) {
      printf("FAIL: expected a negative mean climb rate (no wind, no lift)\n");
      status = 1;
    } else if (o.expect) {
      printf("PASS: mean climb rate %s as expected\n", o.expect > 0 ? "positive" : "negative");
    }
  }
  free(frame_cost);
  wsph_domain_destroy(d);
  return status;
}
