/*
 * Compiled inner loops of the fast planner (drakegrasp/planning/fast.py).
 *
 * Each function does what a numpy function of fast.py does, on the same arrays and with the
 * same floating-point operations in the same order, so that the two give identical results:
 *
 *   fill_tables    <-> build_pair_tables (the side-stretch tables, flat and packed)
 *   steps_1_2      <-> _steps_1_and_2  (the 26 motions of steps 1 and 2 on candidate words)
 *   step3_mark     <-> _Step3.valid    (step 3 of each table entry a candidate uses; entries
 *                                       whose test points fall in the raster's band are left,
 *                                       with their test points, to the exact polygon test in
 *                                       Python)
 *   step3_collect  <-> _step_3         (candidates whose three sides pass, as rows and keys),
 *                      and optionally vectorized.step4_rows (Ceva's test and the normals'
 *                      positive span) on them
 *   metrics3       <-> vectorized.grasp_metrics (lambda_mean and area, three fingers)
 *
 * Arrays are passed as C-contiguous buffers; their sizes are checked against the counts
 * given. Build with -ffp-contract=off so that no multiply-add is fused.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

/* Columns of the per-combination table (kernel.py: COMBINATION_FIELDS). */
enum {
    F_UNIT_END, F_N_WORDS, F_N_B, F_N_C, F_OFF_AB, F_OFF_BC, F_OFF_AC, F_ROW_BC, F_ROW_AC,
    F_FIRST, F_STRIDE_A, F_STRIDE_B, F_STRIDE_C, F_ROLE_A, F_ROLE_B, F_ROLE_C,
    F_START_A, F_START_B, F_START_C, N_FIELDS
};

/* Step 3 states of a table entry (fast.py: _Step3). */
enum { S_UNKNOWN = 0, S_VALID = 1, S_INVALID = 2, S_PENDING = 3 };
/* Raster cell states (grasp_points.py: ContainmentRaster). */
enum { R_OUTSIDE = 0, R_INSIDE = 1, R_UNKNOWN = 2 };

/* Step 1's planes 3 u_x + u_y: first end -dg, +dg; second end -dg, +dg. */
static const int STEP1[4] = {1, 7, 3, 5};

/* Step 2's twenty joint motions (u_a, u_b, u_c as 0, 1, 2 for -1, 0, +1) as the planes of the
 * sides AB, BC and AC; filled at import in the order of itertools.product. */
static int JOINT_AB[20], JOINT_BC[20], JOINT_AC[20];

static void init_joint(void) {
    int m = 0;
    for (int ua = 0; ua < 3; ua++)
        for (int ub = 0; ub < 3; ub++)
            for (int uc = 0; uc < 3; uc++) {
                int moved = (ua != 1) + (ub != 1) + (uc != 1);
                if (moved < 2)
                    continue;
                JOINT_AB[m] = 3 * ua + ub;
                JOINT_BC[m] = 3 * ub + uc;
                JOINT_AC[m] = 3 * ua + uc;
                m++;
            }
}

static int check_size(const Py_buffer *b, Py_ssize_t count, Py_ssize_t item, const char *name) {
    if (b->len < count * item) {
        PyErr_Format(PyExc_ValueError, "%s: buffer of %zd bytes, %zd needed", name, b->len, count * item);
        return -1;
    }
    return 0;
}

/* Release every buffer of a call (all were filled by PyArg_ParseTuple). */
#define RELEASE(...)                                                                  \
    do {                                                                              \
        Py_buffer *all_[] = {__VA_ARGS__};                                            \
        for (size_t i_ = 0; i_ < sizeof all_ / sizeof all_[0]; i_++)                  \
            PyBuffer_Release(all_[i_]);                                               \
    } while (0)

/* The units of step 3's functions: combination k, row (a, b), word w and candidate bits. */
static int check_units(const Py_buffer *k, const Py_buffer *a, const Py_buffer *b, const Py_buffer *w,
                       const Py_buffer *bits, Py_ssize_t n) {
    return check_size(k, n, 8, "k") || check_size(a, n, 8, "a") || check_size(b, n, 8, "b")
           || check_size(w, n, 8, "w") || check_size(bits, n, 8, "bits");
}

/* The table entries of unit (k, a, b): side AB's, and the first of BC's and AC's rows (their
 * entry for point c of C is base + c). NULL, with an exception set, for a bad k. */
static const int64_t *unit_entries(const int64_t *comb, Py_ssize_t n_comb, int64_t k, int64_t a, int64_t b,
                                   int64_t *e_ab, int64_t *base_bc, int64_t *base_ac) {
    if (k < 0 || k >= n_comb) {
        PyErr_SetString(PyExc_ValueError, "combination index out of range");
        return NULL;
    }
    const int64_t *c = comb + k * N_FIELDS;
    *e_ab = c[F_OFF_AB] + a * c[F_N_B] + b;
    *base_bc = c[F_OFF_BC] + b * c[F_N_C];
    *base_ac = c[F_OFF_AC] + a * c[F_N_C];
    return c;
}

/* First combination whose units end after unit u. */
static Py_ssize_t combination_of(const int64_t *comb, Py_ssize_t n_comb, int64_t u) {
    Py_ssize_t lo = 0, hi = n_comb;
    while (lo < hi) {
        Py_ssize_t mid = (lo + hi) / 2;
        if (comb[mid * N_FIELDS + F_UNIT_END] <= u)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Columns of the pair table of fill_tables (kernel.py: PAIR_FIELDS). */
enum { P_START_X, P_N_X, P_START_Y, P_N_Y, P_OFFSET, P_ROW0, P_BOTH_SIGNS, N_PAIR_FIELDS };

static double length(double px, double py, double qx, double qy) { /* vectorized.lengths_xy */
    double dx = px - qx, dy = py - qy;
    return sqrt(dx * dx + dy * dy);
}

static PyObject *fill_tables(PyObject *self, PyObject *args) {
    Py_ssize_t n_pairs, n_points, n_entries, n_packed, words, negative;
    double tol;
    Py_buffer pairs_b, mot_b, sp_b, sn_b, pp_b, pn_b;
    if (!PyArg_ParseTuple(args, "y*ny*ndnw*w*nw*w*nn", &pairs_b, &n_pairs, &mot_b, &n_points, &tol, &negative, &sp_b,
                          &sn_b, &n_entries, &pp_b, &pn_b, &n_packed, &words))
        return NULL;
    PyObject *result = NULL;
    if (check_size(&pairs_b, n_pairs * N_PAIR_FIELDS, 8, "pairs") || check_size(&mot_b, 6 * n_points, 8, "motions")
        || check_size(&sp_b, 9 * n_entries, 1, "stretch")
        || (negative && check_size(&sn_b, 9 * n_entries, 1, "stretch_negative"))
        || check_size(&pp_b, 9 * n_packed, 8, "packed")
        || (negative && check_size(&pn_b, 9 * n_packed, 8, "packed_negative")))
        goto done;
    {
        const int64_t *pairs = pairs_b.buf;
        const double *mx = mot_b.buf, *my = (const double *)mot_b.buf + 3 * n_points; /* [motion][point] */
        uint8_t *sp = sp_b.buf, *sn = sn_b.buf;
        uint64_t *pp = pp_b.buf, *pn = pn_b.buf;
        for (Py_ssize_t p = 0; p < n_pairs; p++) {
            const int64_t *q = pairs + p * N_PAIR_FIELDS;
            int64_t x0 = q[P_START_X], n_x = q[P_N_X], y0 = q[P_START_Y], n_y = q[P_N_Y], o = q[P_OFFSET];
            int64_t row0 = q[P_ROW0];
            int both = negative && q[P_BOTH_SIGNS];
            if (x0 < 0 || y0 < 0 || x0 + n_x > n_points || y0 + n_y > n_points || o < 0 || o + n_x * n_y > n_entries
                || (row0 >= 0 && ((row0 + n_x) * words > n_packed || n_y > 64 * words))) {
                PyErr_SetString(PyExc_ValueError, "pair out of range");
                goto done;
            }
            for (int64_t i = 0; i < n_x; i++) {
                int64_t x = x0 + i;
                for (int64_t j = 0; j < n_y; j++) {
                    int64_t y = y0 + j, e = o + i * n_y + j;
                    double base = length(mx[n_points + x], my[n_points + x], mx[n_points + y], my[n_points + y]);
                    for (int ux = 0; ux < 3; ux++)
                        for (int uy = 0; uy < 3; uy++) {
                            int plane = 3 * ux + uy;
                            if (plane == 4)
                                continue;
                            double change = length(mx[ux * n_points + x], my[ux * n_points + x],
                                                   mx[uy * n_points + y], my[uy * n_points + y]) - base;
                            uint8_t up = change > tol, down = change < -tol;
                            sp[plane * n_entries + e] = up;
                            if (both)
                                sn[plane * n_entries + e] = down;
                            if (row0 >= 0) {
                                int64_t word = plane * n_packed + (row0 + i) * words + j / 64;
                                uint64_t bit = (uint64_t)1 << (j % 64);
                                if (up)
                                    pp[word] |= bit;
                                if (both && down)
                                    pn[word] |= bit;
                            }
                        }
                }
            }
        }
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    RELEASE(&pairs_b, &mot_b, &sp_b, &sn_b, &pp_b, &pn_b);
    return result;
}

static PyObject *steps_1_2(PyObject *self, PyObject *args) {
    Py_ssize_t lo, hi, n_comb, n_entries, n_packed, words;
    Py_buffer comb_b, stretch_b, packed_b, ok_b, oa_b, ob_b, ow_b, obits_b;
    if (!PyArg_ParseTuple(args, "nny*ny*ny*nnw*w*w*w*w*", &lo, &hi, &comb_b, &n_comb, &stretch_b, &n_entries,
                          &packed_b, &n_packed, &words, &ok_b, &oa_b, &ob_b, &ow_b, &obits_b))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t n = hi - lo;
    if (check_size(&comb_b, n_comb * N_FIELDS, 8, "comb") || check_size(&stretch_b, 9 * n_entries, 1, "stretch")
        || check_size(&packed_b, 9 * n_packed, 8, "packed") || check_size(&ok_b, n, 8, "out_k")
        || check_size(&oa_b, n, 8, "out_a") || check_size(&ob_b, n, 8, "out_b") || check_size(&ow_b, n, 8, "out_w")
        || check_size(&obits_b, n, 8, "out_bits"))
        goto done;
    {
        const int64_t *comb = comb_b.buf;
        const uint8_t *stretch = stretch_b.buf;
        const uint64_t *packed = packed_b.buf;
        int64_t *out_k = ok_b.buf, *out_a = oa_b.buf, *out_b = ob_b.buf, *out_w = ow_b.buf;
        uint64_t *out_bits = obits_b.buf;
        Py_ssize_t n_out = 0, k = combination_of(comb, n_comb, lo);
        long long passed1 = 0, passed2 = 0;
        for (int64_t u = lo; u < hi; u++) {
            while (k < n_comb && comb[k * N_FIELDS + F_UNIT_END] <= u)
                k++;
            if (k >= n_comb) {
                PyErr_SetString(PyExc_ValueError, "unit past the last combination");
                goto done;
            }
            const int64_t *c = comb + k * N_FIELDS;
            int64_t start = k ? comb[(k - 1) * N_FIELDS + F_UNIT_END] : 0;
            int64_t row = (u - start) / c[F_N_WORDS], w = (u - start) % c[F_N_WORDS];
            int64_t a = row / c[F_N_B], b = row % c[F_N_B];
            int64_t e_ab = c[F_OFF_AB] + row;
            int64_t i_bc = (c[F_ROW_BC] + b) * words + w, i_ac = (c[F_ROW_AC] + a) * words + w;
            if (e_ab < 0 || e_ab >= n_entries || i_bc < 0 || i_bc >= n_packed || i_ac < 0 || i_ac >= n_packed) {
                PyErr_SetString(PyExc_ValueError, "table index out of range");
                goto done;
            }
            uint64_t ab[9], bc[9], ac[9];
            for (int s = 0; s < 4; s++) {
                int p = STEP1[s];
                ab[p] = stretch[p * n_entries + e_ab] ? ~(uint64_t)0 : 0;
                bc[p] = packed[p * n_packed + i_bc];
                ac[p] = packed[p * n_packed + i_ac];
            }
            /* each finger moved either way stretches one of its two sides; the packed planes'
             * bits past C's last point are 0, so C's clause clears them */
            uint64_t bits = (ab[1] | ac[1]) & (ab[7] | ac[7]) & (ab[3] | bc[1]) & (ab[5] | bc[7])
                            & (bc[3] | ac[3]) & (bc[5] | ac[5]);
            if (!bits)
                continue;
            passed1 += __builtin_popcountll(bits);
            for (int p = 0; p < 9; p += 2) { /* the diagonal planes 0, 2, 6, 8 (and 4, never set) */
                ab[p] = stretch[p * n_entries + e_ab] ? ~(uint64_t)0 : 0;
                bc[p] = packed[p * n_packed + i_bc];
                ac[p] = packed[p * n_packed + i_ac];
            }
            for (int m = 0; m < 20 && bits; m++)
                bits &= ab[JOINT_AB[m]] | bc[JOINT_BC[m]] | ac[JOINT_AC[m]];
            if (!bits)
                continue;
            passed2 += __builtin_popcountll(bits);
            out_k[n_out] = k;
            out_a[n_out] = a;
            out_b[n_out] = b;
            out_w[n_out] = w;
            out_bits[n_out] = bits;
            n_out++;
        }
        result = Py_BuildValue("nLL", n_out, passed1, passed2);
    }
done:
    RELEASE(&comb_b, &stretch_b, &packed_b, &ok_b, &oa_b, &ob_b, &ow_b, &obits_b);
    return result;
}

/* Cell state of a point, as ContainmentRaster.lookup_xy computes it. */
static int raster_state(const uint8_t *grid, Py_ssize_t rows, Py_ssize_t cols, double ox, double oy, double cell,
                        double x, double y) {
    double col = floor((x - ox) / cell), row = floor((y - oy) / cell);
    if (col < 0) col = 0;
    if (col > (double)(cols - 1)) col = (double)(cols - 1);
    if (row < 0) row = 0;
    if (row > (double)(rows - 1)) row = (double)(rows - 1);
    return grid[(Py_ssize_t)(row * (double)cols + col)];
}

typedef struct {
    const int64_t *offset, *n_y, *start_x, *start_y;
    Py_ssize_t n_pairs;
} Pairs;

/* Point rows (x, y) of a table entry (fast.py: entry_points). */
static void entry_points(const Pairs *t, int64_t e, int64_t *rx, int64_t *ry) {
    Py_ssize_t lo = 0, hi = t->n_pairs;
    while (lo < hi) { /* first pair whose entries end after e */
        Py_ssize_t mid = (lo + hi) / 2;
        if (t->offset[mid + 1] <= e)
            lo = mid + 1;
        else
            hi = mid;
    }
    int64_t local = e - t->offset[lo];
    *rx = t->start_x[lo] + local / t->n_y[lo];
    *ry = t->start_y[lo] + local % t->n_y[lo];
}

static PyObject *step3_mark(PyObject *self, PyObject *args) {
    Py_ssize_t n, n_comb, n_pairs, n_points, n_entries, rows, cols, cap;
    double d, ox, oy, cell;
    Py_buffer k_b, a_b, b_b, w_b, bits_b, comb_b, off_b, ny_b, sx_b, sy_b, gx_b, gy_b, state_b, grid_b, pend_b, tp_b;
    if (!PyArg_ParseTuple(args, "ny*y*y*y*y*y*ny*y*y*y*ny*y*nw*ndy*nndddw*w*n", &n, &k_b, &a_b, &b_b, &w_b, &bits_b,
                          &comb_b, &n_comb, &off_b, &ny_b, &sx_b, &sy_b, &n_pairs, &gx_b, &gy_b, &n_points,
                          &state_b, &n_entries, &d, &grid_b, &rows, &cols, &ox, &oy, &cell, &pend_b, &tp_b, &cap))
        return NULL;
    PyObject *result = NULL;
    if (check_units(&k_b, &a_b, &b_b, &w_b, &bits_b, n) || check_size(&comb_b, n_comb * N_FIELDS, 8, "comb") || check_size(&off_b, n_pairs + 1, 8, "offset")
        || check_size(&ny_b, n_pairs, 8, "n_y") || check_size(&sx_b, n_pairs, 8, "start_x")
        || check_size(&sy_b, n_pairs, 8, "start_y") || check_size(&gx_b, n_points, 8, "gx")
        || check_size(&gy_b, n_points, 8, "gy") || check_size(&state_b, n_entries, 1, "state")
        || check_size(&grid_b, rows * cols, 1, "grid") || check_size(&pend_b, cap, 8, "pending")
        || check_size(&tp_b, 4 * cap, 8, "test_points"))
        goto done;
    {
        const int64_t *K = k_b.buf, *A = a_b.buf, *B = b_b.buf, *W = w_b.buf, *comb = comb_b.buf;
        const uint64_t *bits = bits_b.buf;
        const double *gx = gx_b.buf, *gy = gy_b.buf;
        const uint8_t *grid = grid_b.buf;
        int8_t *state = state_b.buf;
        int64_t *pending = pend_b.buf;
        double *test_points = tp_b.buf; /* [end 0, 1][axis x, y][pending entry] */
        Pairs t = {off_b.buf, ny_b.buf, sx_b.buf, sy_b.buf, n_pairs};
        Py_ssize_t n_pending = 0;
        for (Py_ssize_t j = 0; j < n; j++) {
            int64_t e_ab, base_bc, base_ac;
            const int64_t *c = unit_entries(comb, n_comb, K[j], A[j], B[j], &e_ab, &base_bc, &base_ac);
            if (!c)
                goto done;
            for (uint64_t rest = bits[j]; rest; rest &= rest - 1) {
                int64_t cc = W[j] * 64 + __builtin_ctzll(rest);
                int64_t entries[3] = {e_ab, base_bc + cc, base_ac + cc};
                for (int s = 0; s < 3; s++) {
                    int64_t e = entries[s];
                    if (e < 0 || e >= n_entries) {
                        PyErr_SetString(PyExc_ValueError, "table entry out of range");
                        goto done;
                    }
                    if (state[e] != S_UNKNOWN)
                        continue;
                    int64_t rx, ry;
                    entry_points(&t, e, &rx, &ry);
                    if (rx < 0 || rx >= n_points || ry < 0 || ry >= n_points) {
                        PyErr_SetString(PyExc_ValueError, "point row out of range");
                        goto done;
                    }
                    /* vectorized.sides_pass_step3, operation by operation */
                    double dx = gx[rx] - gx[ry], dy = gy[rx] - gy[ry];
                    double side = sqrt(dx * dx + dy * dy);
                    if (!(side > 0)) {
                        state[e] = S_INVALID;
                        continue;
                    }
                    double ex = (gx[ry] - gx[rx]) / side, ey = (gy[ry] - gy[rx]) / side;
                    double x1 = gx[rx] + d * ex, y1 = gy[rx] + d * ey, x2 = gx[ry] - d * ex, y2 = gy[ry] - d * ey;
                    int s1 = raster_state(grid, rows, cols, ox, oy, cell, x1, y1);
                    int s2 = raster_state(grid, rows, cols, ox, oy, cell, x2, y2);
                    if (s1 == R_OUTSIDE || s2 == R_OUTSIDE)
                        state[e] = S_INVALID;
                    else if (s1 == R_INSIDE && s2 == R_INSIDE)
                        state[e] = S_VALID;
                    else {
                        if (n_pending >= cap) {
                            PyErr_SetString(PyExc_ValueError, "pending entries past capacity");
                            goto done;
                        }
                        state[e] = S_PENDING;
                        test_points[n_pending] = x1;
                        test_points[cap + n_pending] = y1;
                        test_points[2 * cap + n_pending] = x2;
                        test_points[3 * cap + n_pending] = y2;
                        pending[n_pending++] = e;
                    }
                }
            }
        }
        result = PyLong_FromSsize_t(n_pending);
    }
done:
    RELEASE(&k_b, &a_b, &b_b, &w_b, &bits_b, &comb_b, &off_b, &ny_b, &sx_b, &sy_b, &gx_b, &gy_b, &state_b,
            &grid_b, &pend_b, &tp_b);
    return result;
}

/* vectorized.ceva_residual of one grasp: rows r[0..2], grasp points (gx, gy), tangents (tx, ty). */
static double ceva_residual(const int64_t *r, const double *gx, const double *gy, const double *tx,
                            const double *ty) {
    double l1x = gx[r[1]] - gx[r[0]], l1y = gy[r[1]] - gy[r[0]];
    double l2x = gx[r[2]] - gx[r[1]], l2y = gy[r[2]] - gy[r[1]];
    double l3x = gx[r[0]] - gx[r[2]], l3y = gy[r[0]] - gy[r[2]];
#define DOT(ax, ay, i) ((ax) * tx[r[i]] + (ay) * ty[r[i]])
    double p1 = DOT(l1x, l1y, 0) * DOT(l2x, l2y, 1) * DOT(l3x, l3y, 2);
    double p2 = DOT(l3x, l3y, 0) * DOT(l1x, l1y, 1) * DOT(l2x, l2y, 2);
#undef DOT
    double scale = fabs(p1) > fabs(p2) ? fabs(p1) : fabs(p2);
    return scale > 0 ? fabs(p1 - p2) / scale : 0.0;
}

/* vectorized.positively_spanning of one grasp's normals (nx, ny). */
static int positively_spanning(const int64_t *r, const double *nx, const double *ny) {
#define CROSS(i, j) (nx[r[i]] * ny[r[j]] - ny[r[i]] * nx[r[j]])
    double c01 = CROSS(0, 1), c12 = CROSS(1, 2), c20 = CROSS(2, 0);
#undef CROSS
    return (c01 > 0 && c12 > 0 && c20 > 0) || (c01 < 0 && c12 < 0 && c20 < 0);
}

static PyObject *step3_collect(PyObject *self, PyObject *args) {
    Py_ssize_t n, n_comb, n_entries, io, cap, step4, n_points;
    double ceva_tolerance;
    Py_buffer k_b, a_b, b_b, w_b, bits_b, comb_b, state_b, rows_b, keys_b, gx_b, gy_b, tx_b, ty_b, nx_b, ny_b, res_b;
    if (!PyArg_ParseTuple(args, "ny*y*y*y*y*y*ny*nnw*w*nny*y*y*y*y*y*ndw*", &n, &k_b, &a_b, &b_b, &w_b, &bits_b,
                          &comb_b, &n_comb, &state_b, &n_entries, &io, &rows_b, &keys_b, &cap, &step4, &gx_b, &gy_b,
                          &tx_b, &ty_b, &nx_b, &ny_b, &n_points, &ceva_tolerance, &res_b))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t passed3 = 0;
    if (check_units(&k_b, &a_b, &b_b, &w_b, &bits_b, n) || check_size(&comb_b, n_comb * N_FIELDS, 8, "comb") || check_size(&state_b, n_entries, 1, "state")
        || check_size(&rows_b, 3 * cap, 8, "rows") || check_size(&keys_b, cap, 8, "keys")
        || (step4 && (check_size(&gx_b, n_points, 8, "gx") || check_size(&gy_b, n_points, 8, "gy")
                      || check_size(&tx_b, n_points, 8, "tx") || check_size(&ty_b, n_points, 8, "ty")
                      || check_size(&nx_b, n_points, 8, "nx") || check_size(&ny_b, n_points, 8, "ny")
                      || check_size(&res_b, cap, 8, "residual"))))
        goto done;
    {
        const int64_t *K = k_b.buf, *A = a_b.buf, *B = b_b.buf, *W = w_b.buf, *comb = comb_b.buf;
        const uint64_t *bits = bits_b.buf;
        const int8_t *state = state_b.buf;
        int64_t *rows = rows_b.buf, *keys = keys_b.buf;
        Py_ssize_t n_out = 0;
        for (Py_ssize_t j = 0; j < n; j++) {
            int64_t e_ab, base_bc, base_ac;
            const int64_t *c = unit_entries(comb, n_comb, K[j], A[j], B[j], &e_ab, &base_bc, &base_ac);
            if (!c)
                goto done;
            if (e_ab < 0 || e_ab >= n_entries) {
                PyErr_SetString(PyExc_ValueError, "table entry out of range");
                goto done;
            }
            if (state[e_ab] != S_VALID)
                continue;
            for (uint64_t rest = bits[j]; rest; rest &= rest - 1) {
                int64_t cc = W[j] * 64 + __builtin_ctzll(rest);
                int64_t e_bc = base_bc + cc, e_ac = base_ac + cc;
                if (e_bc < 0 || e_bc >= n_entries || e_ac < 0 || e_ac >= n_entries) {
                    PyErr_SetString(PyExc_ValueError, "table entry out of range");
                    goto done;
                }
                if (state[e_bc] != S_VALID || state[e_ac] != S_VALID)
                    continue;
                if (n_out >= cap) {
                    PyErr_SetString(PyExc_ValueError, "survivors past capacity");
                    goto done;
                }
                int64_t *r = rows + 3 * n_out;
                r[c[F_ROLE_A]] = c[F_START_A] + A[j];
                r[c[F_ROLE_B]] = c[F_START_B] + B[j];
                r[c[F_ROLE_C]] = c[F_START_C] + cc;
                passed3++;
                if (step4) {
                    if (r[0] < 0 || r[0] >= n_points || r[1] < 0 || r[1] >= n_points || r[2] < 0 || r[2] >= n_points) {
                        PyErr_SetString(PyExc_ValueError, "point row out of range");
                        goto done;
                    }
                    double residual = ceva_residual(r, gx_b.buf, gy_b.buf, tx_b.buf, ty_b.buf);
                    if (!(residual <= ceva_tolerance && positively_spanning(r, nx_b.buf, ny_b.buf)))
                        continue;
                    ((double *)res_b.buf)[n_out] = residual;
                }
                keys[n_out] = 2 * (c[F_FIRST] + A[j] * c[F_STRIDE_A] + B[j] * c[F_STRIDE_B]) + io
                              + 2 * c[F_STRIDE_C] * cc;
                n_out++;
            }
        }
        result = Py_BuildValue("nn", passed3, n_out);
    }
done:
    RELEASE(&k_b, &a_b, &b_b, &w_b, &bits_b, &comb_b, &state_b, &rows_b, &keys_b, &gx_b, &gy_b, &tx_b, &ty_b,
            &nx_b, &ny_b, &res_b);
    return result;
}

/* vectorized.grasp_metrics of three-finger grasps, operation by operation: lambda_mean sums, for
 * finger i, its neighbours i + 1 and i - 1, and g moved by +dg then -dg, the positive parts of
 * sigma times the length gradients, in that order; area is |0.5 (sum of the edges' cross products)|. */
static PyObject *metrics3(PyObject *self, PyObject *args) {
    Py_ssize_t n, n_points, sigma;
    double dg;
    Py_buffer rows_b, gx_b, gy_b, px_b, py_b, mx_b, my_b, lam_b, area_b;
    if (!PyArg_ParseTuple(args, "y*ny*y*y*y*y*y*ndnw*w*", &rows_b, &n, &gx_b, &gy_b, &px_b, &py_b, &mx_b, &my_b,
                          &n_points, &dg, &sigma, &lam_b, &area_b))
        return NULL;
    PyObject *result = NULL;
    if (check_size(&rows_b, 3 * n, 8, "rows") || check_size(&gx_b, n_points, 8, "gx")
        || check_size(&gy_b, n_points, 8, "gy") || check_size(&px_b, n_points, 8, "plus_x")
        || check_size(&py_b, n_points, 8, "plus_y") || check_size(&mx_b, n_points, 8, "minus_x")
        || check_size(&my_b, n_points, 8, "minus_y") || check_size(&lam_b, n, 8, "lambda_mean")
        || check_size(&area_b, n, 8, "area"))
        goto done;
    {
        const int64_t *rows = rows_b.buf;
        const double *gx = gx_b.buf, *gy = gy_b.buf;
        const double *moved_x[2] = {px_b.buf, mx_b.buf}, *moved_y[2] = {py_b.buf, my_b.buf};
        double *lam = lam_b.buf, *area = area_b.buf;
        for (Py_ssize_t m = 0; m < n; m++) {
            const int64_t *r = rows + 3 * m;
            for (int i = 0; i < 3; i++)
                if (r[i] < 0 || r[i] >= n_points) {
                    PyErr_SetString(PyExc_ValueError, "point row out of range");
                    goto done;
                }
            double total = 0.0;
            for (int i = 0; i < 3; i++)
                for (int side = 0; side < 2; side++) {
                    int64_t f = r[i], o = r[side == 0 ? (i + 1) % 3 : (i + 2) % 3];
                    double base = length(gx[f], gy[f], gx[o], gy[o]);
                    for (int move = 0; move < 2; move++) {
                        double grad = (length(moved_x[move][f], moved_y[move][f], gx[o], gy[o]) - base) / dg;
                        double term = (double)sigma * grad;
                        total += (term >= 0.0 || isnan(term)) ? term : 0.0; /* np.maximum(term, 0.0) */
                    }
                }
            lam[m] = total / 12.0;
            double twice = 0.0;
            for (int i = 0; i < 3; i++) {
                int64_t a = r[i], b = r[(i + 1) % 3];
                twice += gx[a] * gy[b] - gx[b] * gy[a];
            }
            area[m] = fabs(0.5 * twice);
        }
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    RELEASE(&rows_b, &gx_b, &gy_b, &px_b, &py_b, &mx_b, &my_b, &lam_b, &area_b);
    return result;
}

static PyMethodDef methods[] = {
    {"steps_1_2", steps_1_2, METH_VARARGS,
     "steps_1_2(lo, hi, comb, n_comb, stretch, n_entries, packed, n_packed, words, out_k, out_a, out_b, "
     "out_w, out_bits) -> (n_out, passed_step1, passed_step2): steps 1 and 2 on units lo..hi-1."},
    {"step3_mark", step3_mark, METH_VARARGS,
     "step3_mark(n, k, a, b, w, bits, comb, n_comb, offset, n_y, start_x, start_y, n_pairs, gx, gy, n_points, "
     "state, n_entries, d, grid, rows, cols, origin_x, origin_y, cell, pending, test_points, cap) -> n_pending: "
     "step 3 of the entries the candidates use; entries left to the exact test are written to pending, their "
     "test points to test_points[end][axis][i]."},
    {"fill_tables", fill_tables, METH_VARARGS,
     "fill_tables(pairs, n_pairs, motions, n_points, tol, negative, stretch, stretch_negative, n_entries, "
     "packed, packed_negative, n_packed, words): the side-stretch tables of every pair (packed tables "
     "must be zeroed)."},
    {"step3_collect", step3_collect, METH_VARARGS,
     "step3_collect(n, k, a, b, w, bits, comb, n_comb, state, n_entries, io, rows, keys, cap, step4, gx, gy, "
     "tx, ty, nx, ny, n_points, ceva_tolerance, residual) -> (passed_step3, n_out): the candidates whose "
     "three sides pass step 3 (and, with step4, Ceva's test and the positive span), as point rows, keys and "
     "Ceva residuals."},
    {"metrics3", metrics3, METH_VARARGS,
     "metrics3(rows, n, gx, gy, plus_x, plus_y, minus_x, minus_y, n_points, dg, sigma, lambda_mean, area): "
     "lambda_mean and area of three-finger grasps."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel",
                                    "Compiled inner loops of the fast planner (see fast.py).", -1, methods};

PyMODINIT_FUNC PyInit__kernel(void) {
    init_joint();
    return PyModule_Create(&module);
}
