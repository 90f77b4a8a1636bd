/* src/surface.c: asperity lists as structures of arrays (MODEL.md section 4). */
#include <math.h>
#include <stdlib.h>

#include "internal.h"
#include "mft/surface.h"

struct mft_surface {
    size_t count, capacity;
    double *x_m, *y_m, *height_m, *radius_m;
};

mft_surface *mft_surface_create(size_t capacity) {
    mft_surface *s = calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    const size_t cap = capacity ? capacity : 1;
    s->x_m = malloc(cap * sizeof(double));
    s->y_m = malloc(cap * sizeof(double));
    s->height_m = malloc(cap * sizeof(double));
    s->radius_m = malloc(cap * sizeof(double));
    if (!s->x_m || !s->y_m || !s->height_m || !s->radius_m) {
        mft_surface_free(s);
        return NULL;
    }
    s->capacity = cap;
    return s;
}

void mft_surface_free(mft_surface *s) {
    if (s == NULL) return;
    free(s->x_m);
    free(s->y_m);
    free(s->height_m);
    free(s->radius_m);
    free(s);
}

mft_status mft_surface_add(mft_surface *s, double x_m, double y_m, double height_m,
                           double radius_m, mft_error *err) {
    MFT__RETURN_IF(s == NULL, err, MFT_ERR_INVALID, "surface: NULL");
    MFT__RETURN_IF(!isfinite(x_m) || !isfinite(y_m), err, MFT_ERR_RANGE,
                   "surface: asperity position (%g m, %g m) is not finite", x_m, y_m);
    MFT__RETURN_IF(!(isfinite(height_m) && height_m >= 0.0), err, MFT_ERR_RANGE,
                   "surface: asperity height %g m must be finite and >= 0", height_m);
    MFT__RETURN_IF(!mft__is_positive(radius_m), err, MFT_ERR_RANGE,
                   "surface: asperity radius %g m must be finite and > 0", radius_m);
    MFT__RETURN_IF(s->count >= s->capacity, err, MFT_ERR_NOMEM,
                   "surface: capacity of %zu asperities exhausted", s->capacity);
    const size_t i = s->count++;
    s->x_m[i] = x_m;
    s->y_m[i] = y_m;
    s->height_m[i] = height_m;
    s->radius_m[i] = radius_m;
    return MFT_OK;
}

mft_surface *mft_surface_create_smooth(double lens_radius_m, mft_error *err) {
    mft_surface *s = mft_surface_create(1);
    if (s == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "surface: out of memory");
        return NULL;
    }
    if (mft_surface_add(s, 0.0, 0.0, 0.0, lens_radius_m, err) != MFT_OK) {
        mft_surface_free(s);
        return NULL;
    }
    return s;
}

size_t mft_surface_count(const mft_surface *s) { return s->count; }
const double *mft_surface_x_m(const mft_surface *s) { return s->x_m; }
const double *mft_surface_y_m(const mft_surface *s) { return s->y_m; }
const double *mft_surface_height_m(const mft_surface *s) { return s->height_m; }
const double *mft_surface_radius_m(const mft_surface *s) { return s->radius_m; }

const char *mft_surface_kind_name(mft_surface_kind kind) {
    switch (kind) {
    case MFT_SURFACE_SMOOTH: return "smooth";
    case MFT_SURFACE_LATTICE: return "lattice";
    case MFT_SURFACE_RANDOM: return "random";
    case MFT_SURFACE_FILE: return "file";
    }
    return "unknown";
}
