/* The ridge scene the C tests share: a Gaussian ridge h(x) = 150 exp(−(x/300)²)
 * m on a 4 km grid of 20 m cells, a domain of 20 m spacing over a 400 m ×
 * 400 m × 200 m region centred at (−100, 0), wind 14/6 m/s. */
#ifndef WINDSPH_RIDGE_SCENE_H
#define WINDSPH_RIDGE_SCENE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "windsph.h"

#define RIDGE_COLS 201
#define RIDGE_CELL 20.0

/* Prints the failed call with the library's message and exits. */
static void ridge_fail(const char *test, const char *what) {
  char msg[512];
  wsph_last_error_message(msg, sizeof msg);
  fprintf(stderr, "%s: %s (%s)\n", test, what, msg);
  exit(1);
}

/* A new domain of the scene with `solver` and `threads`; exits on failure. */
static WsphDomain *ridge_domain(const char *test, uint32_t solver, uint32_t threads) {
  static float heights[RIDGE_COLS * RIDGE_COLS];
  const float wind[3] = {14.0f, 6.0f, 0.0f};
  WsphConfig cfg;
  WsphDomain *d = NULL;
  int i, j;
  for (j = 0; j < RIDGE_COLS; j++)
    for (i = 0; i < RIDGE_COLS; i++) {
      double x = -2000.0 + RIDGE_CELL * i;
      heights[j * RIDGE_COLS + i] = (float)(150.0 * exp(-(x / 300.0) * (x / 300.0)));
    }
  wsph_config_default(&cfg);
  cfg.particle_spacing_m = 20.0;
  cfg.half_extent_x_m = 200.0;
  cfg.half_extent_y_m = 200.0;
  cfg.height_m = 200.0;
  cfg.threads = threads;
  cfg.solver = solver;
  if (wsph_domain_create(&cfg, &d) != WSPH_OK) ridge_fail(test, "create");
  if (wsph_domain_load_heightmap(d, heights, RIDGE_COLS, RIDGE_COLS, RIDGE_CELL, RIDGE_CELL, -2000.0, -2000.0) !=
      WSPH_OK)
    ridge_fail(test, "load_heightmap");
  if (wsph_domain_set_center(d, -100.0, 0.0) != WSPH_OK) ridge_fail(test, "set_center");
  if (wsph_domain_set_global_wind(d, wind) != WSPH_OK) ridge_fail(test, "set_global_wind");
  return d;
}

#endif
