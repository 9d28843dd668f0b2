/* Benchmark report (see harness/report.h). */
#include "harness/report.h"

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/h5.h"

#define COLNAME 32
#define LABEL 64
#define STATUS 16

struct sj_report {
    char bench[LABEL];
    int ncols, nrows, cap;
    char (*cols)[COLNAME];
    char (*labels)[LABEL];
    char (*status)[STATUS];
    double *vals; /* nrows x ncols */
    sj_machine m;
};

static void copy_str(char *dst, size_t len, const char *src)
{
    snprintf(dst, len, "%s", src ? src : "");
}

static void cpu_model(char *buf, size_t len)
{
    copy_str(buf, len, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "model name", 10) != 0) continue;
        const char *v = strchr(line, ':');
        if (!v) continue;
        v++;
        while (*v == ' ' || *v == '\t') v++;
        copy_str(buf, len, v);
        buf[strcspn(buf, "\n")] = '\0';
        break;
    }
    fclose(f);
}

void sj_report_machine(sj_machine *m)
{
    memset(m, 0, sizeof *m);
    sj_prov_host(m->host, sizeof m->host);
    cpu_model(m->cpu, sizeof m->cpu);
    copy_str(m->compiler, sizeof m->compiler, sj_prov_compiler());
    copy_str(m->flags, sizeof m->flags, sj_prov_flags());
    copy_str(m->git, sizeof m->git, sj_prov_git());
    sj_prov_date(m->date, sizeof m->date);
    long nc = sysconf(_SC_NPROCESSORS_ONLN);
    m->ncpu = nc > 0 ? (int)nc : 0;
    m->threads = omp_get_max_threads();
}

sj_report *sj_report_new(const char *bench, int ncols, const char *const *cols)
{
    if (!bench || ncols < 0 || (ncols > 0 && !cols)) return NULL;
    sj_report *r = calloc(1, sizeof *r);
    if (!r) return NULL;
    copy_str(r->bench, sizeof r->bench, bench);
    r->ncols = ncols;
    r->cols = calloc((size_t)(ncols > 0 ? ncols : 1), sizeof *r->cols);
    if (!r->cols) {
        free(r);
        return NULL;
    }
    for (int c = 0; c < ncols; c++) copy_str(r->cols[c], COLNAME, cols[c]);
    sj_report_machine(&r->m);
    return r;
}

void sj_report_free(sj_report **r)
{
    if (!r || !*r) return;
    free((*r)->cols);
    free((*r)->labels);
    free((*r)->status);
    free((*r)->vals);
    free(*r);
    *r = NULL;
}

int sj_report_row(sj_report *r, const char *label, const double *vals, const char *status,
                  sj_status *st)
{
    if (!r || (r->ncols > 0 && !vals))
        return sj_fail(st, SJ_ERR_INPUT, "report row '%s': no report or no values", label);
    if (r->nrows == r->cap) {
        int cap = r->cap ? 2 * r->cap : 16;
        void *l = realloc(r->labels, (size_t)cap * sizeof *r->labels);
        if (l) r->labels = l;
        void *s = realloc(r->status, (size_t)cap * sizeof *r->status);
        if (s) r->status = s;
        void *v = realloc(r->vals, (size_t)cap * (size_t)(r->ncols > 0 ? r->ncols : 1) *
                                       sizeof *r->vals);
        if (v) r->vals = v;
        if (!l || !s || !v) return sj_fail(st, SJ_ERR_NOMEM, "report: out of memory for %d rows",
                                           cap);
        r->cap = cap;
    }
    copy_str(r->labels[r->nrows], LABEL, label);
    copy_str(r->status[r->nrows], STATUS, status);
    for (int c = 0; c < r->ncols; c++) r->vals[(size_t)r->nrows * r->ncols + c] = vals[c];
    r->nrows++;
    return SJ_OK;
}

void sj_report_print(const sj_report *r, FILE *f)
{
    const sj_machine *m = &r->m;
    fprintf(f, "== %s  [%s | %s | %d cpu, %d threads | %s %s | git %s | %s]\n", r->bench,
            m->host, m->cpu, m->ncpu, m->threads, m->compiler, m->flags, m->git, m->date);
    fprintf(f, "%-28s", "case");
    for (int c = 0; c < r->ncols; c++) fprintf(f, " %13s", r->cols[c]);
    fprintf(f, "  status\n");
    for (int i = 0; i < r->nrows; i++) {
        fprintf(f, "%-28s", r->labels[i]);
        for (int c = 0; c < r->ncols; c++)
            fprintf(f, " %13.5g", r->vals[(size_t)i * r->ncols + c]);
        fprintf(f, "  %s\n", r->status[i]);
    }
}

static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\') fprintf(f, "\\%c", *p);
        else if (*p < 0x20) fprintf(f, "\\u%04x", *p);
        else fputc(*p, f);
    }
    fputc('"', f);
}

static void json_kv_str(FILE *f, const char *k, const char *v)
{
    fputc(',', f);
    json_str(f, k);
    fputc(':', f);
    json_str(f, v);
}

int sj_report_append_json(const sj_report *r, const char *path, sj_status *st)
{
    if (!r || !path) return sj_fail(st, SJ_ERR_INPUT, "report: no report or no path");
    FILE *f = fopen(path, "a");
    if (!f) return sj_fail(st, SJ_ERR_IO, "%s: cannot append (%s)", path, strerror(errno));
    const sj_machine *m = &r->m;
    for (int i = 0; i < r->nrows; i++) {
        fputs("{\"bench\":", f);
        json_str(f, r->bench);
        json_kv_str(f, "label", r->labels[i]);
        json_kv_str(f, "status", r->status[i]);
        fputs(",\"values\":{", f);
        for (int c = 0; c < r->ncols; c++) {
            double v = r->vals[(size_t)i * r->ncols + c];
            if (c) fputc(',', f);
            json_str(f, r->cols[c]);
            if (isfinite(v)) fprintf(f, ":%.9g", v);
            else fputs(":null", f);
        }
        fputc('}', f);
        json_kv_str(f, "host", m->host);
        json_kv_str(f, "cpu", m->cpu);
        fprintf(f, ",\"ncpu\":%d,\"threads\":%d", m->ncpu, m->threads);
        json_kv_str(f, "compiler", m->compiler);
        json_kv_str(f, "flags", m->flags);
        json_kv_str(f, "git", m->git);
        json_kv_str(f, "date", m->date);
        fputs("}\n", f);
    }
    return fclose(f) == 0 ? 0 : -1;
}
