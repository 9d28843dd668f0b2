/* Parameter table implementation: everything is generated from io/params.def. */
#include "io/params.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

static const sj_param_info rows[] = {
#define SJ_D(sec, key, def, lo, hi, bnd, unit, help) \
    {#sec, #key, unit, help, "", bnd, #def, SJ_PT_DOUBLE, lo, hi, offsetof(sj_params, key)},
#define SJ_I(sec, key, def, lo, hi, unit, help) \
    {#sec, #key, unit, help, "", "[]", #def, SJ_PT_INT, lo, hi, offsetof(sj_params, key)},
#define SJ_S(sec, key, def, choices, help) \
    {#sec, #key, "", help, choices, "", def, SJ_PT_STRING, 0, 0, offsetof(sj_params, key)},
#include "io/params.def"
#undef SJ_D
#undef SJ_I
#undef SJ_S
};
enum { NROWS = sizeof rows / sizeof rows[0] };

int sj_params_count(void) { return NROWS; }
const sj_param_info *sj_params_row(int k) { return (k >= 0 && k < NROWS) ? &rows[k] : NULL; }

void sj_params_defaults(sj_params *p)
{
    memset(p, 0, sizeof *p);
#define SJ_D(sec, key, def, lo, hi, bnd, unit, help) p->key = (def);
#define SJ_I(sec, key, def, lo, hi, unit, help) p->key = (def);
#define SJ_S(sec, key, def, choices, help) snprintf(p->key, SJ_STR_MAX, "%s", def);
#include "io/params.def"
#undef SJ_D
#undef SJ_I
#undef SJ_S
}

static const sj_param_info *find_row(const char *section, const char *key)
{
    for (int k = 0; k < NROWS; k++)
        if (strcmp(rows[k].key, key) == 0 && (!section || strcmp(rows[k].section, section) == 0))
            return &rows[k];
    return NULL;
}

static int in_choices(const char *choices, const char *v)
{
    size_t n = strlen(v);
    const char *c = choices;
    while (*c) {
        const char *bar = strchr(c, '|');
        size_t len = bar ? (size_t)(bar - c) : strlen(c);
        if (len == n && strncmp(c, v, n) == 0) return 1;
        if (!bar) break;
        c = bar + 1;
    }
    return 0;
}

/* Parse and range-check one value into p. where: "file:line" or "--set" for messages. */
static int assign(sj_params *p, const sj_param_info *r, const char *value, const char *where,
                  sj_status *st)
{
    char *base = (char *)p + r->offset;
    while (*value == ' ' || *value == '\t') value++;
    if (r->type == SJ_PT_STRING) {
        if (*r->choices && !in_choices(r->choices, value))
            return sj_fail(st, SJ_ERR_INPUT, "%s: key '%s': '%s' is not one of %s", where, r->key,
                           value, r->choices);
        if (strlen(value) >= SJ_STR_MAX || *value == '\0')
            return sj_fail(st, SJ_ERR_INPUT, "%s: key '%s': empty or too long value", where,
                           r->key);
        snprintf(base, SJ_STR_MAX, "%s", value);
        return 0;
    }
    char *end = NULL;
    errno = 0;
    double v = (r->type == SJ_PT_INT) ? (double)strtoll(value, &end, 10) : strtod(value, &end);
    while (end && (*end == ' ' || *end == '\t')) end++;
    if (end == value || !end || *end != '\0' || errno == ERANGE || !isfinite(v))
        return sj_fail(st, SJ_ERR_INPUT, "%s: key '%s': malformed %s value '%s'", where, r->key,
                       r->type == SJ_PT_INT ? "integer" : "number", value);
    int lo_open = r->bounds[0] == '(', hi_open = r->bounds[1] == ')';
    if ((lo_open ? v <= r->lo : v < r->lo) || (hi_open ? v >= r->hi : v > r->hi))
        return sj_fail(st, SJ_ERR_INPUT, "%s: key '%s' = %s is out of range %c%g, %g%c", where,
                       r->key, value, r->bounds[0], r->lo, r->hi, r->bounds[1]);
    if (r->type == SJ_PT_INT) *(int *)base = (int)v;
    else *(double *)base = v;
    return 0;
}

typedef struct {
    sj_params *p;
    const char *path;
    sj_status *st;  /* the first entry's failure, its message starting "path: " */
} ini_ctx;

/* Debian's inih passes no line number to the handler; ini_parse_file returns the line of the
 * first handler error, so messages are built without it and prefixed afterwards. */
static int on_ini_entry(void *user, const char *section, const char *name, const char *value)
{
    ini_ctx *c = user;
    if (c->st->code) return 0;
    const char *where = c->path;
    const sj_param_info *r = find_row(section, name);
    if (!r) {
        const sj_param_info *other = find_row(NULL, name);
        if (other)
            sj_fail(c->st, SJ_ERR_INPUT, "%s: key '%s' belongs in section [%s], not [%s]", where,
                    name, other->section, section);
        else
            sj_fail(c->st, SJ_ERR_INPUT, "%s: unknown key '%s' in section [%s]", where, name,
                    section);
        return 0;
    }
    return assign(c->p, r, value, where, c->st) ? 0 : 1;
}

int sj_params_load_ini(sj_params *p, const char *path, sj_status *st)
{
    FILE *f = fopen(path, "r");
    if (!f) return sj_fail(st, SJ_ERR_INPUT, "%s: cannot open config file: %s", path,
                           strerror(errno));
    sj_status entry = SJ_STATUS_INIT;
    ini_ctx c = {p, path, &entry};
    int rc = ini_parse_file(f, on_ini_entry, &c);
    fclose(f);
    if (entry.code) /* the message starts with "path: "; the line number goes after the path */
        return sj_fail(st, entry.code, "%s:%d:%s", path, rc, entry.msg + strlen(path) + 1);
    if (rc != 0)
        return sj_fail(st, SJ_ERR_INPUT, "%s:%d: malformed line (expected [section] or key = "
                       "value)", path, rc);
    return SJ_OK;
}

int sj_params_set(sj_params *p, const char *assignment, sj_status *st)
{
    const char *eq = strchr(assignment, '=');
    if (!eq || eq == assignment)
        return sj_fail(st, SJ_ERR_INPUT, "--set '%s': expected key=value", assignment);
    char key[128];
    size_t klen = (size_t)(eq - assignment);
    if (klen >= sizeof key) klen = sizeof key - 1;
    memcpy(key, assignment, klen);
    key[klen] = '\0';
    char *dot = strchr(key, '.');
    const sj_param_info *r;
    if (dot) {
        *dot = '\0';
        r = find_row(key, dot + 1);
        if (!r)
            return sj_fail(st, SJ_ERR_INPUT, "--set: unknown key '%s.%s'", key, dot + 1);
    } else {
        r = find_row(NULL, key);
        if (!r)
            return sj_fail(st, SJ_ERR_INPUT, "--set: unknown key '%s'", key);
    }
    return assign(p, r, eq + 1, "--set", st);
}

int sj_params_check(const sj_params *p, sj_status *st)
{
    if (strcmp(p->threads, "auto") != 0) {
        char *end = NULL;
        long t = strtol(p->threads, &end, 10);
        if (end == p->threads || *end != '\0' || t < 1 || t > 1024)
            return sj_fail(st, SJ_ERR_INPUT, "key 'threads' = '%s': auto or a number of threads "
                           "in [1, 1024]", p->threads);
    }
    if (strcmp(p->geometry, "lees_edwards") == 0 && strcmp(p->mode, "transient") == 0)
        return sj_fail(st, SJ_ERR_INPUT, "key 'mode': geometry = lees_edwards runs at fixed "
                       "volume and needs mode = steady (or solve)");
    if (p->prep_strain_min > p->prep_strain_max)
        return sj_fail(st, SJ_ERR_INPUT, "key 'prep_strain_min' = %g exceeds prep_strain_max = %g",
                       p->prep_strain_min, p->prep_strain_max);
    if (p->phi_insert >= p->phi && strcmp(p->geometry, "walls") == 0)
        return sj_fail(st, SJ_ERR_INPUT, "key 'phi_insert' = %g must be below phi = %g",
                       p->phi_insert, p->phi);
    return 0;
}

void sj_params_value_text(const sj_params *p, const sj_param_info *r, char *buf, size_t len)
{
    const char *base = (const char *)p + r->offset;
    switch (r->type) {
    case SJ_PT_DOUBLE: snprintf(buf, len, "%.17g", *(const double *)base); break;
    case SJ_PT_INT: snprintf(buf, len, "%d", *(const int *)base); break;
    case SJ_PT_STRING: snprintf(buf, len, "%s", base); break;
    }
}

void sj_params_help(FILE *out)
{
    const char *sec = "";
    for (int k = 0; k < NROWS; k++) {
        const sj_param_info *r = &rows[k];
        if (strcmp(sec, r->section) != 0) {
            fprintf(out, "\n[%s]\n", r->section);
            sec = r->section;
        }
        char range[96];
        if (r->type == SJ_PT_STRING) snprintf(range, sizeof range, "%s", *r->choices ? r->choices : "text");
        else snprintf(range, sizeof range, "%c%g, %g%c", r->bounds[0], r->lo, r->hi, r->bounds[1]);
        fprintf(out, "  %-20s %-12s %-22s %-6s %s\n", r->key, r->def_text, range, r->unit, r->help);
    }
}

void sj_params_markdown(FILE *out)
{
    fprintf(out, "| section | key | default | range | unit | meaning |\n|---|---|---|---|---|---|\n");
    for (int k = 0; k < NROWS; k++) {
        const sj_param_info *r = &rows[k];
        char range[96];
        if (r->type == SJ_PT_STRING) snprintf(range, sizeof range, "%s", *r->choices ? r->choices : "text");
        else snprintf(range, sizeof range, "%c%g, %g%c", r->bounds[0], r->lo, r->hi, r->bounds[1]);
        /* '|' separates the choices: escape it for the table */
        char esc[192];
        size_t m = 0;
        for (const char *c = range; *c && m + 2 < sizeof esc; c++) {
            if (*c == '|') esc[m++] = '\\';
            esc[m++] = *c;
        }
        esc[m] = '\0';
        fprintf(out, "| %s | `%s` | %s | %s | %s | %s |\n", r->section, r->key, r->def_text, esc,
                *r->unit ? r->unit : "", r->help);
    }
}
