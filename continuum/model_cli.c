/* `shearjam model CONFIG.ini [--set key=value]... [--sweep H|Jf]`: parameter loading, checks,
 * the transient run and the 0⁺ sweeps, HDF5 output (layout in continuum/model.h). */
#include "continuum/model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "io/h5.h"
#include "io/store.h"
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

/* Every row the table marks as the model's has a value here (SJ_ERR_LIMIT: a build whose table
 * and model disagree). */
static int model_rows_ok(sj_status *st)
{
    sj_model_obs o = {0};
    for (int k = 0; k < N_MOBS; k++)
        if (isnan(model_scalar(&o, mobs_name[k])))
            return sj_fail(st, SJ_ERR_LIMIT, "model: observable '%s' (io/observables.h) has no "
                           "model value", mobs_name[k]);
    for (int k = 0; k < SJ_PROFILE_NAMES; k++)
        if (model_profile_slot(mprof_name[k]) < 0)
            return sj_fail(st, SJ_ERR_LIMIT, "model: profile '%s' (io/observables.h) has no model "
                           "value", mprof_name[k]);
    return SJ_OK;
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

/* Parse a comma-separated list of positive numbers ("25,50,100") into out[0..*n). Returns
 * SJ_OK, or SJ_ERR_INPUT with a message naming the key. */
static int parse_list(const char *key, const char *text, double *out, int max, int *n,
                      sj_status *st)
{
    *n = 0;
    const char *p = text;
    while (*p) {
        while (*p == ' ' || *p == '\t') p++;
        char *end = NULL;
        double v = strtod(p, &end);
        if (end == p || !isfinite(v) || !(v > 0.0))
            return sj_fail(st, SJ_ERR_INPUT, "key '%s' = '%s': entries must be positive numbers "
                           "separated by commas", key, text);
        if (*n == max) return sj_fail(st, SJ_ERR_INPUT, "key '%s': more than %d entries", key, max);
        out[(*n)++] = v;
        p = end;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == ',') p++;
        else if (*p)
            return sj_fail(st, SJ_ERR_INPUT, "key '%s' = '%s': unexpected '%c'", key, text, *p);
    }
    return *n > 0 ? SJ_OK : sj_fail(st, SJ_ERR_INPUT, "key '%s' is an empty list", key);
}

/* Model-specific cross checks on top of the table ranges and sj_params_check. */
static int check_model(const sj_params *p, sj_status *st)
{
    if (p->n_nodes == 1 || p->n_nodes == 2)
        return sj_fail(st, SJ_ERR_INPUT, "key 'n_nodes' = %d: need 0 (from dy) or at least 3",
                       p->n_nodes);
    if (p->n_nodes == 0 && p->H / p->dy > 1e8)
        return sj_fail(st, SJ_ERR_INPUT, "key 'dy' = %g: H / dy = %g nodes is too many", p->dy,
                       p->H / p->dy);
    sj_flowrule fr;
    sj_flowrule_from_params(p, &fr);
    double phi_i = sj_flowrule_phi_st(&fr, p->J_i, p->P_hat);
    if (!(phi_i > 0.0 && phi_i < 1.0))
        return sj_fail(st, SJ_ERR_INPUT, "key 'J_i' = %g: initial phi_st(J_i, P_hat) = %g is not "
                       "in (0, 1)", p->J_i, phi_i);
    return SJ_OK;
}

/* Why a model solve stopped (continuum/model.h sj_model_status), in words. */
static const char *model_reason(sj_model_status r)
{
    switch (r) {
    case SJ_MODEL_OK: return "converged";
    case SJ_MODEL_NEWTON_MAXIT: return "Newton did not converge (also after continuation)";
    case SJ_MODEL_NAN: return "non-finite residual or pressure";
    case SJ_MODEL_LAPACK: return "singular tridiagonal Jacobian (dgtsv)";
    case SJ_MODEL_STEP_TOO_SMALL: return "time step below its floor";
    case SJ_MODEL_BAD_INPUT: return "bad input";
    default: return "unknown";
    }
}

/* ---- output: the crash-safe run file of io/store.h ---------------------------------------- */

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

/* The output file through the same store as the DEM's (io/store.h): its static part gets the
 * root attributes and the parameter echo; the file appears, whole, at sj_store_finish_end. */
static int create_output(sj_store *sto, const sj_params *p, const char *cmdline, sj_status *st)
{
    make_parents(p->output);
    int rc = sj_store_create(sto, p->output, st);
    if (rc) return rc;
    sj_h5 *f = sj_store_static(sto);
    hid_t root = H5Gopen2(f->file, "/", H5P_DEFAULT);
    rc = root < 0 ? SJ_ERR_IO : sj_h5_attr_str(root, "source", "model");
    if (root >= 0) H5Gclose(root);
    if (rc) return sj_fail(st, rc, "%s: cannot write the root attributes", p->output);
    return sj_h5_write_params(f, p, cmdline, st);
}

/* Release the store. A model output is published once, whole, by sj_store_finish_end (which
 * removes the segment directory); after a failure before that no file is left: the empty
 * segment directory goes too. */
static void discard_output(sj_store *sto)
{
    char dir[sizeof sto->dir];
    snprintf(dir, sizeof dir, "%s", sto->dir);
    sj_store_free(sto);
    if (dir[0]) rmdir(dir);
}

static int write_profile_set(sj_h5 *f, const char *group, const sj_model *m, double *buf,
                             sj_status *st)
{
    int n = sj_model_nodes(m);
    hsize_t dims[1] = {(hsize_t)n};
    double *arr[SJ_PROFILE_NAMES];
    model_profiles_ordered(m, buf, arr);
    char path[512];
    int rc = SJ_OK;
    for (int k = 0; !rc && k < SJ_PROFILE_NAMES; k++) {
        snprintf(path, sizeof path, "%s/%s", group, mprof_name[k]);
        rc = sj_h5_write_array(f, path, arr[k], 1, dims, mprof_unit[k], st);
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
 * out_dgamma, and strain_end; sorted, duplicates within 1e-9 relative merged. *out (caller
 * frees) holds *n strains. */
static int output_strains(const sj_params *p, double **out, int *n_out, sj_status *st)
{
    double end = p->strain_end;
    int cap = 16;
    for (double g = p->out_log_start; g <= end; g *= pow(10.0, 1.0 / p->out_log_per_decade)) cap++;
    cap += (int)fmin(1e7, floor(end / p->out_dgamma)) + 1;
    double *v = malloc((size_t)cap * sizeof *v);
    if (!v) return sj_fail(st, SJ_ERR_NOMEM, "model: out of memory for %d output strains", cap);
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
    *n_out = u;
    return SJ_OK;
}

/* The store's series of the model's observables and profiles (table order). */
typedef struct series_set {
    int scalar[N_MOBS];
    int prof[SJ_PROFILE_NAMES];
} series_set;

static int register_series(sj_store *sto, series_set *ss, int n, sj_status *st)
{
    char path[256];
    int rc = SJ_OK;
    for (int k = 0; !rc && k < N_MOBS; k++) {
        snprintf(path, sizeof path, "/observables/%s", mobs_name[k]);
        rc = sj_store_series_add(sto, path, 0, NULL, mobs_unit[k], &ss->scalar[k], st);
    }
    hsize_t extra[1] = {(hsize_t)n};
    for (int k = 0; !rc && k < SJ_PROFILE_NAMES; k++) {
        snprintf(path, sizeof path, "/observables/profiles/%s", mprof_name[k]);
        rc = sj_store_series_add(sto, path, 1, extra, mprof_unit[k], &ss->prof[k], st);
    }
    return rc;
}

static int append_output(sj_store *sto, const series_set *ss, const sj_model *m, double *buf,
                         sj_status *st)
{
    sj_model_obs o;
    sj_model_observe(m, &o);
    long long steps;
    sj_model_stats(m, &steps, NULL, NULL, NULL);
    int rc = SJ_OK;
    for (int k = 0; !rc && k < N_MOBS; k++) {
        double v = model_scalar(&o, mobs_name[k]);
        rc = sj_store_append(sto, ss->scalar[k], steps, o.time, &v, st);
    }
    double *arr[SJ_PROFILE_NAMES];
    model_profiles_ordered(m, buf, arr);
    for (int k = 0; !rc && k < SJ_PROFILE_NAMES; k++)
        rc = sj_store_append(sto, ss->prof[k], steps, o.time, arr[k], st);
    return rc;
}

static int run_transient(const sj_params *p, const char *cmdline, sj_status *st)
{
    sj_model_setup su;
    sj_model_setup_from_params(p, &su);
    sj_model *m;
    int rc = sj_model_create(&m, &su, st);
    if (rc) return rc;
    double *strains = NULL, *buf = NULL;
    int nout = 0, n = sj_model_nodes(m);
    sj_store sto;
    memset(&sto, 0, sizeof sto);
    sto.stat.file = -1;
    if ((rc = output_strains(p, &strains, &nout, st))) goto out;
    if (!(buf = malloc((size_t)5 * (size_t)n * sizeof *buf))) {
        rc = sj_fail(st, SJ_ERR_NOMEM, "model: out of memory for the profiles of %d nodes", n);
        goto out;
    }
    double t0 = wall_seconds();
    sj_model_status why = sj_model_solve_instant(m);
    if (why != SJ_MODEL_OK) {
        rc = sj_fail(st, SJ_ERR_NUMERIC, "model: the 0+ pressure solve failed: %s (reason %d)",
                     model_reason(why), (int)why);
        goto out;
    }
    series_set ss;
    if ((rc = create_output(&sto, p, cmdline, st)) || (rc = register_series(&sto, &ss, n, st)))
        goto out;
    sj_model_obs o0;
    sj_model_observe(m, &o0);
    rc = append_output(&sto, &ss, m, buf, st);
    for (int k = 0; k < nout && !rc; k++) {
        why = sj_model_advance(m, strains[k]);
        if (why != SJ_MODEL_OK) {
            rc = sj_fail(st, SJ_ERR_NUMERIC, "model: transient stopped at strain %g: %s (reason "
                         "%d)", strains[k], model_reason(why), (int)why);
            break;
        }
        rc = append_output(&sto, &ss, m, buf, st);
    }
    if (rc) goto out;
    double elapsed = wall_seconds() - t0;
    long long steps, rej, newton, cont;
    sj_model_stats(m, &steps, &rej, &newton, &cont);
    sj_model_obs o;
    sj_model_observe(m, &o);
    sj_h5 f;
    if ((rc = sj_store_finish_begin(&sto, &f, st))) goto out;
    hid_t g = sj_h5_group(&f, "/observables");
    if (g >= 0) {
        sj_h5_attr_str(g, "source", "model");
        sj_h5_attr_double(g, "P_bottom_0plus", o0.P_bottom);
        sj_h5_attr_double(g, "P_ext", su.P_ext);
        sj_h5_attr_double(g, "P_rep", su.P_rep);
        sj_h5_attr_double(g, "gdot", sj_units_gdot(p->J_f, su.P_ext));
        sj_h5_attr_double(g, "phi_i", sj_model_mass(m) / su.H);
        sj_h5_attr_double(g, "phi_st_f", sj_model_phi_steady(m, p->J_f));
        /* the flow rules' pressure at J_f and the starting phi (inf: no flowing state there) */
        sj_h5_attr_double(g, "P_constant_volume",
                          sj_model_P_constant_volume(&su.fr, sj_model_mass(m) / su.H,
                                                     p->J_f * su.P_ext, su.P_rep, su.P_ext));
        sj_h5_attr_double(g, "M", sj_model_mass(m));
        sj_h5_attr_int(g, "n_nodes", n);
        sj_h5_attr_int(g, "steps_accepted", steps);
        sj_h5_attr_int(g, "steps_rejected", rej);
        sj_h5_attr_int(g, "newton_iterations", newton);
        sj_h5_attr_double(g, "wall_seconds", elapsed);
        H5Gclose(g);
    } else {
        rc = sj_fail(st, SJ_ERR_IO, "%s: cannot write /observables", p->output);
    }
    int rc2 = sj_store_finish_end(&sto, &f, st);
    if (!rc) rc = rc2;
    if (!rc && p->progress)
        fprintf(stderr, "model: H = %g, P_b(0+) = %.6g P_rep, strain %g in %lld steps (%lld "
                        "rejected, %lld Newton), %.3f s -> %s\n",
                su.H, o0.P_bottom / su.P_rep, o.strain, steps, rej, newton, elapsed, p->output);
out:
    discard_output(&sto);
    free(buf);
    free(strains);
    sj_model_free(&m);
    return rc;
}

/* ---- sweeps ----------------------------------------------------------------------------- */

/* One 0⁺ solve of the sweep: H, J_f, branch of q; its profiles and attributes in group path
 * of f, *Pb its P_bottom(0⁺) (NAN if the solve failed: then SJ_ERR_NUMERIC in st). */
static int sweep_case(sj_h5 *f, const sj_params *q, const char *path, double *Pb, sj_status *st)
{
    sj_model_setup su;
    sj_model_setup_from_params(q, &su);
    sj_model *m;
    *Pb = NAN;
    int rc = sj_model_create(&m, &su, st);
    if (rc) return rc;
    sj_model_status why = sj_model_solve_instant(m);
    if (why != SJ_MODEL_OK) {
        sj_model_free(&m);
        return sj_fail(st, SJ_ERR_NUMERIC, "model sweep: %s H = %g J_f = %g failed: %s",
                       q->frictionless ? "frictionless" : "frictional", q->H, q->J_f,
                       model_reason(why));
    }
    sj_model_obs o;
    sj_model_observe(m, &o);
    *Pb = o.P_bottom;
    int n = sj_model_nodes(m);
    double *buf = malloc((size_t)5 * (size_t)n * sizeof *buf);
    rc = buf ? write_profile_set(f, path, m, buf, st)
             : sj_fail(st, SJ_ERR_NOMEM, "model: out of memory for %d nodes", n);
    hid_t gk = rc ? -1 : sj_h5_group(f, path);
    if (!rc && gk < 0) rc = sj_fail(st, SJ_ERR_IO, "%s: cannot create %s", f->path, path);
    if (gk >= 0) {
        sj_h5_attr_double(gk, "H", q->H);
        sj_h5_attr_double(gk, "J_f", q->J_f);
        sj_h5_attr_double(gk, "P_bottom_0plus", o.P_bottom);
        sj_h5_attr_int(gk, "n_nodes", n);
        H5Gclose(gk);
    }
    free(buf);
    sj_model_free(&m);
    return rc;
}

static int run_sweep(const sj_params *p, const char *cmdline, int by_jf, const double *Hs, int nH,
                     const double *Jfs, int nJ, sj_status *st)
{
    sj_store sto;
    memset(&sto, 0, sizeof sto);
    sto.stat.file = -1;
    double *Pb = malloc((size_t)nH * (size_t)nJ * sizeof *Pb);
    double *Pcv = malloc((size_t)nJ * sizeof *Pcv);
    int rc = !Pb || !Pcv ? sj_fail(st, SJ_ERR_NOMEM, "model: out of memory for the sweep") : SJ_OK;
    if (!rc) rc = create_output(&sto, p, cmdline, st);
    sj_h5 *f = sj_store_static(&sto);
    hid_t g = rc ? -1 : sj_h5_group(f, "/sweep");
    if (!rc && g < 0) rc = sj_fail(st, SJ_ERR_IO, "%s: cannot create /sweep", p->output);
    if (g >= 0) {
        sj_h5_attr_str(g, "kind", by_jf ? "J_f" : "H");
        sj_h5_attr_str(g, "source", "model");
        sj_h5_attr_double(g, "P_hat", p->P_hat);
        sj_h5_attr_double(g, "J_i", p->J_i);
        if (!by_jf) sj_h5_attr_double(g, "J_f", p->J_f);
        sj_h5_attr_double(g, "gamma0", p->gamma0);
        H5Gclose(g);
    }
    hsize_t dH[1] = {(hsize_t)nH}, dJ[1] = {(hsize_t)nJ}, dHJ[2] = {(hsize_t)nH, (hsize_t)nJ};
    if (!rc) rc = sj_h5_write_array(f, "/sweep/H", Hs, 1, dH, "a", st);
    if (!rc) rc = sj_h5_write_array(f, "/sweep/J_f", Jfs, 1, dJ, "1", st);
    /* a case that does not converge is reported, its P_bottom left NaN, the others still run;
     * the command then fails with the first such case */
    sj_status failed = SJ_STATUS_INIT;
    static const char *branch[2] = {"frictional", "frictionless"};
    for (int b = 0; b < 2 && !rc; b++) {
        double t0 = wall_seconds();
        for (int iH = 0; iH < nH && !rc; iH++)
            for (int iJ = 0; iJ < nJ && !rc; iJ++) {
                int k = iH * nJ + iJ;
                sj_params q = *p;
                q.H = Hs[iH];
                q.J_f = Jfs[iJ];
                q.frictionless = b;
                char path[256];
                snprintf(path, sizeof path, "/sweep/%s/%d", branch[b], k);
                sj_status one = SJ_STATUS_INIT;
                int r = sweep_case(f, &q, path, &Pb[k], &one);
                if (r == SJ_ERR_NUMERIC) {
                    fprintf(stderr, "shearjam: %s\n", one.msg);
                    if (!failed.code) failed = one;
                } else if (r) {
                    *st = one;
                    rc = r;
                }
            }
        char path[256];
        snprintf(path, sizeof path, "/sweep/%s/P_bottom_0plus", branch[b]);
        if (!rc) rc = sj_h5_write_array(f, path, Pb, by_jf ? 2 : 1, by_jf ? dHJ : dH, "F_u/a", st);
        if (!rc && by_jf) {
            sj_model_setup su;
            sj_model_setup_from_params(p, &su);
            su.fr.frictionless = b;
            double phi_i = sj_model_phi_start(&su); /* where every case's layer starts */
            /* sigma_v = eta0 gdot_f a = J_f P_ext */
            for (int iJ = 0; iJ < nJ; iJ++)
                Pcv[iJ] = sj_model_P_constant_volume(&su.fr, phi_i, Jfs[iJ] * su.P_ext, su.P_rep,
                                                     su.P_ext);
            snprintf(path, sizeof path, "/sweep/%s/P_constant_volume", branch[b]);
            rc = sj_h5_write_array(f, path, Pcv, 1, dJ, "F_u/a", st);
        }
        if (p->progress)
            fprintf(stderr, "model sweep: %s done (%d cases, %.2f s)\n", branch[b], nH * nJ,
                    wall_seconds() - t0);
    }
    if (!rc) { /* the file, with the failed cases' NaN: what did converge is kept */
        sj_h5 out;
        rc = sj_store_finish_begin(&sto, &out, st);
        if (!rc) rc = sj_store_finish_end(&sto, &out, st);
    }
    if (!rc && failed.code) {
        *st = failed;
        rc = failed.code;
    }
    discard_output(&sto);
    free(Pb);
    free(Pcv);
    return rc;
}

/* ---- entry point ------------------------------------------------------------------------ */

/* The command with its status: arguments, parameters, checks, then the run or the sweep. */
static int model_command(int argc, char **argv, sj_status *st)
{
    const char *cfg = NULL, *sweep = NULL;
    const char *sets[256];
    int nsets = 0;
    int rc = model_rows_ok(st);
    if (rc) return rc;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            printf("%s\n", usage);
            sj_params_help(stdout);
            return SJ_STOPPED;
        } else if (strcmp(a, "--set") == 0 || strcmp(a, "--sweep") == 0) {
            if (i + 1 >= argc)
                return sj_fail(st, SJ_ERR_INPUT, "model: option %s needs a value (%s)", a, usage);
            if (a[2] == 's' && a[3] == 'e') {
                if (nsets == 256) return sj_fail(st, SJ_ERR_INPUT, "model: too many --set options");
                sets[nsets++] = argv[++i];
            } else {
                sweep = argv[++i];
            }
        } else if (strncmp(a, "--set=", 6) == 0) {
            if (nsets == 256) return sj_fail(st, SJ_ERR_INPUT, "model: too many --set options");
            sets[nsets++] = a + 6;
        } else if (strncmp(a, "--sweep=", 8) == 0) {
            sweep = a + 8;
        } else if (a[0] == '-' && a[1] != '\0') {
            return sj_fail(st, SJ_ERR_INPUT, "model: unknown option '%s' (%s)", a, usage);
        } else if (!cfg) {
            cfg = a;
        } else {
            return sj_fail(st, SJ_ERR_INPUT, "model: unexpected argument '%s' (%s)", a, usage);
        }
    }
    if (!cfg) return sj_fail(st, SJ_ERR_INPUT, "model: missing CONFIG.ini (%s)", usage);
    int by_jf = 0;
    if (sweep) {
        if (strcmp(sweep, "H") == 0) by_jf = 0;
        else if (strcmp(sweep, "Jf") == 0 || strcmp(sweep, "J_f") == 0) by_jf = 1;
        else return sj_fail(st, SJ_ERR_INPUT, "model: --sweep '%s': expected H or Jf", sweep);
    }
    sj_params p;
    sj_params_defaults(&p);
    rc = sj_params_load_ini(&p, cfg, st);
    for (int k = 0; !rc && k < nsets; k++) rc = sj_params_set(&p, sets[k], st);
    if (rc) return rc;
    /* model.flowrules: the fitted flow rules on top of CONFIG; --set still wins, so the sets are
     * applied again after the file */
    if (p.flowrules[0]) {
        char fr[SJ_STR_MAX];
        snprintf(fr, sizeof fr, "%s", p.flowrules);
        if ((rc = sj_params_load_ini(&p, fr, st))) return sj_status_wrap(st, rc, "key 'flowrules'");
        for (int k = 0; k < nsets; k++) sj_params_set(&p, sets[k], NULL);
        snprintf(p.flowrules, sizeof p.flowrules, "%s", fr);
    }
    if ((rc = sj_params_check(&p, st)) || (rc = check_model(&p, st)))
        return sj_status_wrap(st, rc, "%s", cfg);
    double Hs[SJ_MODEL_LIST_MAX], Jfs[SJ_MODEL_LIST_MAX];
    int nH = 1, nJ = 1;
    Hs[0] = p.H;
    Jfs[0] = p.J_f;
    if (sweep) {
        rc = parse_list(by_jf ? "sweep_H_J_f" : "sweep_H", by_jf ? p.sweep_H_J_f : p.sweep_H, Hs,
                        SJ_MODEL_LIST_MAX, &nH, st);
        if (!rc && by_jf) rc = parse_list("sweep_J_f", p.sweep_J_f, Jfs, SJ_MODEL_LIST_MAX, &nJ, st);
        if (rc) return sj_status_wrap(st, rc, "%s", cfg);
    }
    char cmdline[4096];
    size_t len = (size_t)snprintf(cmdline, sizeof cmdline, "shearjam");
    for (int i = 0; i < argc && len < sizeof cmdline; i++)
        len += (size_t)snprintf(cmdline + len, sizeof cmdline - len, " %s", argv[i]);
    if (!sweep) return run_transient(&p, cmdline, st);
    return run_sweep(&p, cmdline, by_jf, Hs, nH, Jfs, nJ, st);
}

int sj_model_main(int argc, char **argv)
{
    sj_status st = SJ_STATUS_INIT;
    int rc = model_command(argc, argv, &st);
    if (rc == SJ_STOPPED) return 0; /* --help */
    if (rc) sj_status_print(stderr, &st);
    return sj_exit_status(rc);
}
