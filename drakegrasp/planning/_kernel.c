/*
 * Compiled inner loops of the fast planners (drakegrasp/planning/fast.py for three fingers,
 * fast_fingers.py for any number) and of step 4 with friction (friction_fast.py).
 *
 * Each function does what a numpy function does, on the same arrays and with the same
 * floating-point operations in the same order, so that the two give identical results:
 *
 *   fill_tables    <-> pair_tables.build_pair_tables (the side-stretch tables, flat and packed)
 *   steps_1_2      <-> fast._steps_1_and_2  (the 26 motions of steps 1 and 2 on candidate words)
 *   step3_mark     <-> fast._Step3.valid    (step 3 of each table entry a candidate uses; entries
 *                                            whose test points fall in the raster's band are left,
 *                                            with their test points, to the exact polygon test in
 *                                            Python)
 *   step3_collect  <-> fast._step_3         (candidates whose three sides pass, as rows and keys),
 *                      and optionally vectorized.step4_rows (Ceva's test and the normals'
 *                      positive span) on them
 *   metrics        <-> vectorized.grasp_metrics (lambda_mean and area, any number of fingers),
 *                      eight grasps at a time
 *   friction       <-> friction_fast.equilibrium (step 4 with friction: a tetrahedron of the shrunk
 *                      edge wrenches that holds the origin), eight grasps at a time
 *   settle         <-> settling.settle_arrays (step 4 "settled" and the stiffness step: Newton steps to
 *                      the squeezed part's rest, and the disturbances resisted there)
 *   segment_distance <-> grasp_points.point_segment_distance and the minimum over a point's nearby
 *                      segments (BoundarySegments.distance)
 *   steps_n        <-> fast_fingers._steps_numpy (n fingers: cyclic order, steps 1 and 2 on the side
 *                      masks, step 3 from the masks' step-3 bit, the survivors' metrics from the tabulated
 *                      terms); the cyclic order and step 2 by other means than numpy's (cyclic.py and
 *                      fast_fingers.py say why they agree exactly)
 *
 * Arrays are passed as C-contiguous buffers; their sizes are checked against the counts
 * given. Build with -ffp-contract=off so that no multiply-add is fused. The eight-grasp batches are
 * loops over lanes that the compiler vectorizes, lane by lane the same IEEE operations.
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

/* vectorized.grasp_metrics of grasps rows[0 .. nb-1] (nb <= LANES, fingers in cyclic order),
 * operation by operation: lambda_mean sums, for finger i, its neighbours i + 1 and i - 1, and g moved
 * by +dg then -dg, the positive parts of sigma times the length gradients, in that order, and divides
 * by 4 n; area is |0.5 (sum of the edges' cross products)|. Lanes past nb repeat grasp 0. The length
 * of side (i, i + 1) serves both its fingers (lengths are symmetric to the bit). */
#define LANES 8
#define MAX_METRIC_FINGERS 128
/* The batches are compiled for AVX-512, AVX2 and the baseline, chosen at load time (glibc ifunc). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define VECTOR_CLONES
#endif

/* Square roots of a batch, in place. The compiler does not vectorize sqrt where it may set errno (the
 * build leaves -fmath-errno on); SSE2's correctly rounded square root of two lanes at a time gives
 * the same results, about as fast per lane as the wider ones. */
#if defined(__SSE2__)
#include <emmintrin.h>
static inline __attribute__((always_inline)) void sqrt_lanes(double *x) {
    for (int b = 0; b < LANES; b += 2)
        _mm_storeu_pd(x + b, _mm_sqrt_pd(_mm_loadu_pd(x + b)));
}
#else
static inline void sqrt_lanes(double *x) {
    for (int b = 0; b < LANES; b++)
        x[b] = sqrt(x[b]);
}
#endif
VECTOR_CLONES
static void metrics_batch(const int64_t *rows, Py_ssize_t nb, Py_ssize_t fingers, const double *gx, const double *gy,
                          const double *const *moved_x, const double *const *moved_y, double dg, double sigma,
                          double *lam, double *area) {
    double x[MAX_METRIC_FINGERS][LANES], y[MAX_METRIC_FINGERS][LANES], total[LANES], twice[LANES];
    double mx[2][MAX_METRIC_FINGERS][LANES], my[2][MAX_METRIC_FINGERS][LANES]; /* g moved by +dg, -dg */
    double side[MAX_METRIC_FINGERS][LANES], side2[MAX_METRIC_FINGERS][LANES]; /* side (i, i + 1): length, squared */
    for (Py_ssize_t i = 0; i < fingers; i++)
        for (int b = 0; b < LANES; b++) {
            int64_t f = rows[(b < nb ? b : 0) * fingers + i];
            x[i][b] = gx[f];
            y[i][b] = gy[f];
            mx[0][i][b] = moved_x[0][f];
            my[0][i][b] = moved_y[0][f];
            mx[1][i][b] = moved_x[1][f];
            my[1][i][b] = moved_y[1][f];
        }
    for (int b = 0; b < LANES; b++) {
        total[b] = 0.0;
        twice[b] = 0.0;
    }
    for (Py_ssize_t i = 0; i < fingers; i++) {
        Py_ssize_t j = i + 1 == fingers ? 0 : i + 1;
        for (int b = 0; b < LANES; b++) {
            double dx = x[i][b] - x[j][b], dy = y[i][b] - y[j][b];
            side2[i][b] = side[i][b] = dx * dx + dy * dy;
        }
        sqrt_lanes(side[i]);
    }
    /* A term whose squared moved length does not exceed (sigma = -1: fall below) the squared side is
     * <= 0 (sqrt is monotone), so its positive part is a zero and adding it changes no sum (which is
     * never -0.0): its root and quotient are skipped, lane by lane (the divider is the bottleneck). */
    for (Py_ssize_t i = 0; i < fingers; i++) {
        Py_ssize_t next = i + 1 == fingers ? 0 : i + 1, prev = i == 0 ? fingers - 1 : i - 1;
        for (int nbr = 0; nbr < 2; nbr++) {
            const double *ox = x[nbr == 0 ? next : prev], *oy = y[nbr == 0 ? next : prev];
            const double *base = side[nbr == 0 ? i : prev], *base2 = side2[nbr == 0 ? i : prev];
            for (int move = 0; move < 2; move++) {
                double len[LANES];
                for (int b = 0; b < LANES; b++) {
                    double dx = mx[move][i][b] - ox[b], dy = my[move][i][b] - oy[b];
                    len[b] = dx * dx + dy * dy;
                }
                for (int b = 0; b < LANES; b++) {
                    if (sigma > 0 ? len[b] > base2[b] : len[b] < base2[b]) {
                        double term = sigma * ((sqrt(len[b]) - base[b]) / dg);
                        total[b] += (term >= 0.0 || term != term) ? term : 0.0; /* np.maximum(term, 0.0) */
                    }
                }
            }
        }
        for (int b = 0; b < LANES; b++)
            twice[b] += x[i][b] * y[next][b] - x[next][b] * y[i][b];
    }
    for (Py_ssize_t b = 0; b < nb; b++) {
        lam[b] = total[b] / (double)(4 * fingers);
        area[b] = fabs(0.5 * twice[b]);
    }
}

/* 0, or -1 with a ValueError set when a point row of rows[0 .. count) is outside [0, n_points). */
static int check_rows(const int64_t *rows, Py_ssize_t count, Py_ssize_t n_points)
{
    for (Py_ssize_t i = 0; i < count; i++)
        if (rows[i] < 0 || rows[i] >= n_points) {
            PyErr_SetString(PyExc_ValueError, "point row out of range");
            return -1;
        }
    return 0;
}

static PyObject *metrics(PyObject *self, PyObject *args) {
    Py_ssize_t n, fingers, n_points, sigma;
    double dg;
    Py_buffer rows_b, gx_b, gy_b, px_b, py_b, mx_b, my_b, lam_b, area_b;
    if (!PyArg_ParseTuple(args, "y*nny*y*y*y*y*y*ndnw*w*", &rows_b, &n, &fingers, &gx_b, &gy_b, &px_b, &py_b,
                          &mx_b, &my_b, &n_points, &dg, &sigma, &lam_b, &area_b))
        return NULL;
    PyObject *result = NULL;
    if (fingers < 3 || fingers > MAX_METRIC_FINGERS) {
        PyErr_SetString(PyExc_ValueError, "finger count out of range");
        goto done;
    }
    if (check_size(&rows_b, fingers * n, 8, "rows") || check_size(&gx_b, n_points, 8, "gx")
        || check_size(&gy_b, n_points, 8, "gy") || check_size(&px_b, n_points, 8, "plus_x")
        || check_size(&py_b, n_points, 8, "plus_y") || check_size(&mx_b, n_points, 8, "minus_x")
        || check_size(&my_b, n_points, 8, "minus_y") || check_size(&lam_b, n, 8, "lambda_mean")
        || check_size(&area_b, n, 8, "area"))
        goto done;
    {
        const int64_t *rows = rows_b.buf;
        if (check_rows(rows, fingers * n, n_points) < 0)
            goto done;
        const double *moved_x[2] = {px_b.buf, mx_b.buf}, *moved_y[2] = {py_b.buf, my_b.buf};
        double *lam = lam_b.buf, *area = area_b.buf;
        for (Py_ssize_t m = 0; m < n; m += LANES)
            metrics_batch(rows + fingers * m, n - m < LANES ? n - m : LANES, fingers, gx_b.buf,
                          gy_b.buf, moved_x, moved_y, dg, (double)sigma, lam + m, area + m);
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    RELEASE(&rows_b, &gx_b, &gy_b, &px_b, &py_b, &mx_b, &my_b, &lam_b, &area_b);
    return result;
}

/* ---- step 4 with friction (friction_fast.equilibrium) ---------------------------------------- */

/* Largest 2n the friction test takes (friction_fast.MAX_FINGERS = 8 fingers), and its tables. */
#define MAX_EDGES 16
#define MAX_EDGE_PAIRS 120  /* 16 choose 2 */
#define MAX_TRIPLES 560     /* 16 choose 3 */
/* Tetrahedra (in the tables' order) the first pass tries on every batch of grasps. */
#define FIRST_PASS_TETRAHEDRA 16
/* Grasps decided together (LANES): every loop over them is one the compiler vectorizes, lane by lane
 * the same IEEE operations as the scalar (and numpy) code. */

typedef struct {
    Py_ssize_t fingers, n_pairs, n_triples, n_tetra;
    const int64_t *pairs, *triples, *tetra; /* friction_fast.index_tables */
    double mu, scale, keep, delta, singular, slack, min_size;
} FrictionTables;

/* friction_fast.equilibrium of grasps rows[index[b]], b < nb <= LANES (consecutive from index[0] when
 * index is NULL): the shrunk edge wrenches, their determinants, then tetrahedra first .. last - 1 in
 * the tables' order until every grasp has one holding the origin. Lanes past nb repeat the first
 * grasp and are not written: out[b] is 1 where a tetrahedron was found. */
VECTOR_CLONES
static void friction_batch(const int64_t *rows, const int64_t *index, Py_ssize_t nb, const FrictionTables *tb,
                           Py_ssize_t first, Py_ssize_t last, const double *cx, const double *cy, const double *tx,
                           const double *ty, const double *nx, const double *ny, uint8_t *out) {
    double c[2][MAX_EDGES / 2][LANES], t[2][MAX_EDGES / 2][LANES], nr[2][MAX_EDGES / 2][LANES];
    double rx[MAX_EDGES / 2][LANES], ry[MAX_EDGES / 2][LANES];
    double q[3][MAX_EDGES][LANES], X[MAX_EDGE_PAIRS][LANES], D[MAX_TRIPLES][LANES];
    double sx[LANES], sy[LANES], size2[LANES], per_size[LANES], total[3][LANES];
    int64_t hit[LANES];
    const Py_ssize_t fingers = tb->fingers, m = 2 * fingers;
    const double mu = tb->mu, scale = tb->scale, keep = tb->keep, delta = tb->delta;
    for (Py_ssize_t i = 0; i < fingers; i++)
        for (int b = 0; b < LANES; b++) {
            Py_ssize_t g = b < nb ? b : 0;
            int64_t r = rows[(index ? index[g] : g) * fingers + i];
            c[0][i][b] = cx[r];
            c[1][i][b] = cy[r];
            t[0][i][b] = tx[r];
            t[1][i][b] = ty[r];
            nr[0][i][b] = nx[r];
            nr[1][i][b] = ny[r];
        }
    for (int b = 0; b < LANES; b++) {
        sx[b] = 0.0;
        sy[b] = 0.0;
        size2[b] = 0.0;
        total[0][b] = total[1][b] = total[2][b] = 0.0;
        hit[b] = b >= nb;
    }
    for (Py_ssize_t i = 0; i < fingers; i++)
        for (int b = 0; b < LANES; b++) {
            sx[b] = sx[b] + c[0][i][b];
            sy[b] = sy[b] + c[1][i][b];
        }
    for (int b = 0; b < LANES; b++) {
        sx[b] = sx[b] / (double)fingers;
        sy[b] = sy[b] / (double)fingers;
    }
    for (Py_ssize_t i = 0; i < fingers; i++)
        for (int b = 0; b < LANES; b++) {
            rx[i][b] = c[0][i][b] - sx[b];
            ry[i][b] = c[1][i][b] - sy[b];
            double d = rx[i][b] * rx[i][b] + ry[i][b] * ry[i][b];
            size2[b] = size2[b] >= d ? size2[b] : d; /* np.maximum */
        }
    sqrt_lanes(size2);
    for (int b = 0; b < LANES; b++)
        per_size[b] = 1.0 / (size2[b] >= tb->min_size ? size2[b] : tb->min_size);
    for (int sign = 0; sign < 2; sign++)
        for (Py_ssize_t i = 0; i < fingers; i++) {
            Py_ssize_t k = sign * fingers + i;
            for (int b = 0; b < LANES; b++) {
                double ax = mu * t[0][i][b], ay = mu * t[1][i][b];
                double x = (sign == 0 ? (-nr[0][i][b] + ax) : (-nr[0][i][b] - ax)) * scale;
                double y = (sign == 0 ? (-nr[1][i][b] + ay) : (-nr[1][i][b] - ay)) * scale;
                double mo = (rx[i][b] * y - ry[i][b] * x) * per_size[b];
                q[0][k][b] = x;
                q[1][k][b] = y;
                q[2][k][b] = mo;
                total[0][b] = total[0][b] + x;
                total[1][b] = total[1][b] + y;
                total[2][b] = total[2][b] + mo;
            }
        }
    for (int a = 0; a < 3; a++)
        for (Py_ssize_t k = 0; k < m; k++)
            for (int b = 0; b < LANES; b++)
                q[a][k][b] = keep * q[a][k][b] + delta * total[a][b];
    for (Py_ssize_t p = 0; p < tb->n_pairs; p++) {
        const double *xi = q[0][tb->pairs[2 * p]], *yi = q[1][tb->pairs[2 * p]];
        const double *xj = q[0][tb->pairs[2 * p + 1]], *yj = q[1][tb->pairs[2 * p + 1]];
        for (int b = 0; b < LANES; b++)
            X[p][b] = xi[b] * yj[b] - yi[b] * xj[b];
    }
    for (Py_ssize_t s = 0; s < tb->n_triples; s++) {
        const int64_t *w = tb->triples + 6 * s;
        const double *mi = q[2][w[0]], *mj = q[2][w[1]], *mk = q[2][w[2]], *xjk = X[w[3]], *xik = X[w[4]],
                     *xij = X[w[5]];
        for (int b = 0; b < LANES; b++)
            D[s][b] = (mi[b] * xjk[b] - mj[b] * xik[b]) + mk[b] * xij[b];
    }
    int left = 1;
    for (Py_ssize_t s = first; s < last && left; s++) {
        const int64_t *w = tb->tetra + 4 * s;
        const double *d0 = D[w[0]], *d1 = D[w[1]], *d2 = D[w[2]], *d3 = D[w[3]];
        for (int b = 0; b < LANES; b++) {
            double s0 = d0[b], s1 = -d1[b], s2 = d2[b], s3 = -d3[b];
            double V = s0 + s1 + s2 + s3;
            double lo01 = s0 < s1 ? s0 : s1, lo23 = s2 < s3 ? s2 : s3, hi01 = s0 > s1 ? s0 : s1, hi23 = s2 > s3 ? s2 : s3;
            double lo = lo01 < lo23 ? lo01 : lo23, hi = hi01 > hi23 ? hi01 : hi23;
            double tol = tb->slack * fabs(V);
            hit[b] |= ((V > tb->singular) & (lo >= -tol)) | ((V < -tb->singular) & (hi <= tol));
        }
        int64_t all = 1;
        for (int b = 0; b < LANES; b++)
            all &= hit[b];
        left = !all;
    }
    for (Py_ssize_t b = 0; b < nb; b++)
        out[b] = (uint8_t)hit[b];
}

/* friction_fast.equilibrium of grasps rows[0 .. n-1] into out[0 .. n-1]. First pass: the first
 * tetrahedra, eight grasps at a time; second pass: the grasps still undecided, gathered eight at a
 * time, with the other tetrahedra (so that a batch with one grasp without equilibrium does not try
 * every tetrahedron for all eight). -1 with an exception set when out of memory. */
static int friction_rows(const int64_t *rows, Py_ssize_t n, const FrictionTables *tb, const double *cx,
                         const double *cy, const double *tx, const double *ty, const double *nx, const double *ny,
                         uint8_t *out) {
    Py_ssize_t fingers = tb->fingers, early = tb->n_tetra < FIRST_PASS_TETRAHEDRA ? tb->n_tetra : FIRST_PASS_TETRAHEDRA;
    int64_t *undecided = PyMem_Malloc((n > 0 ? n : 1) * sizeof(int64_t));
    if (!undecided) {
        PyErr_NoMemory();
        return -1;
    }
    Py_ssize_t n_undecided = 0;
    for (Py_ssize_t g = 0; g < n; g += LANES) {
        Py_ssize_t nb = n - g < LANES ? n - g : LANES;
        friction_batch(rows + fingers * g, NULL, nb, tb, 0, early, cx, cy, tx, ty, nx, ny, out + g);
        for (Py_ssize_t b = 0; b < nb; b++)
            if (!out[g + b])
                undecided[n_undecided++] = g + b;
    }
    for (Py_ssize_t u = 0; u < n_undecided && early < tb->n_tetra; u += LANES) {
        Py_ssize_t nb = n_undecided - u < LANES ? n_undecided - u : LANES;
        uint8_t found[LANES];
        friction_batch(rows, undecided + u, nb, tb, early, tb->n_tetra, cx, cy, tx, ty, nx, ny, found);
        for (Py_ssize_t b = 0; b < nb; b++)
            out[undecided[u + b]] = found[b];
    }
    PyMem_Free(undecided);
    return 0;
}

/* The friction tables of a call: index tables checked against the finger count, the constants. */
static int friction_tables(FrictionTables *tb, Py_ssize_t fingers, const Py_buffer *pa_b, Py_ssize_t n_pairs,
                           const Py_buffer *tr_b, Py_ssize_t n_triples, const Py_buffer *te_b, Py_ssize_t n_tetra,
                           double mu, double scale, double keep, double delta, double singular, double slack,
                           double min_size) {
    Py_ssize_t m = 2 * fingers;
    if (fingers < 2 || m > MAX_EDGES || n_pairs != m * (m - 1) / 2 || n_triples != n_pairs * (m - 2) / 3
        || n_tetra != n_triples * (m - 3) / 4) {
        PyErr_SetString(PyExc_ValueError, "finger count or index tables out of range");
        return -1;
    }
    if (check_size(pa_b, 2 * n_pairs, 8, "pairs") || check_size(tr_b, 6 * n_triples, 8, "triples")
        || check_size(te_b, 4 * n_tetra, 8, "tetra"))
        return -1;
    const int64_t *pairs = pa_b->buf, *triples = tr_b->buf, *tetra = te_b->buf;
    for (Py_ssize_t i = 0; i < 2 * n_pairs; i++)
        if (pairs[i] < 0 || pairs[i] >= m) {
            PyErr_SetString(PyExc_ValueError, "pair index out of range");
            return -1;
        }
    for (Py_ssize_t i = 0; i < 6 * n_triples; i++)
        if (triples[i] < 0 || triples[i] >= (i % 6 < 3 ? m : n_pairs)) {
            PyErr_SetString(PyExc_ValueError, "triple index out of range");
            return -1;
        }
    for (Py_ssize_t i = 0; i < 4 * n_tetra; i++)
        if (tetra[i] < 0 || tetra[i] >= n_triples) {
            PyErr_SetString(PyExc_ValueError, "tetrahedron index out of range");
            return -1;
        }
    FrictionTables t = {fingers, n_pairs, n_triples, n_tetra, pairs, triples, tetra,
                        mu, scale, keep, delta, singular, slack, min_size};
    *tb = t;
    return 0;
}

static PyObject *friction(PyObject *self, PyObject *args) {
    Py_ssize_t n, fingers, n_points, n_pairs, n_triples, n_tetra;
    double mu, scale, keep, delta, singular, slack, min_size;
    Py_buffer rows_b, cx_b, cy_b, tx_b, ty_b, nx_b, ny_b, pa_b, tr_b, te_b, out_b;
    if (!PyArg_ParseTuple(args, "y*nny*y*y*y*y*y*nddddy*ny*ny*ndddw*", &rows_b, &n, &fingers, &cx_b, &cy_b, &tx_b, &ty_b,
                          &nx_b, &ny_b, &n_points, &mu, &scale, &keep, &delta, &pa_b, &n_pairs, &tr_b, &n_triples,
                          &te_b, &n_tetra, &singular, &slack, &min_size, &out_b))
        return NULL;
    PyObject *result = NULL;
    FrictionTables tb;
    if (friction_tables(&tb, fingers, &pa_b, n_pairs, &tr_b, n_triples, &te_b, n_tetra, mu, scale, keep, delta,
                        singular, slack, min_size) < 0)
        goto done;
    if (check_size(&rows_b, fingers * n, 8, "rows") || check_size(&cx_b, n_points, 8, "cx")
        || check_size(&cy_b, n_points, 8, "cy") || check_size(&tx_b, n_points, 8, "tx")
        || check_size(&ty_b, n_points, 8, "ty") || check_size(&nx_b, n_points, 8, "nx")
        || check_size(&ny_b, n_points, 8, "ny") || check_size(&out_b, n, 1, "out"))
        goto done;
    {
        const int64_t *rows = rows_b.buf;
        if (check_rows(rows, fingers * n, n_points) < 0)
            goto done;
        if (friction_rows(rows, n, &tb, cx_b.buf, cy_b.buf, tx_b.buf, ty_b.buf, nx_b.buf, ny_b.buf, out_b.buf) < 0)
            goto done;
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    RELEASE(&rows_b, &cx_b, &cy_b, &tx_b, &ty_b, &nx_b, &ny_b, &pa_b, &tr_b, &te_b, &out_b);
    return result;
}

/* ---- steps 1 to 3 of n-finger candidates (fast_fingers._steps_numpy) --------------------------- */

/* Columns of a group's combination table (fast_fingers: COMBINATION_COLUMNS); then the segments. */
enum { G_END, G_FIRST, G_SEGMENTS };
/* Bit of a side mask that says its two test points pass step 3 (bits 0..8: the stretch planes). */
#define STEP3_BIT 9
#define MAX_STEP_FINGERS 128

/* Angle class of (x, y) as atan2 orders it: -pi, (-pi, 0), +-0, (0, pi), +pi (fast_fingers.angle_class). */
static int angle_class(double x, double y) {
    int right = (x > 0) | ((x == 0) & !signbit(x));
    int axis = right ? 2 : (signbit(y) ? 0 : 4);
    return y > 0 ? 3 : (y < 0 ? 1 : axis);
}

/* Whether finger u comes before finger v around the centroid where the comparison is certain
 * (fast_fingers.before), without branches. */
static int before(int cu, double xu, double yu, int iu, int cv, double xv, double yv, int iv) {
    double c = xu * yv - yu * xv;
    int half = (cu == 1) | (cu == 3);
    int same = (half & (c != 0)) ? (c > 0) : (iu < iv);
    return (cu != cv) ? (cu < cv) : same;
}

/* Whether atan2 might order u and v otherwise than before() (fast_fingers.uncertain). */
static int uncertain(int cu, double xu, double yu, int cv, double xv, double yv, double tie) {
    int half_u = (cu == 1) | (cu == 3), half_v = (cv == 1) | (cv == 3);
    double scale = (fabs(xu) + fabs(yu)) * (fabs(xv) + fabs(yv));
    int parallel = half_u & (fabs(xu * yv - yu * xv) <= tie * scale);
    int on_axis = (half_u & (fabs(yu) <= tie * fabs(xu))) | (half_v & (fabs(yv) <= tie * fabs(xv)));
    return cu == cv ? parallel : on_axis;
}

/* Step 2 as an automaton (fast_fingers.step2_from_masks counts the same walks): from a start motion
 * s of finger 0, the set of (motion u of the next finger, whether a finger has moved yet) reachable
 * through the sides' "does not stretch" matrices, 6 bits u + 3 moved. WALK[N][R] is the set after one
 * side whose matrix is N (bit 3 u + w: no stretch when its ends move by u, w). Step 2 fails when some
 * start comes back to itself having moved: s = -1, +1 (moved from the start), or 0 with a move. */
static uint8_t WALK[512][64];
static const uint8_t WALK_START[3] = {1 << 3, 1 << 1, 1 << 5}, WALK_END[3] = {1 << 3, 1 << 4, 1 << 5};

static void init_walks(void) {
    for (int N = 0; N < 512; N++)
        for (int R = 0; R < 64; R++) {
            int out = 0;
            for (int u = 0; u < 3; u++)
                for (int moved = 0; moved < 2; moved++)
                    if (R & (1 << (u + 3 * moved)))
                        for (int w = 0; w < 3; w++)
                            if (N & (1 << (3 * u + w)))
                                out |= 1 << (w + 3 * (moved | (w != 1)));
            WALK[N][R] = (uint8_t)out;
        }
}

static int step2_passes(const uint16_t *mask, Py_ssize_t n) {
    int r0 = WALK_START[0], r1 = WALK_START[1], r2 = WALK_START[2];
    for (Py_ssize_t a = 0; a < n; a++) {
        int N = ~mask[a] & 0x1FF;
        r0 = WALK[N][r0];
        r1 = WALK[N][r1];
        r2 = WALK[N][r2];
    }
    return !((r0 & WALK_END[0]) | (r1 & WALK_END[1]) | (r2 & WALK_END[2]));
}

/* cyclic.cyclic_permutation of one grasp (rows row[0 .. n-1], n > 3): perm[a] is the finger (index
 * into row) in place a around the centroid. perm must hold 0 .. n-1 on entry. */
static void cyclic_order(const int64_t *row, Py_ssize_t n, const double *gx, const double *gy, double angle_tie,
                         int *perm) {
    double dx[MAX_STEP_FINGERS], dy[MAX_STEP_FINGERS], angle[MAX_STEP_FINGERS];
    int cls[MAX_STEP_FINGERS];
    double sx = 0.0, sy = 0.0;
    for (Py_ssize_t q = 0; q < n; q++) {
        sx = sx + gx[row[q]];
        sy = sy + gy[row[q]];
    }
    sx = sx / (double)n;
    sy = sy / (double)n;
    for (Py_ssize_t q = 0; q < n; q++) {
        dx[q] = gx[row[q]] - sx;
        dy[q] = gy[row[q]] - sy;
        cls[q] = angle_class(dx[q], dy[q]);
    }
    int unsure = 0;
    for (Py_ssize_t i = 0; i < n; i++)
        for (Py_ssize_t j = i + 1; j < n; j++)
            unsure |= uncertain(cls[i], dx[i], dy[i], cls[j], dx[j], dy[j], angle_tie);
    if (unsure) /* the reference's order: atan2 (math.atan2 is the C library's), ties by index */
        for (Py_ssize_t q = 0; q < n; q++)
            angle[q] = atan2(dy[q], dx[q]);
    for (Py_ssize_t pass = 0; pass < n - 1; pass++) /* the numpy version's network */
        for (Py_ssize_t i = 0; i < n - 1 - pass; i++) {
            int a = perm[i], b = perm[i + 1];
            int swap = unsure ? (angle[b] < angle[a] || (angle[b] == angle[a] && b < a))
                              : before(cls[b], dx[b], dy[b], b, cls[a], dx[a], dy[a], a);
            perm[i] = swap ? b : a;
            perm[i + 1] = swap ? a : b;
        }
}

/* cyclic_order of grasps rows (n, fingers) into perm (n, fingers), for tests. */
static PyObject *cyclic_orders(PyObject *self, PyObject *args) {
    Py_ssize_t n, fingers, n_points;
    double angle_tie;
    Py_buffer rows_b, gx_b, gy_b, perm_b;
    if (!PyArg_ParseTuple(args, "y*nny*y*ndw*", &rows_b, &n, &fingers, &gx_b, &gy_b, &n_points, &angle_tie, &perm_b))
        return NULL;
    PyObject *result = NULL;
    if (fingers < 4 || fingers > MAX_STEP_FINGERS) {
        PyErr_SetString(PyExc_ValueError, "finger count out of range");
        goto done;
    }
    if (check_size(&rows_b, n * fingers, 8, "rows") || check_size(&gx_b, n_points, 8, "gx")
        || check_size(&gy_b, n_points, 8, "gy") || check_size(&perm_b, n * fingers, 8, "perm"))
        goto done;
    {
        const int64_t *rows = rows_b.buf;
        int64_t *out = perm_b.buf;
        if (check_rows(rows, n * fingers, n_points) < 0)
            goto done;
        int perm[MAX_STEP_FINGERS];
        for (Py_ssize_t m = 0; m < n; m++) {
            for (Py_ssize_t q = 0; q < fingers; q++)
                perm[q] = (int)q;
            cyclic_order(rows + m * fingers, fingers, gx_b.buf, gy_b.buf, angle_tie, perm);
            for (Py_ssize_t q = 0; q < fingers; q++)
                out[m * fingers + q] = perm[q];
        }
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    RELEASE(&rows_b, &gx_b, &gy_b, &perm_b);
    return result;
}

static PyObject *steps_n(PyObject *self, PyObject *args) {
    Py_ssize_t lo, hi, n_comb, fingers, n_segments, n_entries, n_points, io;
    double angle_tie;
    PyObject *friction_args;
    Py_buffer comb_b, counts_b, starts_b, off_b, masks_b, terms_b, gx_b, gy_b, rows_b, keys_b, lam_b, area_b;
    if (!PyArg_ParseTuple(args, "nny*nny*y*ny*y*y*ny*y*nndw*w*w*w*O", &lo, &hi, &comb_b, &n_comb, &fingers, &counts_b,
                          &starts_b, &n_segments, &off_b, &masks_b, &terms_b, &n_entries, &gx_b, &gy_b, &n_points, &io,
                          &angle_tie, &rows_b, &keys_b, &lam_b, &area_b, &friction_args))
        return NULL;
    PyObject *result = NULL;
    /* step 4 with friction on the survivors, when friction_args is (cx, cy, tx, ty, nx, ny, mu, scale, keep,
     * delta, pairs, n_pairs, triples, n_triples, tetra, n_tetra, singular, slack, min_size) */
    int with_friction = friction_args != Py_None;
    Py_buffer fb[9] = {{0}};
    FrictionTables tb;
    uint8_t *verdict = NULL;
    if (with_friction) {
        Py_ssize_t n_pairs, n_triples, n_tetra;
        double mu, scale, keep, delta, singular, slack, min_size;
        if (!PyTuple_Check(friction_args)
            || !PyArg_ParseTuple(friction_args, "y*y*y*y*y*y*ddddy*ny*ny*nddd", &fb[0], &fb[1], &fb[2], &fb[3], &fb[4],
                                 &fb[5], &mu, &scale, &keep, &delta, &fb[6], &n_pairs, &fb[7], &n_triples, &fb[8],
                                 &n_tetra, &singular, &slack, &min_size)) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_TypeError, "friction_args must be a tuple or None");
            with_friction = 0;
            goto done;
        }
        if (friction_tables(&tb, fingers, &fb[6], n_pairs, &fb[7], n_triples, &fb[8], n_tetra, mu, scale, keep, delta,
                            singular, slack, min_size) < 0)
            goto done;
        for (int i = 0; i < 6; i++)
            if (check_size(&fb[i], n_points, 8, "friction point coordinates"))
                goto done;
    }
    Py_ssize_t width = G_SEGMENTS + fingers, cap = hi - lo;
    if (fingers < 3 || fingers > MAX_STEP_FINGERS || lo < 0 || hi < lo) {
        PyErr_SetString(PyExc_ValueError, "finger count or candidate range out of range");
        goto done;
    }
    if (check_size(&comb_b, n_comb * width, 8, "comb") || check_size(&counts_b, n_segments, 8, "counts")
        || check_size(&starts_b, n_segments, 8, "starts") || check_size(&off_b, n_segments * n_segments, 8, "offsets")
        || check_size(&masks_b, n_entries, 2, "masks") || check_size(&terms_b, 2 * n_entries, 8, "terms")
        || check_size(&gx_b, n_points, 8, "gx") || check_size(&gy_b, n_points, 8, "gy")
        || check_size(&rows_b, fingers * cap, 8, "rows") || check_size(&keys_b, cap, 8, "keys")
        || check_size(&lam_b, cap, 8, "lambda_mean") || check_size(&area_b, cap, 8, "area"))
        goto done;
    {
        const int64_t *comb = comb_b.buf, *counts = counts_b.buf, *starts = starts_b.buf, *off = off_b.buf;
        const uint16_t *masks = masks_b.buf;
        const double *gx = gx_b.buf, *gy = gy_b.buf, *terms = terms_b.buf;
        int64_t *rows_out = rows_b.buf, *keys_out = keys_b.buf;
        double *lam_out = lam_b.buf, *area_out = area_b.buf;
        int64_t digit[MAX_STEP_FINGERS], row[MAX_STEP_FINGERS], seg[MAX_STEP_FINGERS], cnt[MAX_STEP_FINGERS];
        static int64_t pair_off[MAX_STEP_FINGERS * MAX_STEP_FINGERS]; /* the GIL is held: one call at a time */
        int perm[MAX_STEP_FINGERS];
        uint16_t mask[MAX_STEP_FINGERS];
        long long passed1 = 0, passed2 = 0, passed3 = 0;
        Py_ssize_t n_out = 0;
        Py_ssize_t k = 0;
        { /* first combination whose candidates end after lo */
            Py_ssize_t a = 0, b = n_comb;
            while (a < b) {
                Py_ssize_t mid = (a + b) / 2;
                if (comb[mid * width + G_END] <= lo)
                    a = mid + 1;
                else
                    b = mid;
            }
            k = a;
        }
        int64_t u = lo;
        while (u < hi) {
            if (k >= n_comb) {
                PyErr_SetString(PyExc_ValueError, "candidate past the last combination");
                goto done;
            }
            const int64_t *c = comb + k * width;
            int64_t begin = k == 0 ? 0 : comb[(k - 1) * width + G_END], end = c[G_END];
            int64_t stop = end < hi ? end : hi;
            for (Py_ssize_t q = 0; q < fingers; q++) {
                seg[q] = c[G_SEGMENTS + q];
                if (seg[q] < 0 || seg[q] >= n_segments || counts[seg[q]] < 1) {
                    PyErr_SetString(PyExc_ValueError, "segment out of range");
                    goto done;
                }
                cnt[q] = counts[seg[q]];
            }
            /* this combination's side tables: first entry of each ordered pair of its fingers, checked
             * once so that every entry of a candidate is in range */
            for (Py_ssize_t p = 0; p < fingers; p++) {
                if (starts[seg[p]] < 0 || starts[seg[p]] + cnt[p] > n_points) {
                    PyErr_SetString(PyExc_ValueError, "point row out of range");
                    goto done;
                }
                for (Py_ssize_t q = 0; q < fingers; q++) {
                    if (p == q)
                        continue;
                    int64_t o = off[seg[p] * n_segments + seg[q]];
                    if (o < 0 || o + cnt[p] * cnt[q] > n_entries) {
                        PyErr_SetString(PyExc_ValueError, "side table entry out of range");
                        goto done;
                    }
                    pair_off[p * fingers + q] = o;
                }
            }
            int64_t local = u - begin; /* digits of the first candidate, the last segment fastest */
            for (Py_ssize_t q = fingers - 1; q >= 0; q--) {
                digit[q] = local % cnt[q];
                local = local / cnt[q];
            }
            for (; u < stop; u++) {
                for (Py_ssize_t q = 0; q < fingers; q++) {
                    row[q] = starts[seg[q]] + digit[q];
                    perm[q] = (int)q;
                }
                if (fingers > 3)
                    cyclic_order(row, fingers, gx, gy, angle_tie, perm);
                for (Py_ssize_t a = 0, b = 1; a < fingers; a++, b = b + 1 == fingers ? 0 : b + 1) {
                    int p = perm[a], q = perm[b];
                    mask[a] = masks[pair_off[p * fingers + q] + digit[p] * cnt[q] + digit[q]];
                }
                int ok = 1;
                for (Py_ssize_t a = 0, back = fingers - 1; a < fingers && ok; back = a, a++) /* step 1 */
                    ok = (((mask[a] >> 1) | (mask[back] >> 3)) & 1) && (((mask[a] >> 7) | (mask[back] >> 5)) & 1);
                if (ok) {
                    passed1++;
                    ok = step2_passes(mask, fingers);
                }
                if (ok) {
                    passed2++;
                    for (Py_ssize_t a = 0; a < fingers && ok; a++)
                        ok = (mask[a] >> STEP3_BIT) & 1;
                }
                if (ok) { /* fast_fingers._metrics: the tabulated terms in grasp_metrics' order, and the area */
                    passed3++;
                    double total = 0.0, twice = 0.0;
                    for (Py_ssize_t a = 0, b = 1, z = fingers - 1; a < fingers;
                         z = a, a++, b = b + 1 == fingers ? 0 : b + 1) {
                        int p = perm[a], q = perm[b], r = perm[z];
                        int64_t forward = pair_off[p * fingers + q] + digit[p] * cnt[q] + digit[q];
                        int64_t backward = pair_off[p * fingers + r] + digit[p] * cnt[r] + digit[r];
                        total += terms[2 * forward];
                        total += terms[2 * forward + 1];
                        total += terms[2 * backward];
                        total += terms[2 * backward + 1];
                        twice += gx[row[p]] * gy[row[q]] - gx[row[q]] * gy[row[p]];
                        rows_out[n_out * fingers + a] = row[p];
                    }
                    keys_out[n_out] = 2 * (c[G_FIRST] + (u - begin)) + io;
                    lam_out[n_out] = total / (double)(4 * fingers);
                    area_out[n_out] = fabs(0.5 * twice);
                    n_out++;
                }
                for (Py_ssize_t q = fingers - 1; q >= 0; q--) { /* next candidate */
                    if (++digit[q] < cnt[q])
                        break;
                    digit[q] = 0;
                }
            }
            k++;
        }
        if (with_friction) { /* step 4 on the survivors, then the grasps in equilibrium, in order */
            verdict = PyMem_Malloc(n_out > 0 ? n_out : 1);
            if (!verdict) {
                PyErr_NoMemory();
                goto done;
            }
            if (friction_rows(rows_out, n_out, &tb, fb[0].buf, fb[1].buf, fb[2].buf, fb[3].buf, fb[4].buf, fb[5].buf,
                              verdict) < 0)
                goto done;
            Py_ssize_t kept = 0;
            for (Py_ssize_t j = 0; j < n_out; j++) {
                if (!verdict[j])
                    continue;
                for (Py_ssize_t a = 0; a < fingers; a++)
                    rows_out[kept * fingers + a] = rows_out[j * fingers + a];
                keys_out[kept] = keys_out[j];
                lam_out[kept] = lam_out[j];
                area_out[kept] = area_out[j];
                kept++;
            }
            n_out = kept;
        }
        result = Py_BuildValue("nLLL", n_out, passed1, passed2, passed3);
    }
done:
    PyMem_Free(verdict);
    if (with_friction)
        for (int i = 0; i < 9; i++)
            if (fb[i].obj)
                PyBuffer_Release(&fb[i]);
    RELEASE(&comb_b, &counts_b, &starts_b, &off_b, &masks_b, &terms_b, &gx_b, &gy_b, &rows_b, &keys_b, &lam_b, &area_b);
    return result;
}

/* grasp_points.BoundarySegments.distance after the grid lookup: for point i, the nearest of the
 * segments order[start[i]] .. order[start[i] + count[i] - 1] (a to b), by
 * grasp_points.point_segment_distance (GEOS's Distance::pointToSegment), +inf without any. */
static PyObject *segment_distance(PyObject *self, PyObject *args) {
    Py_ssize_t n, n_segments, n_order;
    Py_buffer px_b, py_b, start_b, count_b, order_b, ax_b, ay_b, bx_b, by_b, out_b;
    if (!PyArg_ParseTuple(args, "y*y*ny*y*y*ny*y*y*y*nw*", &px_b, &py_b, &n, &start_b, &count_b, &order_b, &n_order,
                          &ax_b, &ay_b, &bx_b, &by_b, &n_segments, &out_b))
        return NULL;
    PyObject *result = NULL;
    if (check_size(&px_b, n, 8, "px") || check_size(&py_b, n, 8, "py") || check_size(&start_b, n, 8, "start")
        || check_size(&count_b, n, 8, "count") || check_size(&order_b, n_order, 8, "order")
        || check_size(&ax_b, n_segments, 8, "ax") || check_size(&ay_b, n_segments, 8, "ay")
        || check_size(&bx_b, n_segments, 8, "bx") || check_size(&by_b, n_segments, 8, "by")
        || check_size(&out_b, n, 8, "out"))
        goto done;
    const double *px = px_b.buf, *py = py_b.buf, *ax = ax_b.buf, *ay = ay_b.buf, *bx = bx_b.buf, *by = by_b.buf;
    const int64_t *start = start_b.buf, *count = count_b.buf, *order = order_b.buf;
    double *out = out_b.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (start[i] < 0 || count[i] < 0 || start[i] + count[i] > n_order) {
            PyErr_SetString(PyExc_ValueError, "segment range out of range");
            goto done;
        }
        double best = INFINITY, x = px[i], y = py[i];
        for (int64_t m = start[i]; m < start[i] + count[i]; m++) {
            int64_t j = order[m];
            if (j < 0 || j >= n_segments) {
                PyErr_SetString(PyExc_ValueError, "segment index out of range");
                goto done;
            }
            double dx = bx[j] - ax[j], dy = by[j] - ay[j], len2 = dx * dx + dy * dy, d;
            double r = ((x - ax[j]) * dx + (y - ay[j]) * dy) / len2;
            if (len2 == 0 || r <= 0)
                d = hypot(x - ax[j], y - ay[j]);
            else if (r >= 1)
                d = hypot(x - bx[j], y - by[j]);
            else
                d = fabs(((ay[j] - y) * dx - (ax[j] - x) * dy) / len2) * sqrt(len2);
            if (d < best)
                best = d;
        }
        out[i] = best;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    RELEASE(&px_b, &py_b, &start_b, &count_b, &order_b, &ax_b, &ay_b, &bx_b, &by_b, &out_b);
    return result;
}


/* ---- step 4 "settled" and the stiffness step (settling.settle_arrays) ------------------------ */

/* One grasp's energy state at pose (qx, qy, qt): per finger its depth phi and gradient, and the
 * energy's gradient e[0..2] and Hessian e[3..8] (11 12 13 22 23 33); settling.settle_arrays' state(). */
typedef struct {
    double nx[3], ny[3], h[3], wa[3], vb[3], kp[3], k;
} SettleGrasp;

static void settle_state(const SettleGrasp *G, double qx, double qy, double qt, double phis[3], double grads[3][3],
                         double e[9]) {
    for (int j = 0; j < 9; j++)
        e[j] = 0.0;
    const double k = G->k;
    for (int i = 0; i < 3; i++) {
        const double nx = G->nx[i], ny = G->ny[i], vb = G->vb[i], kp = G->kp[i];
        double u = (-ny) * qx + nx * qy + vb * qt;
        double phi = (G->h[i] + (nx * qx + ny * qy + G->wa[i] * qt) + 0.5 * (kp * (u * u)) + 0.5 * (vb * (qt * qt))
                      + ((-ny) * (qx * qt) + nx * (qy * qt)));
        double gx = nx + kp * u * (-ny) + (-ny) * qt;
        double gy = ny + kp * u * nx + nx * qt;
        double gt = G->wa[i] + kp * u * vb + vb * qt + ((-ny) * qx + nx * qy);
        double force = phi > 0 ? k * phi : 0.0;
        double on = phi > 0 ? k : 0.0;
        e[0] = e[0] + force * gx;
        e[1] = e[1] + force * gy;
        e[2] = e[2] + force * gt;
        double fk = force * kp;
        e[3] = e[3] + (on * (gx * gx) + fk * (ny * ny));
        e[4] = e[4] + (on * (gx * gy) - fk * (nx * ny));
        e[5] = e[5] + (on * (gx * gt) + (fk * (-ny) * vb - force * ny));
        e[6] = e[6] + (on * (gy * gy) + fk * (nx * nx));
        e[7] = e[7] + (on * (gy * gt) + (fk * nx * vb + force * nx));
        e[8] = e[8] + (on * (gt * gt) + (fk * (vb * vb) + force * vb));
        phis[i] = phi;
        grads[i][0] = gx;
        grads[i][1] = gy;
        grads[i][2] = gt;
    }
}

/* settling._solve: cofactors c[6] (11 12 13 22 23 33), the determinant, and whether K is positive definite. */
static int settle_cofactors(const double *e, double c[6], double *det) {
    const double k11 = e[3], k12 = e[4], k13 = e[5], k22 = e[6], k23 = e[7], k33 = e[8];
    c[0] = k22 * k33 - k23 * k23;
    c[1] = k13 * k23 - k12 * k33;
    c[2] = k12 * k23 - k13 * k22;
    c[3] = k11 * k33 - k13 * k13;
    c[4] = k12 * k13 - k11 * k23;
    c[5] = k11 * k22 - k12 * k12;
    *det = k11 * c[0] + k12 * c[1] + k13 * c[2];
    return k11 > 0 && c[5] > 0 && *det > 0;
}

#define SETTLE_MAX_STEPS 16

static PyObject *settle(PyObject *self, PyObject *args) {
    Py_ssize_t n, n_points, steps;
    double R, compliance, L, r_g, com_x, com_y, span_tol;
    Py_buffer rows_b, gx_b, gy_b, nx_b, ny_b, kappa_b, spans_b, stable_b, disp_b, rot_b, least_b, ddisp_b, drot_b,
        dforce_b;
    if (!PyArg_ParseTuple(args, "y*ny*y*y*y*y*nddddddndw*w*w*w*w*w*w*w*", &rows_b, &n, &gx_b, &gy_b, &nx_b, &ny_b,
                          &kappa_b, &n_points, &R, &compliance, &L, &r_g, &com_x, &com_y, &steps, &span_tol, &spans_b,
                          &stable_b,
                          &disp_b, &rot_b, &least_b, &ddisp_b, &drot_b, &dforce_b))
        return NULL;
    PyObject *result = NULL;
    if (steps < 0 || steps > SETTLE_MAX_STEPS) {
        PyErr_SetString(PyExc_ValueError, "Newton steps out of range");
        goto done;
    }
    if (check_size(&rows_b, 3 * n, 8, "rows") || check_size(&gx_b, n_points, 8, "gx") || check_size(&gy_b, n_points, 8, "gy")
        || check_size(&nx_b, n_points, 8, "nx") || check_size(&ny_b, n_points, 8, "ny")
        || check_size(&kappa_b, n_points, 8, "kappa") || check_size(&spans_b, n, 1, "spans")
        || check_size(&stable_b, n, 1, "stable") || check_size(&disp_b, n, 8, "displacement")
        || check_size(&rot_b, n, 8, "rotation") || check_size(&least_b, n, 8, "least_force")
        || check_size(&ddisp_b, n, 8, "disturbance_displacement") || check_size(&drot_b, n, 8, "disturbance_rotation")
        || check_size(&dforce_b, n, 8, "disturbance_force"))
        goto done;
    {
        const int64_t *rows = rows_b.buf;
        if (check_rows(rows, 3 * n, n_points) < 0)
            goto done;
        const double *gx = gx_b.buf, *gy = gy_b.buf, *nxs = nx_b.buf, *nys = ny_b.buf, *kappa = kappa_b.buf;
        uint8_t *spans = spans_b.buf, *stable = stable_b.buf;
        double *disp = disp_b.buf, *rot = rot_b.buf, *least = least_b.buf, *ddisp = ddisp_b.buf, *drot = drot_b.buf,
               *dforce = dforce_b.buf;
        const double k = 1.0 / (compliance * R);
        for (Py_ssize_t m = 0; m < n; m++) {
            const int64_t *r = rows + 3 * m;
            SettleGrasp G;
            G.k = k;
            for (int i = 0; i < 3; i++) {
                G.nx[i] = nxs[r[i]];
                G.ny[i] = nys[r[i]];
            }
            double F[3] = {G.nx[1] * G.ny[2] - G.ny[1] * G.nx[2], G.nx[2] * G.ny[0] - G.ny[2] * G.nx[0],
                           G.nx[0] * G.ny[1] - G.ny[0] * G.nx[1]};
            int span = (F[0] > span_tol && F[1] > span_tol && F[2] > span_tol)
                       || (F[0] < -span_tol && F[1] < -span_tol && F[2] < -span_tol);
            spans[m] = (uint8_t)span;
            stable[m] = 0;
            disp[m] = rot[m] = ddisp[m] = drot[m] = HUGE_VAL; /* settling.NOT_SETTLED */
            least[m] = dforce[m] = 0.0;
            if (!span)
                continue;
            double total = F[0] + F[1] + F[2];
            double arms[4][2];
            for (int i = 0; i < 3; i++) {
                double f = 3.0 * F[i] / total;
                G.h[i] = f / k;
                double ax = gx[r[i]] - G.h[i] * G.nx[i] - com_x, ay = gy[r[i]] - G.h[i] * G.ny[i] - com_y;
                G.wa[i] = ax * G.ny[i] - ay * G.nx[i];
                G.vb[i] = ax * G.nx[i] + ay * G.ny[i];
                double kg = kappa[r[i]] / (1.0 - kappa[r[i]] * R);
                G.kp[i] = kg / (1.0 + kg * G.h[i]);
                arms[i][0] = gx[r[i]] - R * G.nx[i] - com_x;
                arms[i][1] = gy[r[i]] - R * G.ny[i] - com_y;
            }
            arms[3][0] = arms[3][1] = 0.0;
            double qx = 0.0, qy = 0.0, qt = 0.0, phis[3], grads[3][3], e[9], c[6], det;
            int ok = 1;
            for (Py_ssize_t step = 0; step < steps && ok; step++) {
                settle_state(&G, qx, qy, qt, phis, grads, e);
                ok = settle_cofactors(e, c, &det);
                double sx = (c[0] * e[0] + c[1] * e[1] + c[2] * e[2]) / det;
                double sy = (c[1] * e[0] + c[3] * e[1] + c[4] * e[2]) / det;
                double st = (c[2] * e[0] + c[4] * e[1] + c[5] * e[2]) / det;
                qx = qx - sx;
                qy = qy - sy;
                qt = qt - st;
            }
            if (!ok)
                continue;
            settle_state(&G, qx, qy, qt, phis, grads, e);
            if (!settle_cofactors(e, c, &det))
                continue;
            double i11 = c[0] / det, i12 = c[1] / det, i13 = c[2] / det, i22 = c[3] / det, i23 = c[4] / det,
                   i33 = c[5] / det;
            double forces[3];
            for (int i = 0; i < 3; i++)
                forces[i] = phis[i] > 0 ? k * phis[i] : 0.0;
            double moved = 0.0, worst = 0.0;
            for (int a = 0; a < 4; a++) {
                double px = arms[a][0], py = arms[a][1];
                double ex = qx - qt * py, ey = qy + qt * px;
                double d2 = ex * ex + ey * ey;
                moved = d2 > moved ? d2 : moved;
            }
            for (int a = 0; a < 4; a++) {
                double px = arms[a][0], py = arms[a][1];
                double m11 = i11 - py * i13, m12 = i12 - py * i23, m21 = i12 + px * i13, m22 = i22 + px * i23;
                double frob = m11 * m11 + m12 * m12 + m21 * m21 + m22 * m22;
                double dm = m11 * m22 - m12 * m21;
                double under = frob * frob - 4.0 * dm * dm;
                double largest = 0.5 * (frob + sqrt(under > 0.0 ? under : 0.0));
                double tx = i13 - py * i33, ty = i23 + px * i33;
                double by_force = (L * L) * largest, by_torque = (L * r_g) * (L * r_g) * (tx * tx + ty * ty);
                double both = by_force > by_torque ? by_force : by_torque;
                worst = both > worst ? both : worst;
            }
            double turn_f = L * sqrt(i13 * i13 + i23 * i23), turn_t = (L * r_g) * fabs(i33);
            double kept = HUGE_VAL;
            for (int i = 0; i < 3; i++) {
                double gxi = grads[i][0], gyi = grads[i][1], gti = grads[i][2];
                double u0 = gxi * i11 + gyi * i12 + gti * i13;
                double u1 = gxi * i12 + gyi * i22 + gti * i23;
                double u2 = gxi * i13 + gyi * i23 + gti * i33;
                double a1 = L * sqrt(u0 * u0 + u1 * u1), a2 = (L * r_g) * fabs(u2);
                double drop = k * (a1 > a2 ? a1 : a2);
                double share = forces[i] > 0 ? (forces[i] - drop) / forces[i] : -HUGE_VAL;
                kept = share < kept ? share : kept;
            }
            double f01 = forces[0] < forces[1] ? forces[0] : forces[1];
            stable[m] = 1;
            disp[m] = sqrt(moved) / r_g;
            rot[m] = fabs(qt);
            least[m] = f01 < forces[2] ? f01 : forces[2];
            ddisp[m] = sqrt(worst) / r_g;
            drot[m] = turn_f > turn_t ? turn_f : turn_t;
            dforce[m] = kept;
        }
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    RELEASE(&rows_b, &gx_b, &gy_b, &nx_b, &ny_b, &kappa_b, &spans_b, &stable_b, &disp_b, &rot_b, &least_b, &ddisp_b,
            &drot_b, &dforce_b);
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
    {"metrics", metrics, METH_VARARGS,
     "metrics(rows, n, fingers, gx, gy, plus_x, plus_y, minus_x, minus_y, n_points, dg, sigma, lambda_mean, "
     "area): lambda_mean and area of n-finger grasps (rows in cyclic order)."},
    {"friction", friction, METH_VARARGS,
     "friction(rows, n, fingers, cx, cy, tx, ty, nx, ny, n_points, mu, scale, keep, delta, pairs, n_pairs, "
     "triples, n_triples, tetra, n_tetra, singular, slack, min_size, out): step 4 with friction of n-finger "
     "grasps (friction_fast.equilibrium), out[m] = 1 in equilibrium."},
    {"cyclic_orders", cyclic_orders, METH_VARARGS,
     "cyclic_orders(rows, n, fingers, gx, gy, n_points, angle_tie, perm): the cyclic order of grasps (cyclic.py), "
     "perm[m, a] the finger in place a (for tests; steps_n runs the same code)."},
    {"steps_n", steps_n, METH_VARARGS,
     "steps_n(lo, hi, comb, n_comb, fingers, counts, starts, n_segments, offsets, masks, terms, n_entries, gx, gy, "
     "n_points, io, angle_tie, rows, keys, lambda_mean, area, friction_args) -> (n_out, passed1, passed2, passed3): "
     "steps 1 to 3 of candidates lo..hi-1 of a group of n-finger combinations, the survivors' metrics, and with "
     "friction_args (a tuple, see _kernel.c) step 4 with friction."},
    {"settle", settle, METH_VARARGS,
     "settle(rows, n, gx, gy, nx, ny, kappa, n_points, R, compliance, L, r_g, com_x, com_y, steps, span_tol, spans, stable, "
     "displacement, rotation, least_force, disturbance_displacement, disturbance_rotation, disturbance_force): "
     "the quasi-static squeeze of three-finger grasps (settling.settle_arrays)."},
    {"segment_distance", segment_distance, METH_VARARGS,
     "segment_distance(px, py, n, start, count, order, n_order, ax, ay, bx, by, n_segments, out): out[i] the "
     "distance from point i to the nearest of its segments order[start[i]:start[i] + count[i]] (+inf for none)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel",
                                    "Compiled inner loops of the fast planner (see fast.py).", -1, methods};

PyMODINIT_FUNC PyInit__kernel(void) {
    init_joint();
    init_walks();
    return PyModule_Create(&module);
}
