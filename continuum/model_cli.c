/* `shearjam model CONFIG.ini [--set key=value]... [--sweep H|Jf]`: parameter loading, checks,
 * the transient run and the 0⁺ sweeps, HDF5 output (layout in continuum/model.h). */
#include "continuum/model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "io/h5.h"
#include "io/observables.h"
#include "io/units.h"

#define SJ_MODEL_LIST_MAX 256

/* The model's rows of the observable table (io/observables.h), in table order. */
#define NAME_(name, unit, help) #name,
#define UNIT_(name, unit, help) unit,
static const char *mobs_name[] = {SJ_OBS_TABLE(SJ_OBS_MODEL_ROW, NAME_)};
static const char *mobs_unit[] = {SJ_OBS_TABLE(SJ_OBS_MODEL_ROW, UNIT_)};
static const char *mprof_name[] = {SJ_PROF_TABLE(SJ_OBS_MODEL_ROW, NAME_)};
static const char *mprof_unit[] = {SJ_PROF_TABLE(SJ_OBS_MODEL_ROW, UNIT_)};
#undef NAME_
#undef UNIT_
enum { N_MOBS = sizeof mobs_name / sizeof *mobs_name, SJ_PROFILE_NAMES = sizeof mprof_name / sizeof *mprof_name };

/* The value of scalar row `name` (NAN: a row the table gives the model that it does not compute,
 * an error caught by model_rows_ok). */
static double model_scalar(const sj_model_obs *o, const char *name)
{
    if (!strcmp(name, "strain")) return o->strain;
    if (!strcmp(name, "wall_position")) return o->wall;
    if (!strcmp(name, "phi")) return o->phi_mean;
    if (!strcmp(name, "P_bottom")) return o->P_bottom;
    if (!strcmp(name, "tau")) return o->tau;
    return NAN;
}

/* The argument slot of sj_model_profiles (y, P, phi, v, frictional fraction) of profile `name`. */
static int model_profile_slot(const char *name)
{
    const char *slots[5] = {"y_centre", "P", "phi", "v", "frictional_fraction"};
    for (int k = 0; k < 5; k++)
        if (!strcmp(name, slots[k])) return k;
    return -1;
}

/* Every row the table marks as the model's has a value here. */
static int model_rows_ok(void)
{
    sj_model_obs o = {0};
    for (int k = 0; k < N_MOBS; k++)
        if (isnan(model_scalar(&o, mobs_name[k]))) {
            fprintf(stderr, "shearjam: model: observable '%s' (io/observables.h) has no model value\n",
                    mobs_name[k]);
            return 0;
        }
    for (int k = 0; k < SJ_PROFILE_NAMES; k++)
        if (model_profile_slot(mprof_name[k]) < 0) {
            fprintf(stderr, "shearjam: model: profile '%s' (io/observables.h) has no model value\n",
                    mprof_name[k]);
            return 0;
        }
    return 1;
}

/* The profiles of m in table order: arr[k] of n values each, from the 5 slots of
 * sj_model_profiles (slot scratch: 5 n values). */
static void model_profiles_ordered(const sj_model *m, double *slot, double **arr)
{
    int n = sj_model_nodes(m);
    double *s[5];
    for (int k = 0; k < 5; k++) s[k] = slot + (size_t)k * (size_t)n;
    sj_model_profiles(m, s[0], s[1], s[2], s[3], s[4]);
    for (int k = 0; k < SJ_PROFILE_NAMES; k++) arr[k] = s[model_profile_slot(mprof_name[k])];
}

static const char *usage =
    "usage: shearjam model CONFIG.ini [--set key=value]... [--sweep H|Jf]";

static double wall_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Parse a comma-separated list of positive numbers ("25,50,100"). Returns the count, or -1 with
 * a message naming the key. */
static int parse_list(const char *key, const char *text, double *out, int max, char *err,
                      size_t errlen)
{
    int n = 0;
    const char *p = text;
    while (*p) {
        while (*p == ' ' || *p == '\t') p++;
        char *end = NULL;
        double v = strtod(p, &end);
        if (end == p || !isfinite(v) || !(v > 0.0)) {
            snprintf(err, errlen, "key '%s' = '%s': entries must be positive numbers separated "
                                  "by commas", key, text);
            return -1;
        }
        if (n == max) {
            snprintf(err, errlen, "key '%s': more than %d entries", key, max);
            return -1;
        }
        out[n++] = v;
        p = end;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == ',') p++;
        else if (*p) {
            snprintf(err, errlen, "key '%s' = '%s': unexpected '%c'", key, text, *p);
            return -1;
        }
    }
    if (n == 0) snprintf(err, errlen, "key '%s' is an empty list", key);
    return n > 0 ? n : -1;
}

/* Model-specific cross checks on top of the table ranges and sj_params_check. */
static int check_model(const sj_params *p, char *err, size_t errlen)
{
    if (p->n_nodes == 1 || p->n_nodes == 2) {
        snprintf(err, errlen, "key 'n_nodes' = %d: need 0 (from dy) or at least 3", p->n_nodes);
        return 2;
    }
    if (p->n_nodes == 0 && p->H / p->dy > 1e8) {
        snprintf(err, errlen, "key 'dy' = %g: H / dy = %g nodes is too many", p->dy, p->H / p->dy);
        return 2;
    }
    sj_flowrule fr;
    sj_flowrule_from_params(p, &fr);
    double phi_i = sj_flowrule_phi_st(&fr, p->J_i, p->P_hat);
    if (!(phi_i > 0.0 && phi_i < 1.0)) {
        snprintf(err, errlen, "key 'J_i' = %g: initial phi_st(J_i, P_hat) = %g is not in (0, 1)",
                 p->J_i, phi_i);
        return 2;
    }
    return 0;
}

/* ---- HDF5 helpers ----------------------------------------------------------------------- */

/* Create the missing parent directories of path (like mkdir -p of its dirname); errors are left
 * to the file creation that follows, which reports them. */
static void make_parents(const char *path)
{
    char buf[SJ_STR_MAX];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        mkdir(buf, 0755);
        *p = '/';
    }
}

static int create_output(sj_h5 *f, const char *path)
{
    char err[512];
    make_parents(path);
    if (sj_h5_create(f, path, err, sizeof err) != 0) {
        fprintf(stderr, "shearjam: %s\n", err);
        return -1;
    }
    return 0;
}

static int write_root_attrs(sj_h5 *f, const sj_params *p, const char *cmdline)
{
    hid_t root = H5Gopen2(f->file, "/", H5P_DEFAULT);
    if (root < 0) return -1;
    int rc = sj_h5_attr_str(root, "source", "model");
    H5Gclose(root);
    return rc | sj_h5_write_params(f, p, cmdline);
}

static int write_profile_set(sj_h5 *f, const char *group, const sj_model *m, double *buf)
{
    int n = sj_model_nodes(m);
    hsize_t dims[1] = {(hsize_t)n};
    double *arr[SJ_PROFILE_NAMES];
    model_profiles_ordered(m, buf, arr);
    char path[512];
    int rc = 0;
    for (int k = 0; k < SJ_PROFILE_NAMES; k++) {
        snprintf(path, sizeof path, "%s/%s", group, mprof_name[k]);
        rc |= sj_h5_write_array(f, path, arr[k], 1, dims, mprof_unit[k]);
    }
    return rc;
}

/* ---- transient -------------------------------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Output strains after 0⁺: log-spaced from out_log_start (out_log_per_decade per decade), every
 * out_dgamma, and strain_end; sorted, duplicates within 1e-9 relative merged. Caller frees. */
static int output_strains(const sj_params *p, double **out)
{
    double end = p->strain_end;
    int cap = 16;
    for (double g = p->out_log_start; g <= end; g *= pow(10.0, 1.0 / p->out_log_per_decade)) cap++;
    cap += (int)fmin(1e7, floor(end / p->out_dgamma)) + 1;
    double *v = malloc((size_t)cap * sizeof *v);
    if (!v) return -1;
    int n = 0;
    for (int k = 0;; k++) {
        double g = p->out_log_start * pow(10.0, (double)k / p->out_log_per_decade);
        if (g > end || n >= cap - 1) break;
        v[n++] = g;
    }
    for (int k = 1; n < cap - 1; k++) {
        double g = k * p->out_dgamma;
        if (g > end * (1.0 + 1e-12)) break;
        v[n++] = g;
    }
    v[n++] = end;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    int u = 0;
    for (int k = 0; k < n; k++)
        if (u == 0 || v[k] > v[u - 1] * (1.0 + 1e-9)) v[u++] = v[k];
    *out = v;
    return u;
}

typedef struct series_set {
    sj_h5_series scalar[N_MOBS];
    sj_h5_series prof[SJ_PROFILE_NAMES];
} series_set;

static int append_output(series_set *ss, const sj_model *m, double *buf)
{
    sj_model_obs o;
    sj_model_observe(m, &o);
    long long steps;
    sj_model_stats(m, &steps, NULL, NULL, NULL);
    int rc = 0;
    for (int k = 0; k < N_MOBS; k++) {
        double v = model_scalar(&o, mobs_name[k]);
        rc |= sj_h5_series_append(&ss->scalar[k], steps, o.time, &v);
    }
    double *arr[SJ_PROFILE_NAMES];
    model_profiles_ordered(m, buf, arr);
    for (int k = 0; k < SJ_PROFILE_NAMES; k++)
        rc |= sj_h5_series_append(&ss->prof[k], steps, o.time, arr[k]);
    return rc;
}

static int run_transient(const sj_params *p, const char *cmdline)
{
    char err[512];
    sj_model_setup su;
    sj_model_setup_from_params(p, &su);
    sj_model *m = sj_model_create(&su, err, sizeof err);
    if (!m) {
        fprintf(stderr, "shearjam: %s\n", err);
        return 2;
    }
    double *strains = NULL;
    int nout = output_strains(p, &strains);
    int n = sj_model_nodes(m);
    double *buf = malloc((size_t)5 * (size_t)n * sizeof *buf);
    if (nout < 0 || !buf) {
        fprintf(stderr, "shearjam: model: out of memory\n");
        free(buf);
        free(strains);
        sj_model_free(&m);
        return 1;
    }
    double t0 = wall_seconds();
    sj_model_status st = sj_model_solve_instant(m);
    if (st != SJ_MODEL_OK) {
        fprintf(stderr, "shearjam: model: the 0+ pressure solve failed (reason %d)\n", (int)st);
        free(buf);
        free(strains);
        sj_model_free(&m);
        return 1;
    }
    sj_h5 f;
    if (create_output(&f, p->output) != 0) {
        free(buf);
        free(strains);
        sj_model_free(&m);
        return 1;
    }
    int rc = write_root_attrs(&f, p, cmdline);
    series_set ss;
    char path[256];
    for (int k = 0; k < N_MOBS; k++) {
        snprintf(path, sizeof path, "/observables/%s", mobs_name[k]);
        rc |= sj_h5_series_create(&f, path, 0, NULL, mobs_unit[k], &ss.scalar[k]);
    }
    hsize_t extra[1] = {(hsize_t)n};
    for (int k = 0; k < SJ_PROFILE_NAMES; k++) {
        snprintf(path, sizeof path, "/observables/profiles/%s", mprof_name[k]);
        rc |= sj_h5_series_create(&f, path, 1, extra, mprof_unit[k], &ss.prof[k]);
    }
    sj_model_obs o0;
    sj_model_observe(m, &o0);
    rc |= append_output(&ss, m, buf);
    for (int k = 0; k < nout && rc == 0; k++) {
        st = sj_model_advance(m, strains[k]);
        if (st != SJ_MODEL_OK) {
            fprintf(stderr, "shearjam: model: transient stopped at strain %g (reason %d)\n",
                    strains[k], (int)st);
            rc = 1;
            break;
        }
        rc |= append_output(&ss, m, buf);
    }
    double elapsed = wall_seconds() - t0;
    long long steps, rej, newton, cont;
    sj_model_stats(m, &steps, &rej, &newton, &cont);
    sj_model_obs o;
    sj_model_observe(m, &o);
    hid_t g = sj_h5_group(&f, "/observables");
    if (g >= 0) {
        sj_h5_attr_str(g, "source", "model");
        sj_h5_attr_double(g, "P_bottom_0plus", o0.P_bottom);
        sj_h5_attr_double(g, "P_ext", su.P_ext);
        sj_h5_attr_double(g, "P_rep", su.P_rep);
        sj_h5_attr_double(g, "gdot", sj_units_gdot(p->J_f, su.P_ext));
        sj_h5_attr_double(g, "phi_i", sj_model_mass(m) / su.H);
        sj_h5_attr_double(g, "phi_st_f", sj_model_phi_steady(m, p->J_f));
        sj_h5_attr_double(g, "M", sj_model_mass(m));
        sj_h5_attr_int(g, "n_nodes", n);
        sj_h5_attr_int(g, "steps_accepted", steps);
        sj_h5_attr_int(g, "steps_rejected", rej);
        sj_h5_attr_int(g, "newton_iterations", newton);
        sj_h5_attr_double(g, "wall_seconds", elapsed);
        H5Gclose(g);
    } else {
        rc = 1;
    }
    for (int k = 0; k < N_MOBS; k++) sj_h5_series_close(&ss.scalar[k]);
    for (int k = 0; k < SJ_PROFILE_NAMES; k++) sj_h5_series_close(&ss.prof[k]);
    sj_h5_close(&f);
    if (rc != 0 && st == SJ_MODEL_OK)
        fprintf(stderr, "shearjam: %s: HDF5 write failed\n", p->output);
    if (p->progress)
        fprintf(stderr, "model: H = %g, P_b(0+) = %.6g P_rep, strain %g in %lld steps (%lld "
                        "rejected, %lld Newton), %.3f s -> %s\n",
                su.H, o0.P_bottom / su.P_rep, o.strain, steps, rej, newton, elapsed, p->output);
    free(buf);
    free(strains);
    sj_model_free(&m);
    return rc ? 1 : 0;
}

/* ---- sweeps ----------------------------------------------------------------------------- */

static int run_sweep(const sj_params *p, const char *cmdline, int by_jf, const double *Hs, int nH,
                     const double *Jfs, int nJ)
{
    char err[512];
    sj_h5 f;
    if (create_output(&f, p->output) != 0) return 1;
    int rc = write_root_attrs(&f, p, cmdline), failed = 0;
    hid_t g = sj_h5_group(&f, "/sweep");
    if (g < 0) rc = 1;
    else {
        sj_h5_attr_str(g, "kind", by_jf ? "J_f" : "H");
        sj_h5_attr_str(g, "source", "model");
        sj_h5_attr_double(g, "P_hat", p->P_hat);
        sj_h5_attr_double(g, "J_i", p->J_i);
        if (!by_jf) sj_h5_attr_double(g, "J_f", p->J_f);
        sj_h5_attr_double(g, "gamma0", p->gamma0);
        H5Gclose(g);
    }
    hsize_t dH[1] = {(hsize_t)nH}, dJ[1] = {(hsize_t)nJ}, dHJ[2] = {(hsize_t)nH, (hsize_t)nJ};
    rc |= sj_h5_write_array(&f, "/sweep/H", Hs, 1, dH, "a");
    rc |= sj_h5_write_array(&f, "/sweep/J_f", Jfs, 1, dJ, "1");
    double *Pb = malloc((size_t)nH * (size_t)nJ * sizeof *Pb);
    double *Pcv = malloc((size_t)nJ * sizeof *Pcv);
    if (!Pb || !Pcv) {
        free(Pb);
        free(Pcv);
        sj_h5_close(&f);
        fprintf(stderr, "shearjam: model: out of memory\n");
        return 1;
    }
    static const char *branch[2] = {"frictional", "frictionless"};
    for (int b = 0; b < 2 && rc == 0; b++) {
        double t0 = wall_seconds();
        for (int iH = 0; iH < nH; iH++) {
            for (int iJ = 0; iJ < nJ; iJ++) {
                int k = iH * nJ + iJ;
                sj_params q = *p;
                q.H = Hs[iH];
                q.J_f = Jfs[iJ];
                q.frictionless = b;
                sj_model_setup su;
                sj_model_setup_from_params(&q, &su);
                sj_model *m = sj_model_create(&su, err, sizeof err);
                sj_model_status st = m ? sj_model_solve_instant(m) : SJ_MODEL_BAD_INPUT;
                Pb[k] = NAN;
                if (st != SJ_MODEL_OK) {
                    fprintf(stderr, "shearjam: model sweep: %s H = %g J_f = %g failed (%s)\n",
                            branch[b], Hs[iH], Jfs[iJ], m ? "no convergence" : err);
                    failed = 1;
                    sj_model_free(&m);
                    continue;
                }
                sj_model_obs o;
                sj_model_observe(m, &o);
                Pb[k] = o.P_bottom;
                int n = sj_model_nodes(m);
                double *buf = malloc((size_t)5 * (size_t)n * sizeof *buf);
                char path[256];
                snprintf(path, sizeof path, "/sweep/%s/%d", branch[b], k);
                if (!buf) rc = 1;
                else rc |= write_profile_set(&f, path, m, buf);
                hid_t gk = sj_h5_group(&f, path);
                if (gk >= 0) {
                    sj_h5_attr_double(gk, "H", Hs[iH]);
                    sj_h5_attr_double(gk, "J_f", Jfs[iJ]);
                    sj_h5_attr_double(gk, "P_bottom_0plus", o.P_bottom);
                    sj_h5_attr_int(gk, "n_nodes", n);
                    H5Gclose(gk);
                }
                free(buf);
                sj_model_free(&m);
            }
        }
        char path[256];
        snprintf(path, sizeof path, "/sweep/%s/P_bottom_0plus", branch[b]);
        rc |= sj_h5_write_array(&f, path, Pb, by_jf ? 2 : 1, by_jf ? dHJ : dH, "F_u/a");
        if (by_jf) {
            sj_flowrule fr;
            sj_flowrule_from_params(p, &fr);
            fr.frictionless = b;
            double P_ext = sj_units_P(p->P_hat, p->f_rep);
            double phi_i = sj_flowrule_phi_st(&fr, p->J_i, p->P_hat);
            /* sigma_v = eta0 gdot_f a = J_f P_ext */
            for (int iJ = 0; iJ < nJ; iJ++)
                Pcv[iJ] = sj_model_P_constant_volume(&fr, phi_i, Jfs[iJ] * P_ext,
                                                     sj_units_P_rep(p->f_rep), P_ext);
            snprintf(path, sizeof path, "/sweep/%s/P_constant_volume", branch[b]);
            rc |= sj_h5_write_array(&f, path, Pcv, 1, dJ, "F_u/a");
        }
        if (p->progress)
            fprintf(stderr, "model sweep: %s done (%d cases, %.2f s)\n", branch[b], nH * nJ,
                    wall_seconds() - t0);
    }
    sj_h5_close(&f);
    if (rc) fprintf(stderr, "shearjam: %s: HDF5 write failed\n", p->output);
    free(Pb);
    free(Pcv);
    return (rc || failed) ? 1 : 0;
}

/* ---- entry point ------------------------------------------------------------------------ */

int sj_model_main(int argc, char **argv)
{
    const char *cfg = NULL, *sweep = NULL;
    const char *sets[256];
    int nsets = 0;
    char err[768];
    if (!model_rows_ok()) return 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            printf("%s\n", usage);
            sj_params_help(stdout);
            return 0;
        } else if (strcmp(a, "--set") == 0 || strcmp(a, "--sweep") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "shearjam: model: option %s needs a value (%s)\n", a, usage);
                return 2;
            }
            if (a[2] == 's' && a[3] == 'e') {
                if (nsets == 256) {
                    fprintf(stderr, "shearjam: model: too many --set options\n");
                    return 2;
                }
                sets[nsets++] = argv[++i];
            } else {
                sweep = argv[++i];
            }
        } else if (strncmp(a, "--set=", 6) == 0) {
            if (nsets == 256) {
                fprintf(stderr, "shearjam: model: too many --set options\n");
                return 2;
            }
            sets[nsets++] = a + 6;
        } else if (strncmp(a, "--sweep=", 8) == 0) {
            sweep = a + 8;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "shearjam: model: unknown option '%s' (%s)\n", a, usage);
            return 2;
        } else if (!cfg) {
            cfg = a;
        } else {
            fprintf(stderr, "shearjam: model: unexpected argument '%s' (%s)\n", a, usage);
            return 2;
        }
    }
    if (!cfg) {
        fprintf(stderr, "shearjam: model: missing CONFIG.ini (%s)\n", usage);
        return 2;
    }
    int by_jf = 0;
    if (sweep) {
        if (strcmp(sweep, "H") == 0) by_jf = 0;
        else if (strcmp(sweep, "Jf") == 0 || strcmp(sweep, "J_f") == 0) by_jf = 1;
        else {
            fprintf(stderr, "shearjam: model: --sweep '%s': expected H or Jf\n", sweep);
            return 2;
        }
    }
    sj_params p;
    sj_params_defaults(&p);
    if (sj_params_load_ini(&p, cfg, err, sizeof err) != 0) {
        fprintf(stderr, "shearjam: %s\n", err);
        return 2;
    }
    for (int k = 0; k < nsets; k++)
        if (sj_params_set(&p, sets[k], err, sizeof err) != 0) {
            fprintf(stderr, "shearjam: %s\n", err);
            return 2;
        }
    /* model.flowrules: the fitted flow rules on top of CONFIG; --set still wins, so the sets are
     * applied again after the file */
    if (p.flowrules[0]) {
        char fr[SJ_STR_MAX];
        snprintf(fr, sizeof fr, "%s", p.flowrules);
        if (sj_params_load_ini(&p, fr, err, sizeof err) != 0) {
            fprintf(stderr, "shearjam: key 'flowrules': %s\n", err);
            return 2;
        }
        for (int k = 0; k < nsets; k++) sj_params_set(&p, sets[k], err, sizeof err);
        snprintf(p.flowrules, sizeof p.flowrules, "%s", fr);
    }
    if (sj_params_check(&p, err, sizeof err) != 0 || check_model(&p, err, sizeof err) != 0) {
        fprintf(stderr, "shearjam: %s: %s\n", cfg, err);
        return 2;
    }
    double Hs[SJ_MODEL_LIST_MAX], Jfs[SJ_MODEL_LIST_MAX];
    int nH = 1, nJ = 1;
    Hs[0] = p.H;
    Jfs[0] = p.J_f;
    if (sweep) {
        nH = parse_list(by_jf ? "sweep_H_J_f" : "sweep_H", by_jf ? p.sweep_H_J_f : p.sweep_H, Hs,
                        SJ_MODEL_LIST_MAX, err, sizeof err);
        if (nH > 0 && by_jf)
            nJ = parse_list("sweep_J_f", p.sweep_J_f, Jfs, SJ_MODEL_LIST_MAX, err, sizeof err);
        if (nH < 0 || nJ < 0) {
            fprintf(stderr, "shearjam: %s: %s\n", cfg, err);
            return 2;
        }
    }
    char cmdline[4096];
    size_t len = (size_t)snprintf(cmdline, sizeof cmdline, "shearjam");
    for (int i = 0; i < argc && len < sizeof cmdline; i++)
        len += (size_t)snprintf(cmdline + len, sizeof cmdline - len, " %s", argv[i]);
    if (!sweep) return run_transient(&p, cmdline);
    return run_sweep(&p, cmdline, by_jf, Hs, nH, Jfs, nJ);
}
