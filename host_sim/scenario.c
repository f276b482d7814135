/* Scenario file parser; see scenario.h. */
#include "scenario.h"

#include "ctl_wave.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef SMA_SCENARIO_DIR
#define SMA_SCENARIO_DIR "host_sim/scenarios"
#endif

static const double s_pi = 3.14159265358979323846;

const char *scn_dir(void)
{
    const char *d = getenv("SMA_SCENARIO_DIR");
    return (d != NULL && d[0] != '\0') ? d : SMA_SCENARIO_DIR;
}

static char *s_trim(char *p)
{
    while (isspace((unsigned char)*p)) {
        ++p;
    }
    char *e = p + strlen(p);
    while (e > p && isspace((unsigned char)e[-1])) {
        *--e = '\0';
    }
    return p;
}

static int s_num(const char *tok, double *out)
{
    if (tok == NULL) {
        return -1;
    }
    char *end = NULL;
    errno = 0;
    const double v = strtod(tok, &end);
    if (end == tok || *end != '\0' || errno != 0 || !isfinite(v)) {
        return -1;
    }
    *out = v;
    return 0;
}

/* "T kind args..." into a waveform segment. */
static int s_parse_seg(scn_wave_t *w, char *rest, char *err, size_t errlen,
                       const char *where)
{
    double v[5] = {0, 0, 0, 0, 0};
    char *tok[7] = {0};
    int nt = 0;
    for (char *t = strtok(rest, " \t"); t != NULL && nt < 7; t = strtok(NULL, " \t")) {
        tok[nt++] = t;
    }
    if (nt < 3 || s_num(tok[0], &v[0]) != 0) {
        snprintf(err, errlen, "%s: expected '<t> hold|ramp|sine <values>'", where);
        return -1;
    }
    scn_seg_t sg;
    memset(&sg, 0, sizeof sg);
    sg.t0 = v[0];
    int need;
    if (strcmp(tok[1], "hold") == 0) {
        sg.kind = SCN_HOLD;
        need = 1;
    } else if (strcmp(tok[1], "ramp") == 0) {
        sg.kind = SCN_RAMP;
        need = 3;
    } else if (strcmp(tok[1], "sine") == 0) {
        sg.kind = SCN_SINE;
        need = 3;
    } else {
        snprintf(err, errlen, "%s: unknown segment kind '%s' (hold, ramp, sine)",
                 where, tok[1]);
        return -1;
    }
    const int nargs = nt - 2;
    const int maxargs = (sg.kind == SCN_SINE) ? 4 : need;
    if (nargs < need || nargs > maxargs) {
        snprintf(err, errlen, "%s: '%s' takes %d value(s)", where, tok[1], need);
        return -1;
    }
    for (int i = 0; i < nargs; ++i) {
        if (s_num(tok[2 + i], &v[1 + i]) != 0) {
            snprintf(err, errlen, "%s: '%s' is not a number", where, tok[2 + i]);
            return -1;
        }
    }
    sg.a = v[1];
    sg.b = v[2];
    sg.c = v[3];
    sg.d = v[4];
    if (sg.kind == SCN_RAMP && !(sg.c > 0.0)) {
        snprintf(err, errlen, "%s: ramp duration must be > 0", where);
        return -1;
    }
    if (sg.kind == SCN_SINE && !(sg.c > 0.0)) {
        snprintf(err, errlen, "%s: sine frequency must be > 0", where);
        return -1;
    }
    if (w->n > 0 && sg.t0 < w->seg[w->n - 1].t0) {
        snprintf(err, errlen, "%s: segments must be in time order", where);
        return -1;
    }
    if (w->n >= SCN_MAX_SEG) {
        snprintf(err, errlen, "%s: more than %d segments", where, SCN_MAX_SEG);
        return -1;
    }
    w->seg[w->n++] = sg;
    return 0;
}

/* "SHAPE AMP OFF PERIOD_S" for the board's generator (ctl_wave.h). */
static int s_parse_board_wave(scenario_t *s, char *val)
{
    static const struct {
        const char *name;
        uint8_t shape;
    } shapes[] = {{"step", (uint8_t)CTL_WAVE_STEP},
                  {"ramp", (uint8_t)CTL_WAVE_RAMP},
                  {"sine", (uint8_t)CTL_WAVE_SINE},
                  {"trapezoid", (uint8_t)CTL_WAVE_TRAPEZOID}};
    char *tok[5] = {0};
    int nt = 0;
    for (char *t = strtok(val, " \t"); t != NULL && nt < 5; t = strtok(NULL, " \t")) {
        tok[nt++] = t;
    }
    double v[3];
    if (nt != 4 || s_num(tok[1], &v[0]) != 0 || s_num(tok[2], &v[1]) != 0 ||
        s_num(tok[3], &v[2]) != 0 || !(v[2] > 0.0) || v[2] > 1.0e5) {
        return -1;
    }
    for (size_t i = 0; i < sizeof shapes / sizeof shapes[0]; ++i) {
        if (strcmp(tok[0], shapes[i].name) == 0) {
            s->bwave_shape = shapes[i].shape;
            s->bwave_amp = v[0];
            s->bwave_off = v[1];
            s->bwave_period_s = v[2];
            return 0;
        }
    }
    return -1;
}

static const struct {
    const char *name;
    uint8_t mode;
} s_modes[] = {{"off", 0}, {"single", 1}, {"diff", 2}, {"pos", 3}, {"openloop", 4}};

static int s_resolve(const char *name_or_path, char *path, size_t n)
{
    const size_t len = strlen(name_or_path);
    if (strchr(name_or_path, '/') != NULL ||
        (len > 4 && strcmp(name_or_path + len - 4, ".scn") == 0)) {
        return snprintf(path, n, "%s", name_or_path) >= (int)n ? -1 : 0;
    }
    return snprintf(path, n, "%s/%s.scn", scn_dir(), name_or_path) >= (int)n ? -1 : 0;
}

int scn_load(scenario_t *s, const char *name_or_path, char *err, size_t errlen)
{
    memset(s, 0, sizeof *s);
    s->mode = 255U;
    if (s_resolve(name_or_path, s->path, sizeof s->path) != 0) {
        snprintf(err, errlen, "scenario name too long");
        return -1;
    }
    FILE *f = fopen(s->path, "r");
    if (f == NULL) {
        snprintf(err, errlen, "unknown scenario '%s' (no %s; see 'sma_sim list')",
                 name_or_path, s->path);
        return -1;
    }
    char line[512];
    int lineno = 0;
    int rc = 0;
    while (rc == 0 && fgets(line, sizeof line, f) != NULL) {
        ++lineno;
        char where[600];
        snprintf(where, sizeof where, "%s:%d", s->path, lineno);
        char *hash = strchr(line, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        char *p = s_trim(line);
        if (*p == '\0') {
            continue;
        }
        if (strncmp(p, "ref ", 4) == 0 || strncmp(p, "ref\t", 4) == 0) {
            rc = s_parse_seg(&s->ref, p + 4, err, errlen, where);
            continue;
        }
        if (strncmp(p, "slide ", 6) == 0 || strncmp(p, "slide\t", 6) == 0) {
            rc = s_parse_seg(&s->slide, p + 6, err, errlen, where);
            continue;
        }
        if (strncmp(p, "change ", 7) == 0) {
            /* change <t> <key> = <value> */
            char key[SCN_KEY_LEN] = {0};
            double t = 0.0, v = 0.0;
            char tail;
            if (sscanf(p + 7, "%lf %47s = %lf %c", &t, key, &v, &tail) != 3 ||
                !isfinite(t) || t < 0.0 || !isfinite(v)) {
                snprintf(err, errlen, "%s: expected 'change <t> <key> = <value>'", where);
                rc = -1;
            } else if (s->nchange >= SCN_MAX_CHANGE ||
                       (s->nchange > 0 && t < s->change[s->nchange - 1].t)) {
                snprintf(err, errlen, "%s: too many 'change' lines, or not in time order", where);
                rc = -1;
            } else {
                scn_change_t *c = &s->change[s->nchange++];
                c->t = t;
                snprintf(c->key, sizeof c->key, "%s", key);
                c->value = (float)v;
            }
            continue;
        }
        if (strncmp(p, "repeat ", 7) == 0) {
            double v = 0.0;
            if (s_num(s_trim(p + 7), &v) != 0 || !(v > 0.0)) {
                snprintf(err, errlen, "%s: repeat takes a period > 0 s", where);
                rc = -1;
            }
            s->ref.repeat = v;
            continue;
        }
        char *eq = strchr(p, '=');
        if (eq == NULL) {
            snprintf(err, errlen, "%s: cannot parse '%s'", where, p);
            rc = -1;
            continue;
        }
        *eq = '\0';
        char *key = s_trim(p);
        char *val = s_trim(eq + 1);
        if (strncmp(key, "set ", 4) == 0) {
            key = s_trim(key + 4);
            double v;
            if (s_num(val, &v) != 0) {
                snprintf(err, errlen, "%s: %s: '%s' is not a number", where, key, val);
                rc = -1;
            } else if (s->nset >= SCN_MAX_SET || strlen(key) >= SCN_KEY_LEN) {
                snprintf(err, errlen, "%s: too many or too long 'set' lines", where);
                rc = -1;
            } else {
                snprintf(s->set[s->nset].key, SCN_KEY_LEN, "%s", key);
                s->set[s->nset].value = (float)v;
                s->nset++;
            }
        } else if (strcmp(key, "name") == 0) {
            snprintf(s->name, sizeof s->name, "%s", val);
        } else if (strcmp(key, "thesis") == 0) {
            if (s->nthesis >= SCN_MAX_THESIS) {
                snprintf(err, errlen, "%s: more than %d 'thesis' lines", where, SCN_MAX_THESIS);
                rc = -1;
            } else {
                snprintf(s->thesis[s->nthesis++], sizeof s->thesis[0], "%s", val);
            }
        } else if (strcmp(key, "description") == 0) {
            snprintf(s->description, sizeof s->description, "%s", val);
        } else if (strcmp(key, "mode") == 0) {
            for (size_t i = 0; i < sizeof s_modes / sizeof s_modes[0]; ++i) {
                if (strcmp(val, s_modes[i].name) == 0) {
                    s->mode = s_modes[i].mode;
                }
            }
            if (s->mode == 255U) {
                snprintf(err, errlen, "%s: unknown mode '%s' (off, single, diff, pos, openloop)",
                         where, val);
                rc = -1;
            }
        } else if (strcmp(key, "board_wave") == 0) {
            if (s_parse_board_wave(s, val) != 0) {
                snprintf(err, errlen,
                         "%s: board_wave: expected 'step|ramp|sine|trapezoid AMP OFF PERIOD_S' "
                         "with 0 < PERIOD_S <= 100000",
                         where);
                rc = -1;
            }
        } else if (strcmp(key, "duration") == 0 || strcmp(key, "settle") == 0) {
            double v;
            if (s_num(val, &v) != 0 || v < 0.0 || v > 1.0e6) {
                snprintf(err, errlen, "%s: %s must be a number of seconds >= 0", where, key);
                rc = -1;
            } else if (key[0] == 'd') {
                s->duration = v;
            } else {
                s->settle = v;
            }
        } else {
            snprintf(err, errlen, "%s: unknown field '%s'", where, key);
            rc = -1;
        }
    }
    fclose(f);
    if (rc != 0) {
        return -1;
    }
    if (s->mode == 255U) {
        snprintf(err, errlen, "%s: no 'mode' line", s->path);
        return -1;
    }
    if (s->ref.n == 0 && s->mode != 0U) {
        snprintf(err, errlen, "%s: no 'ref' line", s->path);
        return -1;
    }
    if (s->name[0] == '\0') {
        snprintf(s->name, sizeof s->name, "%s", name_or_path);
    }
    return 0;
}

static double s_seg_value(const scn_seg_t *g, double t)
{
    const double dt = t - g->t0;
    switch (g->kind) {
    case SCN_HOLD:
        return g->a;
    case SCN_RAMP:
        if (dt <= 0.0) {
            return g->a;
        }
        return dt >= g->c ? g->b : g->a + (g->b - g->a) * dt / g->c;
    case SCN_SINE:
        return g->a + g->b * sin(2.0 * s_pi * g->c * dt + g->d * s_pi / 180.0);
    }
    return 0.0;
}

double scn_eval(const scn_wave_t *w, double t)
{
    if (w->n == 0) {
        return 0.0;
    }
    if (w->repeat > 0.0 && t > w->seg[0].t0) {
        const double span = w->repeat;
        t = w->seg[0].t0 + fmod(t - w->seg[0].t0, span);
    }
    int i = 0;
    while (i + 1 < w->n && w->seg[i + 1].t0 <= t) {
        ++i;
    }
    if (t < w->seg[0].t0) {
        return s_seg_value(&w->seg[0], w->seg[0].t0);
    }
    return s_seg_value(&w->seg[i], t);
}

/* Natural order, so fig6.5 sorts before fig6.10. */
static int s_cmp(const void *a, const void *b)
{
    const char *x = *(const char *const *)a;
    const char *y = *(const char *const *)b;
    while (*x != '\0' && *y != '\0') {
        if (isdigit((unsigned char)*x) && isdigit((unsigned char)*y)) {
            char *ex, *ey;
            const unsigned long nx = strtoul(x, &ex, 10);
            const unsigned long ny = strtoul(y, &ey, 10);
            if (nx != ny) {
                return nx < ny ? -1 : 1;
            }
            x = ex;
            y = ey;
        } else {
            if (*x != *y) {
                return (unsigned char)*x < (unsigned char)*y ? -1 : 1;
            }
            ++x;
            ++y;
        }
    }
    return (unsigned char)*x - (unsigned char)*y;
}

int scn_list(void)
{
    DIR *d = opendir(scn_dir());
    if (d == NULL) {
        fprintf(stderr, "error: cannot open scenario directory %s\n", scn_dir());
        return -1;
    }
    char *names[512];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL && n < 512) {
        const size_t len = strlen(e->d_name);
        if (len > 4 && strcmp(e->d_name + len - 4, ".scn") == 0) {
            names[n] = malloc(len + 1);
            if (names[n] != NULL) {
                memcpy(names[n], e->d_name, len - 4);
                names[n][len - 4] = '\0';
                ++n;
            }
        }
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], s_cmp);
    int rc = 0;
    for (int i = 0; i < n; ++i) {
        scenario_t *s = malloc(sizeof *s);
        char err[256];
        if (s != NULL && scn_load(s, names[i], err, sizeof err) == 0) {
            printf("%-10s %s\n", names[i], s->description);
        } else {
            printf("%-10s (invalid: %s)\n", names[i], s != NULL ? err : "out of memory");
            rc = -1;
        }
        free(s);
        free(names[i]);
    }
    return rc;
}
